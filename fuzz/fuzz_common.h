// Shared by the libFuzzer targets: the loaders read files, so each input is written
// to a per-process temporary file with the extension the loader expects.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

namespace radray::fuzz {

/// Writes `data` to /tmp/radray_fuzz_<pid><ext> (overwritten for every input).
inline std::string writeInput(const uint8_t* data, size_t size, const std::string& ext) {
  const std::string path = "/tmp/radray_fuzz_" + std::to_string(getpid()) + ext;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) __builtin_trap();
  if (size > 0) std::fwrite(data, 1, size, f);
  std::fclose(f);
  return path;
}

}  // namespace radray::fuzz
