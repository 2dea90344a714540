// SPDX-License-Identifier: BSD-3-Clause
// Internal to radar_pcd*.cpp: the validating PCD header parser and the file reads it shares with
// the body decoder, so that ReadRadarPcd reads each byte once and parses the header once.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "parmg/io/radar_pcd.hpp"

namespace parmg::pcd_detail {

// A header longer than this is not a PCD header; real radar headers are ~370 bytes.
inline constexpr std::size_t kMaxHeaderBytes = 64 * 1024;

/// Throws InputError "<path>: <what>".
[[noreturn]] void Fail(const std::filesystem::path& path, const std::string& what);

/// The space- or tab-separated tokens of one line.
std::vector<std::string_view> Tokens(std::string_view line);

/// Checks that 'path' is a non-empty regular file and returns its size.
std::uint64_t CheckedFileBytes(const std::filesystem::path& path);

/// The bytes [offset, offset + count) of a file; fewer if the file ends first.
std::string ReadBytes(const std::filesystem::path& path, std::uint64_t offset, std::uint64_t count);

/// Parses and validates the header at the start of 'text' (the file's first bytes, at most
/// kMaxHeaderBytes of them) of a file of 'file_bytes' bytes. Throws InputError naming 'path'.
PcdHeader ParsePcdHeader(const std::filesystem::path& path, std::string_view text, std::uint64_t file_bytes);

}  // namespace parmg::pcd_detail
