// What a run did and how long it took: counted where the work happens.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace radray {

struct RunStats {
  std::string scene;
  std::string method;
  int width = 0;
  int height = 0;
  int spp = 0;
  int threads = 0;
  uint64_t seed = 0;
  uint64_t triangles = 0;
  /// Wall seconds per stage, in the order the stages ran.
  std::vector<std::pair<std::string, double>> stageSeconds;
  /// Event counts: "rays.camera", "rays.shadow", "rays.reflection", "samples.nonfinite", ...
  std::vector<std::pair<std::string, uint64_t>> counters;
  /// Value series: "radiosity.residual" (relative residual after each iteration), ...
  std::vector<std::pair<std::string, std::vector<double>>> series;
  std::vector<std::string> warnings;
  /// What the scene analysis decided to model or skip, each with its reason:
  /// ("radiosity pass", "skipped: no diffuse surface is lit"), ...
  std::vector<std::pair<std::string, std::string>> decisions;

  void addStage(const std::string& name, double seconds);
  void add(const std::string& counter, uint64_t n);
  uint64_t counter(const std::string& name) const;
  double stage(const std::string& name) const;
  /// Sum of the "rays.*" counters.
  uint64_t totalRays() const;
  /// A human-readable summary, one item a line.
  std::string summary() const;
  /// The same as a JSON object (what --stats writes).
  std::string toJson() const;
};

}  // namespace radray
