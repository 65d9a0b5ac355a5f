// startCluster without MPI in the build (RADRAY_MPI off or MPI not found): one process.
#ifndef RADRAY_WITH_MPI
#include "apps/cluster_start.h"

#include <cstdlib>
#include <string>

namespace radray::cli {

std::unique_ptr<Cluster> startCluster(int&, char**&) {
  // Started by mpirun with more than one rank: each process would do the whole job.
  const char* n = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (!n) n = std::getenv("PMI_SIZE");
  const char* rank = std::getenv("OMPI_COMM_WORLD_RANK");
  if (!rank) rank = std::getenv("PMI_RANK");
  if (n && std::atoi(n) > 1 && rank && std::atoi(rank) != 0) throw PeerFailed();  // rank 0 says why
  if (n && std::atoi(n) > 1)
    throw Error(
        "this radray was built without MPI (RADRAY_MPI off or MPI not found), so the " + std::string(n) +
        " processes mpirun started would each do the whole job; rebuild with libopenmpi-dev installed, or "
        "run one process");
  return std::make_unique<LocalCluster>();
}
void stopCluster() {}

}  // namespace radray::cli
#endif
