// Rendering across the ranks of a Cluster (integrate/distributed.h, docs/mpi.md).
#include "integrate/distributed.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <exception>

#include "core/binary_io.h"
#include "core/scene_desc.h"
#include "integrate/pipeline_internal.h"
#include "radiosity/solution.h"
#include "raytrace/film.h"

namespace radray {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// An item's result holds plain values, the render's counters and a tile's pixels, as
/// bytes (core/binary_io.h); these write and read the counters.
void writeCounters(BinaryWriter& w, const RunStats& s) {
  w.pod(static_cast<uint64_t>(s.counters.size()));
  for (const auto& [name, n] : s.counters) w.str(name), w.pod(n);
}
void readCounters(BinaryReader& r, RunStats& into) {
  const auto n = r.pod<uint64_t>();
  for (uint64_t i = 0; i < n; ++i) {
    std::string name = r.str();
    into.add(name, r.pod<uint64_t>());
  }
}
constexpr const char* kTruncatedResult = "a rank's result is truncated (internal)";

/// Rank 0's failure `failed` before a broadcast, or its success, to every rank: rank 0
/// rethrows it there as one process would; another rank throws PeerFailed when rank 0
/// failed, and ends the job through Cluster::fail when it failed itself (`failed`).
void broadcastOrFail(Cluster& cluster, Cluster::Bytes& bytes, const std::exception_ptr& failed,
                     const std::string& failedWhile) {
  bool ok = !failed;
  cluster.broadcast(bytes, ok);
  if (cluster.rank() == 0) {
    if (failed) std::rethrow_exception(failed);
    return;
  }
  if (!ok) throw PeerFailed();
  if (failed) {
    try {
      std::rethrow_exception(failed);
    } catch (const std::exception& e) {
      cluster.setStage(failedWhile);
      cluster.fail(e.what());
    }
  }
}

/// Every rank loads and prepares the scene (and runs `afterLoad`, e.g. reading the views);
/// rank 0 solves, or reads --solution, and broadcasts the solution in its file format,
/// which the others take instead of solving. Then rank 0 makes the method's integrator,
/// the hybrid's vertex gather with it (or its read of --vertex-gather-file), and
/// broadcasts the gather in its file format; the others take it instead of gathering
/// (stage "receive vertex gather") and make the rest of the integrator themselves (the
/// lamp visibility). A failure on rank 0 before either broadcast is thrown there as in
/// one process (the others throw PeerFailed); any later one, or another rank's, ends the
/// job through Cluster::fail.
StagedScene startAcross(Cluster& cluster, const std::string& scenePath, const RenderOptions& options,
                        Observer* observer, RunStats& stats,
                        const std::function<void(StagedScene&)>& afterLoad) {
  const bool root = cluster.rank() == 0;
  const bool several = cluster.size() > 1;
  StagedScene s;
  std::exception_ptr failed;
  std::string failedWhile = "loading the scene";
  Cluster::Bytes bytes;
  try {
    cluster.setStage("loading the scene");
    s = stageLoad(scenePath, nullptr, options, root ? observer : nullptr, stats);
    afterLoad(s);
    if (root) {
      failedWhile = "solving";
      cluster.setStage(options.solution.empty() ? "solving the radiosity" : "reading the solution");
      stageSolveRadiosity(s, observer, stats);
      if (s.solution && several) bytes = s.solution->toBytes();
    }
  } catch (...) {
    failed = std::current_exception();
  }
  auto t0 = Clock::now();
  cluster.setStage(root ? "broadcasting the solution" : "waiting for rank 0's solution");
  broadcastOrFail(cluster, bytes, failed, failedWhile);
  stats.add("mpi.ranks", static_cast<uint64_t>(cluster.size()));
  stats.add("mpi.solution_bytes", bytes.size());
  if (!root) {
    try {
      if (!bytes.empty())
        s.solution = RadiositySolution::fromBytes(bytes, "the solution broadcast by rank 0", *s.scene);
    } catch (const std::exception& e) {
      cluster.fail(e.what());
    }
    stats.addStage("receive solution", since(t0));  // with the wait for rank 0's solve
  }
  Cluster::Bytes().swap(bytes);

  // The method's inputs: the vertex gather on rank 0 only.
  Cluster::Bytes gather;
  if (root) {
    try {
      cluster.setStage("preparing the method");
      stageSolve(s, observer, stats);
      if (s.gather && several) gather = s.gather->toBytes();
    } catch (...) {
      failed = std::current_exception();
    }
    if (!several) {
      if (failed) std::rethrow_exception(failed);
      return s;
    }
    cluster.setStage("broadcasting the vertex gather");
    broadcastOrFail(cluster, gather, failed, "preparing the method");
    stats.add("mpi.vertex_gather_bytes", gather.size());
    return s;
  }
  t0 = Clock::now();
  cluster.setStage("waiting for rank 0's vertex gather");
  broadcastOrFail(cluster, gather, nullptr, "");
  try {
    cluster.setStage("preparing the method");
    if (!gather.empty()) {
      s.gather = VertexGather::fromBytes(gather, "the vertex gather broadcast by rank 0", *s.solution);
      stats.addStage("receive vertex gather", since(t0));  // with the wait for rank 0's gather
    }
    s.options.vertexGatherFile.clear();  // rank 0 read it; its gather is s.gather
    stageSolve(s, nullptr, stats);
    for (auto& [what, why] : stats.decisions)  // the pipeline's words for a gather it was given
      if (what == "vertex gather" && s.gather)
        why = "received from rank 0 (gathered or read there over this solution)";
  } catch (const std::exception& e) {
    cluster.fail(e.what());
  }
  stats.add("mpi.vertex_gather_bytes", gather.size());
  return s;
}

/// Each rank's set-up stages (`setup`: its stats after startAcross; not their parts,
/// "stage.part") to rank 0, as the series "mpi.seconds_by_rank.<stage>" of `stats` there:
/// one value per rank, 0 where the rank did not run that stage (e.g. "vertex gather" on
/// rank 0 only, "receive vertex gather" on the others). Collective; one rank adds nothing.
void collectSetupStages(Cluster& cluster, const RunStats& setup, RunStats& stats) {
  if (cluster.size() < 2) return;
  std::vector<std::pair<std::string, double>> stages;
  for (const auto& stage : setup.stageSeconds)
    if (stage.first.find('.') == std::string::npos) stages.push_back(stage);
  Cluster::Bytes mine;
  BinaryWriter w(mine);
  w.pod(static_cast<uint64_t>(stages.size()));
  for (const auto& [name, seconds] : stages) w.str(name), w.pod(seconds);
  const std::vector<Cluster::Bytes> all = cluster.gather(mine);
  if (cluster.rank() != 0) return;
  std::vector<std::pair<std::string, std::vector<double>>> byStage;
  for (size_t r = 0; r < all.size(); ++r) {
    BinaryReader u(all[r], kTruncatedResult);
    const auto n = u.pod<uint64_t>();
    for (uint64_t i = 0; i < n; ++i) {
      std::string name = u.str();
      const double seconds = u.pod<double>();
      auto it = std::find_if(byStage.begin(), byStage.end(), [&](const auto& p) { return p.first == name; });
      if (it == byStage.end())
        it = byStage.insert(byStage.end(), {name, std::vector<double>(all.size(), 0.0)});
      it->second[r] += seconds;
    }
  }
  for (auto& [name, values] : byStage)
    stats.series.emplace_back("mpi.seconds_by_rank." + name, std::move(values));
}

}  // namespace

RunStats renderViewsAcross(Cluster& cluster, const std::string& scenePath, const std::string& viewsPath,
                           const RenderOptions& options, const std::function<bool(int)>& skip,
                           const std::function<void(int, const Image&)>& onView, Observer* observer) {
  RunStats stats;
  std::vector<CameraDesc> views;
  const StagedScene s = startAcross(cluster, scenePath, options, observer, stats, [&](StagedScene& st) {
    // Views are in the scene's world; the prepared scene is relative to its origin.
    CameraDesc base = st.scene->cameraDesc;
    base.toWorld[3] += glm::dvec4(st.scene->origin, 0.0);
    views = loadJsonViews(viewsPath, base);
    for (CameraDesc& v : views) v.toWorld = st.scene->toLocal(v.toWorld);
  });
  const RunStats setup = stats;
  const bool root = cluster.rank() == 0;
  std::vector<int> todo;
  uint64_t skipped = 0;
  for (int i = 0; i < static_cast<int>(views.size()); ++i)
    if (!(root && skip && skip(i)))
      todo.push_back(i);
    else
      ++skipped;
  size_t done = 0;
  if (root && observer && !todo.empty()) observer->progress("render views", 0.0);
  std::vector<uint64_t> perRank(static_cast<size_t>(cluster.size()), 0);
  const auto t0 = Clock::now();
  cluster.deal(
      todo,
      [&](int i) {
        RenderJob job = s.job;
        job.camera = &views[static_cast<size_t>(i)];
        RunStats viewStats;
        const auto t0 = Clock::now();
        Image img = stageRender(s, job, nullptr, viewStats);
        const double seconds = since(t0);
        img.metadata()["scene"] = scenePath;
        img.metadata()["view"] = std::to_string(i);
        onView(i, img);
        Cluster::Bytes bytes;
        BinaryWriter p(bytes);
        p.pod(seconds);
        p.pod(viewStats.spp);
        p.pod(viewStats.threads);
        writeCounters(p, viewStats);
        return bytes;
      },
      [&](int i, int rank, Cluster::Bytes&& result) {
        BinaryReader u(result, kTruncatedResult);
        stats.addStage("view " + std::to_string(i), u.pod<double>());
        stats.spp = u.pod<int>();
        stats.threads = u.pod<int>();
        readCounters(u, stats);
        ++perRank[static_cast<size_t>(rank)];
        ++done;
        if (observer) observer->progress("render views", static_cast<double>(done) / todo.size());
      },
      [](int i) { return "rendering view " + std::to_string(i); });
  stats.addStage("render views", since(t0));  // the views' wall time, all ranks together
  collectSetupStages(cluster, setup, stats);
  stats.add("views", root ? todo.size() : 0);
  if (skipped > 0) stats.add("views.skipped", skipped);
  if (root && cluster.size() > 1)
    for (size_t r = 0; r < perRank.size(); ++r)
      stats.add("mpi.rank_" + std::to_string(r) + ".views", perRank[r]);
  return stats;
}

RenderResult renderTilesAcross(Cluster& cluster, const std::string& scenePath, const RenderOptions& options,
                               int tile, Observer* observer) {
  if (options.timeBudget > 0.0 && cluster.size() > 1)
    throw Error(
        "--time-budget cannot split one image across MPI ranks: each tile would stop at its own clock, "
        "so the image would not be the one of a single process; use --spp, or --views for many images");
  if (tile <= 0) throw Error("the tile size must be positive, got " + std::to_string(tile));
  RenderResult result;
  RunStats& stats = result.stats;
  const StagedScene s = startAcross(cluster, scenePath, options, observer, stats, [](StagedScene&) {});
  const RunStats setup = stats;
  const bool root = cluster.rank() == 0;
  const int w = s.job.width, h = s.job.height;
  const int tilesX = (w + tile - 1) / tile, tilesY = (h + tile - 1) / tile;
  std::vector<int> items;
  for (int t = 0; t < tilesX * tilesY; ++t) items.push_back(t);
  auto region = [&](int t) {
    const int x0 = (t % tilesX) * tile, y0 = (t / tilesX) * tile;
    return RenderJob::Region{x0, y0, std::min(w, x0 + tile), std::min(h, y0 + tile)};
  };
  Image& image = result.image;
  if (root) image = Image(w, h, imageChannels(*s.integrator));
  const int nc = image.channels();
  size_t done = 0;
  if (root && observer) observer->progress("render tiles", 0.0);
  const auto t0 = Clock::now();
  cluster.deal(
      items,
      [&](int t) {
        RenderJob job = s.job;
        job.region = region(t);
        RunStats tileStats;
        const Image img = stageRender(s, job, nullptr, tileStats);
        Cluster::Bytes bytes;
        BinaryWriter p(bytes);
        p.pod(tileStats.threads);
        writeCounters(p, tileStats);
        p.vec(img.data());
        return bytes;
      },
      [&](int t, int, Cluster::Bytes&& result) {
        BinaryReader u(result, kTruncatedResult);
        stats.threads = u.pod<int>();
        readCounters(u, stats);
        const RenderJob::Region r = region(t);
        const size_t row = static_cast<size_t>(r.x1 - r.x0) * nc;
        size_t n = 0;
        const float* px = u.view<float>(n);
        if (n != row * static_cast<size_t>(r.y1 - r.y0))
          throw Error("a rank's tile has the wrong size (internal)");
        for (int y = r.y0; y < r.y1; ++y) std::copy_n(px + (y - r.y0) * row, row, image.pixel(r.x0, y));
        ++done;
        if (observer) observer->progress("render tiles", static_cast<double>(done) / items.size());
      },
      [&](int t) {
        const RenderJob::Region r = region(t);
        return fmt::format("rendering tile {} (x {}-{}, y {}-{})", t, r.x0, r.x1 - 1, r.y0, r.y1 - 1);
      });
  stats.addStage("render", since(t0));
  collectSetupStages(cluster, setup, stats);
  stats.spp = s.job.spp;
  stats.add("tiles", root ? items.size() : 0);
  if (root) {
    image.metadata()["method"] = s.integrator->name();
    image.metadata()["spp"] = std::to_string(s.job.spp);
    image.metadata()["seed"] = std::to_string(s.job.seed);
    image.metadata()["scene"] = scenePath;
  }
  return result;
}

}  // namespace radray
