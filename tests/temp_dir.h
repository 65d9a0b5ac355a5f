// A folder of a test's own under the system's temporary folder, removed at the end.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace radray::test {

struct TempDir {
  std::filesystem::path path;
  /// radray-test-PREFIX-SEED-TESTNAME: unique per test and per run of the suite.
  explicit TempDir(const std::string& prefix) {
    const auto* unit = ::testing::UnitTest::GetInstance();
    path = std::filesystem::temp_directory_path() /
           ("radray-test-" + prefix + "-" + std::to_string(unit->random_seed()) + "-" +
            unit->current_test_info()->name());
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (path / name).string(); }
  /// Writes `text` to the file `name` in the folder; returns its path.
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(file(name)) << text;
    return file(name);
  }
};

}  // namespace radray::test
