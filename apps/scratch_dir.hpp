// SPDX-License-Identifier: BSD-3-Clause
// A temporary folder for a bench's simulated scenes, under $TMPDIR (else /tmp), removed with
// everything in it when it goes.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "parmg/core/error.hpp"

namespace parmg::cli {

struct ScratchDir {
  std::filesystem::path path;
  explicit ScratchDir(const std::string& tag) {
    const char* base = std::getenv("TMPDIR");
    std::string pattern =
        (std::filesystem::path(base != nullptr && *base != '\0' ? base : "/tmp") / ("parmg-" + tag + "-XXXXXX"))
            .string();
    if (::mkdtemp(pattern.data()) == nullptr) throw InputError(pattern + ": cannot create a temporary folder");
    path = pattern;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
};

}  // namespace parmg::cli
