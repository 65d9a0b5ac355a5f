// The ranks of one job (docs/mpi.md): the few collective steps a render across MPI ranks
// needs, behind an interface so that the library never sees MPI. The program's
// apps/mpi/mpi_cluster.cpp implements it over MPI; LocalCluster is the one-process job.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "radray/error.h"

namespace radray {

/// Thrown on a rank other than 0 when rank 0 failed before the work was dealt out: rank 0
/// reports the error (as one process would), the others end quietly with status 1.
class PeerFailed : public Error {
 public:
  PeerFailed() : Error("rank 0 failed (its error says why)") {}
};

class Cluster {
 public:
  /// An item's result, on its way to rank 0.
  using Bytes = std::string;
  /// Runs item `item` on this rank and returns its result.
  using Work = std::function<Bytes(int item)>;
  /// Takes item `item`'s result (from rank `rank`) on rank 0.
  using Collect = std::function<void(int item, int rank, Bytes&& result)>;

  virtual ~Cluster() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;

  /// Rank 0's `bytes` and `ok` to every rank (the others' are replaced). Collective. A
  /// waiting rank sleeps rather than spins (rank 0 may be solving on every core).
  virtual void broadcast(Bytes& bytes, bool& ok) = 0;
  /// Every rank's `mine`, on rank 0, indexed by rank (the others get an empty list), e.g.
  /// each rank's own statistics. Collective; a waiting rank sleeps rather than spins.
  virtual std::vector<Bytes> gather(const Bytes& mine) = 0;
  /// Deals the items out one at a time to whichever rank asks next, rank 0 included (it
  /// works on a thread of its own while it deals): dynamic load balancing. Only rank 0's
  /// `items` count. Every result reaches `collect` on rank 0, on the calling thread, one at
  /// a time, in the order they finish. `describe(item)` ("rendering view 3") names what a
  /// rank was doing in a fault report. Collective: returns on rank 0 once every result is
  /// collected, on the others once no item is left. An exception from `work` ends the job
  /// through fail().
  virtual void deal(const std::vector<int>& items, const Work& work, const Collect& collect,
                    const std::function<std::string(int)>& describe) = 0;
  /// What this rank does now ("loading the scene", "solving"), for a fault report.
  virtual void setStage(const std::string& stage) = 0;
  /// Ends the whole job: reports "rank R failed while <stage>: <message>" on stderr and
  /// stops every rank with status 1 (MPI_Abort). One process: throws Error(message).
  [[noreturn]] virtual void fail(const std::string& message) = 0;
};

/// The job of one process: rank 0 of 1; deal() runs the items in order.
class LocalCluster : public Cluster {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  void broadcast(Bytes&, bool&) override {}
  std::vector<Bytes> gather(const Bytes& mine) override { return {mine}; }
  void deal(const std::vector<int>& items, const Work& work, const Collect& collect,
            const std::function<std::string(int)>&) override {
    for (int item : items) collect(item, 0, work(item));
  }
  void setStage(const std::string&) override {}
  [[noreturn]] void fail(const std::string& message) override { throw Error(message); }
};

}  // namespace radray
