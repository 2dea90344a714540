// SPDX-License-Identifier: BSD-3-Clause
// Reading back what the code under test wrote.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace parmg::test {

/// The whole file as bytes (binary mode: what is on disk, byte for byte); "" if it cannot be
/// opened, so a missing output fails the comparison that follows rather than the read.
std::string Slurp(const std::filesystem::path& path);

/// A CSV file the code under test wrote (a header line, then rows; no quoting), as one map from
/// column name to field per row; empty if it cannot be opened. A row with more fields than the
/// header throws std::out_of_range, so the test fails on it.
using CsvRows = std::vector<std::map<std::string, std::string>>;
CsvRows ReadCsv(const std::filesystem::path& path);

}  // namespace parmg::test
