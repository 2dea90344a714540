// SPDX-License-Identifier: BSD-3-Clause
// A scratch folder per test, the one fixture the file-writing tests all need.
#pragma once

#include <filesystem>
#include <string>

namespace parmg::test {

/// A scratch folder `<temp>/parmg_<tag>_<pid>_<test name>`, removed with everything in it when
/// the TempDir goes. The process id and the running test's name make it unique: ctest runs every
/// test in a process of its own, in parallel, and a test must never see another one's files.
/// A leftover of the same name (a crashed earlier run whose pid came round again) is removed first.
class TempDir {
 public:
  /// kNo: only the path, for code under test that must create the folder itself (`parmg map
  /// --out`, the simulator, the ground-truth writer).
  enum class Create { kYes, kNo };

  explicit TempDir(const std::string& tag, Create create = Create::kYes);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::filesystem::path& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

}  // namespace parmg::test
