// SPDX-License-Identifier: BSD-3-Clause
// Reading back what the code under test wrote.
#pragma once

#include <filesystem>
#include <string>

namespace parmg::test {

/// The whole file as bytes (binary mode: what is on disk, byte for byte); "" if it cannot be
/// opened, so a missing output fails the comparison that follows rather than the read.
std::string Slurp(const std::filesystem::path& path);

}  // namespace parmg::test
