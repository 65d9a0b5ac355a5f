// Atomic file writes (core/atomic_file.h).
#include "core/atomic_file.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <thread>

#include "radray/error.h"

namespace radray {

namespace fs = std::filesystem;

namespace {

fs::path temporaryPath(const fs::path& target, const std::string& ext) {
  const auto tid = std::hash<std::thread::id>{}(std::this_thread::get_id());
  const auto ns = std::chrono::steady_clock::now().time_since_epoch().count();
  char suffix[96];
  std::snprintf(suffix, sizeof(suffix), ".tmp-%ld-%zx-%lld", static_cast<long>(::getpid()), tid,
                static_cast<long long>(ns));
  std::string name = target.filename().string();
  name.insert(name.begin(), '.');
  name += suffix;
  name += ext;
  return target.parent_path() / name;
}

}  // namespace

AtomicFile::AtomicFile(fs::path target, const std::string& ext)
    : mTarget(std::move(target)), mPath(temporaryPath(mTarget, ext)) {}

AtomicFile::~AtomicFile() {
  if (!mCommitted) {
    std::error_code ec;
    fs::remove(mPath, ec);
  }
}

bool AtomicFile::commit(std::error_code& ec) {
  fs::rename(mPath, mTarget, ec);
  if (ec) return false;
  mCommitted = true;
  return true;
}

void writeFileAtomically(const std::string& path, std::string_view bytes) {
  AtomicFile file{fs::path(path)};
  {
    std::ofstream out(file.path(), std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw Error("cannot write '" + path + "'");
  }
  std::error_code ec;
  if (!file.commit(ec)) throw Error("cannot write '" + path + "': " + ec.message());
}

}  // namespace radray
