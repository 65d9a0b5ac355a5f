// The Cluster of integrate/cluster.h over MPI: the one file of radray that calls MPI
// (docs/mpi.md). Only the main thread calls MPI (MPI_THREAD_FUNNELED): rank 0 renders its
// own share on a second thread while the main thread deals. Every wait sleeps between
// polls instead of spinning, so a waiting rank leaves its core to the ones that work.
#include <mpi.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>

#include "apps/cluster_start.h"

namespace radray::cli {

namespace {

constexpr int kTagResult = 1;  ///< worker -> rank 0: [int32 item or -1][result]
constexpr int kTagAssign = 2;  ///< rank 0 -> worker: int32 item, or -1: no more

/// What the ranks were doing, for the SIGTERM handler (mpirun sends it to every rank when
/// one dies or the job is stopped): two buffers, the handler reads the one not being
/// written. A signal handler can only reach a global.
struct StatusText {
  char text[2][8192] = {};
  std::atomic<int> active{0};
};
StatusText gStatus;

void onTerminate(int) {
  const int a = gStatus.active.load();
  const size_t n = std::strlen(gStatus.text[a]);
  if (n > 0) {
    ssize_t unused = ::write(STDERR_FILENO, gStatus.text[a], n);
    (void)unused;
  }
  ::signal(SIGTERM, SIG_DFL);
  ::raise(SIGTERM);
}

/// Sleeps a little longer each time nothing happened (50 us up to 2 ms), for the poll loops.
class Backoff {
 public:
  void idle() {
    std::this_thread::sleep_for(std::chrono::microseconds(mMicros));
    mMicros = std::min(mMicros * 2, 2000);
  }
  void reset() { mMicros = 50; }

 private:
  int mMicros = 50;
};

void waitFor(MPI_Request& request) {
  Backoff backoff;
  for (int done = 0;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    backoff.idle();
  }
}

class MpiCluster : public Cluster {
 public:
  MpiCluster() {
    MPI_Comm_rank(MPI_COMM_WORLD, &mRank);
    MPI_Comm_size(MPI_COMM_WORLD, &mSize);
    mStages.assign(static_cast<size_t>(mSize), "starting");
    if (mSize > 1) {
      struct sigaction sa {};
      sa.sa_handler = onTerminate;
      sigemptyset(&sa.sa_mask);
      ::sigaction(SIGTERM, &sa, nullptr);
    }
  }

  int rank() const override { return mRank; }
  int size() const override { return mSize; }

  void broadcast(Bytes& bytes, bool& ok) override {
    if (mSize == 1) return;
    int64_t header[2] = {ok ? 1 : 0, static_cast<int64_t>(bytes.size())};
    MPI_Request req;
    MPI_Ibcast(header, 2, MPI_INT64_T, 0, MPI_COMM_WORLD, &req);
    waitFor(req);
    ok = header[0] != 0;
    if (mRank != 0) bytes.resize(static_cast<size_t>(header[1]));
    constexpr size_t kChunk = size_t(1) << 30;  // MPI counts are ints
    for (size_t at = 0; at < bytes.size(); at += kChunk) {
      const int n = static_cast<int>(std::min(kChunk, bytes.size() - at));
      MPI_Ibcast(bytes.data() + at, n, MPI_BYTE, 0, MPI_COMM_WORLD, &req);
      waitFor(req);
    }
  }

  std::vector<Bytes> gather(const Bytes& mine) override {
    if (mSize == 1) return {mine};
    if (mine.size() > static_cast<size_t>(INT_MAX))
      fail("a rank's part of a gather is more than 2 GB (internal)");
    const int size = static_cast<int>(mine.size());
    std::vector<int> sizes(mRank == 0 ? static_cast<size_t>(mSize) : 0);
    MPI_Request req;
    MPI_Igather(&size, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD, &req);
    waitFor(req);
    std::vector<int> offsets(sizes.size(), 0);
    int64_t total = 0;
    for (size_t r = 0; r < sizes.size(); ++r) {
      if (total + sizes[r] > INT_MAX) fail("the gathered parts are more than 2 GB (internal)");
      offsets[r] = static_cast<int>(total);
      total += sizes[r];
    }
    std::vector<char> all(static_cast<size_t>(total));
    MPI_Igatherv(mine.data(), size, MPI_BYTE, all.data(), sizes.data(), offsets.data(), MPI_BYTE, 0,
                 MPI_COMM_WORLD, &req);
    waitFor(req);
    std::vector<Bytes> parts;
    for (size_t r = 0; r < sizes.size(); ++r)
      parts.emplace_back(all.data() + offsets[r], static_cast<size_t>(sizes[r]));
    return parts;
  }

  void deal(const std::vector<int>& items, const Work& work, const Collect& collect,
            const std::function<std::string(int)>& describe) override {
    if (mSize == 1) {
      for (int item : items) {
        setStage(describe(item));
        collect(item, 0, work(item));
      }
      return;
    }
    if (mRank == 0)
      dealOnRoot(items, work, collect, describe);
    else
      workForRoot(work, describe);
    setStage(mRank == 0 ? "finishing" : "done, waiting for the other ranks");
  }

  void setStage(const std::string& stage) override { setRankStage(mRank, stage); }

  [[noreturn]] void fail(const std::string& message) override {
    std::string stage;
    {
      std::lock_guard<std::mutex> lock(mMutex);
      stage = mStages[static_cast<size_t>(mRank)];
    }
    std::fprintf(stderr, "radray: rank %d of %d failed while %s: %s\n", mRank, mSize, stage.c_str(),
                 message.c_str());
    std::fflush(stderr);
    ::signal(SIGTERM, SIG_DFL);  // the report is this line, not the stage table
    MPI_Abort(MPI_COMM_WORLD, 1);
    std::_Exit(1);
  }

 private:
  /// Records what `rank` does and rewrites the text the SIGTERM handler prints.
  void setRankStage(int rank, const std::string& stage) {
    std::lock_guard<std::mutex> lock(mMutex);
    mStages[static_cast<size_t>(rank)] = stage;
    std::string text;
    if (mRank == 0) {
      text =
          "radray: the MPI job was stopped (mpirun's message names the rank that ended it); "
          "rank 0's record of what each rank was doing then:\n";
      for (int r = 0; r < mSize; ++r)
        text += "  rank " + std::to_string(r) + ": " + mStages[static_cast<size_t>(r)] + "\n";
      text +=
          "radray: outputs are written whole or not at all; "
          "`--resume` renders only the views not written yet\n";
    } else {
      text = "radray: rank " + std::to_string(mRank) + " was stopped while " + stage + "\n";
    }
    const int next = 1 - gStatus.active.load();
    std::snprintf(gStatus.text[next], sizeof(gStatus.text[next]), "%s", text.c_str());
    gStatus.active.store(next);
  }

  void dealOnRoot(const std::vector<int>& items, const Work& work, const Collect& collect,
                  const std::function<std::string(int)>& describe) {
    std::mutex queueMutex;
    size_t next = 0;
    std::deque<std::pair<int, Bytes>> localDone;
    std::string localError;
    std::atomic<bool> localFinished{false};
    auto take = [&]() -> int {
      std::lock_guard<std::mutex> lock(queueMutex);
      return next < items.size() ? items[next++] : -1;
    };
    // Rank 0's own share, on a thread of its own (it calls no MPI).
    std::thread local([&] {
      for (int item; (item = take()) >= 0;) {
        setRankStage(0, describe(item));
        Bytes result;
        try {
          result = work(item);
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(queueMutex);
          localError = e.what();
          break;
        }
        std::lock_guard<std::mutex> lock(queueMutex);
        localDone.emplace_back(item, std::move(result));
      }
      if (localError.empty()) setRankStage(0, "dealing (its own share done)");
      localFinished = true;
    });
    auto failHere = [&](const std::string& message) {
      local.detach();  // MPI_Abort ends the process with the thread
      fail(message);
    };
    int workers = mSize - 1;
    size_t collected = 0;
    Backoff backoff;
    std::vector<char> buffer;
    try {
      while (collected < items.size() || workers > 0 || !localFinished) {
        bool busy = false;
        for (;;) {
          std::pair<int, Bytes> done;
          {
            std::lock_guard<std::mutex> lock(queueMutex);
            if (!localError.empty()) break;
            if (localDone.empty()) break;
            done = std::move(localDone.front());
            localDone.pop_front();
          }
          collect(done.first, 0, std::move(done.second));
          ++collected;
          busy = true;
        }
        std::string error;
        {
          std::lock_guard<std::mutex> lock(queueMutex);
          error = localError;
        }
        if (!error.empty()) failHere(error);
        int flag = 0;
        MPI_Status status;
        MPI_Iprobe(MPI_ANY_SOURCE, kTagResult, MPI_COMM_WORLD, &flag, &status);
        if (flag) {
          int count = 0;
          MPI_Get_count(&status, MPI_BYTE, &count);
          buffer.resize(static_cast<size_t>(std::max(count, 0)));
          MPI_Recv(buffer.data(), count, MPI_BYTE, status.MPI_SOURCE, kTagResult, MPI_COMM_WORLD,
                   MPI_STATUS_IGNORE);
          int32_t item = -1;
          if (count >= 4) std::memcpy(&item, buffer.data(), 4);
          if (item >= 0) {
            collect(item, status.MPI_SOURCE, Bytes(buffer.data() + 4, buffer.size() - 4));
            ++collected;
          }
          int32_t assign = take();
          MPI_Send(&assign, 1, MPI_INT32_T, status.MPI_SOURCE, kTagAssign, MPI_COMM_WORLD);
          if (assign < 0) {
            --workers;
            setRankStage(status.MPI_SOURCE, "done, waiting for the other ranks");
          } else {
            setRankStage(status.MPI_SOURCE, describe(assign));
          }
          busy = true;
        }
        if (busy)
          backoff.reset();
        else
          backoff.idle();
      }
    } catch (const std::exception& e) {
      setRankStage(0, "collecting the results");
      failHere(e.what());
    }
    local.join();
  }

  void workForRoot(const Work& work, const std::function<std::string(int)>& describe) {
    Bytes message(4, '\0');
    const int32_t none = -1;
    std::memcpy(message.data(), &none, 4);
    for (;;) {
      if (message.size() > static_cast<size_t>(INT_MAX))
        fail("a result of more than 2 GB (use smaller tiles)");
      MPI_Request req;
      MPI_Isend(message.data(), static_cast<int>(message.size()), MPI_BYTE, 0, kTagResult, MPI_COMM_WORLD,
                &req);
      waitFor(req);
      int32_t item = -1;
      MPI_Irecv(&item, 1, MPI_INT32_T, 0, kTagAssign, MPI_COMM_WORLD, &req);
      waitFor(req);
      if (item < 0) return;
      setStage(describe(item));
      Bytes result;
      try {
        result = work(item);
      } catch (const std::exception& e) {
        fail(e.what());
      }
      setStage("waiting for rank 0 after " + describe(item));
      message.assign(4, '\0');
      std::memcpy(message.data(), &item, 4);
      message += result;
    }
  }

  int mRank = 0;
  int mSize = 1;
  std::mutex mMutex;
  std::vector<std::string> mStages;
};

/// Launched by mpirun (Open MPI), mpiexec (MPICH's Hydra) or a PMIx/PMI launcher such as
/// srun: only then is MPI initialized, so a plain `radray` never starts MPI's runtime.
bool launchedByMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

bool gStarted = false;

}  // namespace

std::unique_ptr<Cluster> startCluster(int& argc, char**& argv) {
  if (!launchedByMpi()) return std::make_unique<LocalCluster>();
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  gStarted = true;
  return std::make_unique<MpiCluster>();
}

void stopCluster() {
  if (gStarted) MPI_Finalize();
  gStarted = false;
}

}  // namespace radray::cli
