// SPDX-License-Identifier: BSD-3-Clause
#include "temp_dir.hpp"

#include <unistd.h>

#include <system_error>

#include <gtest/gtest.h>

namespace parmg::test {

namespace fs = std::filesystem;

TempDir::TempDir(const std::string& tag, Create create) {
  std::string name = "parmg_" + tag + "_" + std::to_string(::getpid());
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info())
    name += "_" + std::string(info->name());
  path_ = fs::temp_directory_path() / name;
  fs::remove_all(path_);
  if (create == Create::kYes) fs::create_directories(path_);
}

// Never throws: a destructor may run while a failed assertion unwinds the test.
TempDir::~TempDir() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

}  // namespace parmg::test
