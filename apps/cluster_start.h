// The job's ranks for the program (integrate/cluster.h): MPI's when the program was
// launched by mpirun and built with RADRAY_MPI (apps/mpi/mpi_cluster.cpp), else one process.
#pragma once

#include <memory>

#include "integrate/cluster.h"

namespace radray::cli {

/// Initializes MPI when mpirun (or another MPI launcher) started the program; otherwise,
/// or without MPI in the build, the one-process LocalCluster. Call once, first thing.
std::unique_ptr<Cluster> startCluster(int& argc, char**& argv);
/// Finalizes MPI when startCluster initialized it.
void stopCluster();

}  // namespace radray::cli
