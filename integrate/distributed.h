// Rendering across the ranks of a Cluster (docs/mpi.md): the solve once on rank 0 (or its
// read of the solution file), broadcast in the solution file format, and the hybrid's
// vertex gather once on rank 0 (or its read of the gather file), broadcast in the gather
// file format; then views or one image's tiles dealt out to whichever rank asks next. Bit
// for bit the single-process images at the same seed.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "integrate/cluster.h"
#include "radray/radray.h"

namespace radray {

/// renderViews across `cluster`: every view i with !skip(i) (rank 0's answer counts; the
/// views written whole on a resumed run) rendered on one rank, and `onView(i, image)`
/// called there (it writes the view). Rank 0's stats hold the solve once, one stage
/// "view i" per view rendered (in the order they finished), the counters summed, and
/// "views", "views.skipped", "mpi.ranks", "mpi.rank_R.views", and every rank's set-up
/// stages as the series "mpi.seconds_by_rank.<stage>" (0 where a rank did not run one:
/// "vertex gather" on rank 0 only, "receive vertex gather" elsewhere); progress "render views"
/// goes to rank 0's observer for the whole job. The other ranks return their own stats.
RunStats renderViewsAcross(Cluster& cluster, const std::string& scenePath, const std::string& viewsPath,
                           const RenderOptions& options, const std::function<bool(int)>& skip,
                           const std::function<void(int, const Image&)>& onView,
                           Observer* observer = nullptr);

/// renderScene across `cluster`: tiles of tile x tile pixels dealt out and gathered on
/// rank 0, whose result holds the whole image (the others' an empty one). Refuses a time
/// budget (each tile would stop at its own clock: not the one image of one process).
/// Progress "render tiles" goes to rank 0's observer; its stats hold the same per-rank series.
RenderResult renderTilesAcross(Cluster& cluster, const std::string& scenePath, const RenderOptions& options,
                               int tile, Observer* observer = nullptr);

}  // namespace radray
