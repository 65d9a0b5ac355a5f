#include "radray/stats.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

namespace radray {

void RunStats::addStage(const std::string& name, double seconds) {
  for (auto& [n, s] : stageSeconds)
    if (n == name) {
      s += seconds;
      return;
    }
  stageSeconds.emplace_back(name, seconds);
}

void RunStats::add(const std::string& name, uint64_t n) {
  for (auto& [c, v] : counters)
    if (c == name) {
      v += n;
      return;
    }
  counters.emplace_back(name, n);
}

uint64_t RunStats::counter(const std::string& name) const {
  for (const auto& [c, v] : counters)
    if (c == name) return v;
  return 0;
}

double RunStats::stage(const std::string& name) const {
  for (const auto& [n, s] : stageSeconds)
    if (n == name) return s;
  return 0.0;
}

uint64_t RunStats::totalRays() const {
  uint64_t total = 0;
  for (const auto& [c, v] : counters)
    if (c.rfind("rays.", 0) == 0) total += v;
  return total;
}

std::string RunStats::summary() const {
  std::string s = fmt::format("radray: {} {}x{} {} spp, {} threads, {} triangles\n", method, width, height,
                              spp, threads, triangles);
  double total = 0.0;
  for (const auto& [n, t] : stageSeconds) {
    // "stage.part" names are parts of "stage": shown indented, not added again.
    const bool part = n.find('.') != std::string::npos;
    s += fmt::format("  {:<24} {:9.3f} s\n", part ? "  " + n : n, t);
    if (!part) total += t;
  }
  s += fmt::format("  {:<24} {:9.3f} s\n", "total", total);
  for (const auto& [what, why] : decisions) s += fmt::format("  {}: {}\n", what, why);
  for (const auto& [name, values] : series)
    if (!values.empty())
      s += fmt::format("  {:<22} {} values, first {:.3g}, last {:.3g}\n", name, values.size(), values.front(),
                       values.back());
  const uint64_t rays = totalRays();
  for (const auto& [c, v] : counters) s += fmt::format("  {:<22} {}\n", c, v);
  const double rt = stage("render");
  if (rays > 0 && rt > 0.0)
    s += fmt::format("  {:<22} {:.2f} Mrays/s ({} rays in render)\n", "throughput", rays / rt * 1e-6, rays);
  return s;
}

std::string RunStats::toJson() const {
  nlohmann::ordered_json j;
  j["scene"] = scene;
  j["method"] = method;
  j["width"] = width;
  j["height"] = height;
  j["spp"] = spp;
  j["threads"] = threads;
  j["seed"] = seed;
  j["triangles"] = triangles;
  nlohmann::ordered_json st = nlohmann::ordered_json::object();
  double total = 0.0;
  for (const auto& [n, t] : stageSeconds) {
    st[n] = t;
    if (n.find('.') == std::string::npos) total += t;  // parts are inside their stage
  }
  j["seconds"] = st;
  j["total_seconds"] = total;
  nlohmann::ordered_json ct = nlohmann::ordered_json::object();
  for (const auto& [c, v] : counters) ct[c] = v;
  j["counters"] = ct;
  j["rays_total"] = totalRays();
  const double rt = stage("render");
  j["rays_per_second"] = rt > 0.0 ? totalRays() / rt : 0.0;
  nlohmann::ordered_json sj = nlohmann::ordered_json::object();
  for (const auto& [name, values] : series) sj[name] = values;
  j["series"] = sj;
  j["warnings"] = warnings;
  nlohmann::ordered_json dj = nlohmann::ordered_json::object();
  for (const auto& [what, why] : decisions) dj[what] = why;
  j["decisions"] = dj;
  return j.dump(2) + "\n";
}

}  // namespace radray
