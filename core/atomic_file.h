// Files that appear whole or not at all: written under a temporary name in the target's
// folder, then renamed onto the target (a rename within one folder is atomic on POSIX).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

namespace radray {

/// The temporary of one atomic write. Write to path(), then commit(); the temporary is
/// removed unless commit() moved it into place.
class AtomicFile {
 public:
  /// ".<name>.tmp-<pid>-<thread>-<ns><ext>" beside `target`: unique per process, thread and
  /// instant without any shared counter; `ext` keeps writers that go by the extension
  /// (OIIO, assimp) choosing the right format.
  explicit AtomicFile(std::filesystem::path target, const std::string& ext = "");
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// The temporary name: write here.
  const std::filesystem::path& path() const { return mPath; }
  const std::filesystem::path& target() const { return mTarget; }
  /// Renames the temporary onto the target; false, with `ec`, when the rename fails.
  bool commit(std::error_code& ec);

 private:
  std::filesystem::path mTarget;
  std::filesystem::path mPath;
  bool mCommitted = false;
};

/// Writes `bytes` to `path` atomically (AtomicFile); the folder must exist. Throws Error
/// "cannot write '<path>'" when the write fails, with ": <reason>" when the rename does.
void writeFileAtomically(const std::string& path, std::string_view bytes);

}  // namespace radray
