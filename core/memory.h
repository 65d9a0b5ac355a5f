// What the machine has and what the process holds, for memory budgets.
#pragma once

#include <cstdint>

namespace radray {

/// The machine's physical memory in bytes (0 if unknown).
uint64_t physicalMemoryBytes();
/// The process's resident memory now, in bytes (0 if unknown).
uint64_t residentBytes();

}  // namespace radray
