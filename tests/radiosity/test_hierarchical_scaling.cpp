// Hierarchical radiosity scales close to linearly: at a fixed error bound, four times
// the element budget may not cost more than about four times the links. Link counts
// are deterministic (the refinement decides in order; every estimate has its own
// seed), so this asserts counts, never times.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "radiosity/radiosity.h"
#include "radray/radray.h"

namespace radray {
namespace {

struct LadderPoint {
  size_t elements = 0;
  uint64_t links = 0;
  size_t warnings = 0;
};

LadderPoint solveCornell(const PreparedScene& scene, int budget) {
  RadiosityOptions o;
  o.method = RadiosityMethod::Hierarchical;
  o.elementBudget = budget;
  o.threads = 2;
  o.raysPerPoint = 1;  // keeps the 4096 solve to seconds; link counts stay deterministic
  RunStats stats;
  const auto sol = solveRadiosity(scene, o, nullptr, stats);
  for (const std::string& w : stats.warnings) std::printf("[warning] budget %d: %s\n", budget, w.c_str());
  return {sol->elementCount(), sol->linkCount(), stats.warnings.size()};
}

TEST(HierarchicalScaling, FourTimesTheBudgetCostsAtMostAboutFourTimesTheLinks) {
  SceneDesc d = loadScene(RADRAY_SOURCE_DIR "/scenes/cornell-box/scene.xml");
  auto scene = prepareScene(d);
  // From budget 1024 the finest element is smaller than the Cornell box's input
  // patches, so the refinement, not the input mesh, sets the element count.
  const LadderPoint a = solveCornell(*scene, 1024), b = solveCornell(*scene, 4096);
  const double elementRatio = double(b.elements) / double(a.elements);
  const double linkRatio = double(b.links) / double(a.links);
  std::printf(
      "[measured] cornell hierarchical: budget 1024 -> %zu elements %llu links; 4096 -> %zu elements %llu "
      "links; "
      "ratios elements %.3f links %.3f\n",
      a.elements, static_cast<unsigned long long>(a.links), b.elements,
      static_cast<unsigned long long>(b.links), elementRatio, linkRatio);
  // Measured (1 shadow ray per point): 2,802 -> 9,975 elements (x3.56), 637,372 ->
  // 2,208,189 links (x3.47): links ~ n^0.98. Asserted: links grow no faster than
  // 4 * 1.1 per 4x budget, and no faster than the elements times 1.1.
  EXPECT_GT(elementRatio, 2.5);  // the ladder does refine
  EXPECT_LT(linkRatio, 4.0 * 1.1);
  EXPECT_LT(linkRatio, elementRatio * 1.1);
  // Links per element stay far from the dense solver's (measured 227 and 221; dense
  // at 2,802 elements: 1,081).
  EXPECT_LT(double(b.links) / double(b.elements), 400.0);
  // Neither solve ran into its link or iteration budget.
  EXPECT_EQ(a.warnings, 0u);
  EXPECT_EQ(b.warnings, 0u);
}

}  // namespace
}  // namespace radray
