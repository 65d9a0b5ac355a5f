#include "core/memory.h"

#include <unistd.h>

#include <cstdio>

namespace radray {

uint64_t physicalMemoryBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && size > 0 ? uint64_t(pages) * uint64_t(size) : 0;
}

uint64_t residentBytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  unsigned long long total = 0, resident = 0;
  const int n = std::fscanf(f, "%llu %llu", &total, &resident);
  std::fclose(f);
  const long size = sysconf(_SC_PAGE_SIZE);
  return n == 2 && size > 0 ? resident * uint64_t(size) : 0;
}

}  // namespace radray
