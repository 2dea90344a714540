// SPDX-License-Identifier: BSD-3-Clause
// Private to parmg_io: comma-separated files read line by line with their errors named by file,
// line and column, and ego poses interpolated by MRPT (sequence directories, spinning-radar folders).
#pragma once

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <mrpt/poses/CPose3DInterpolator.h>
#include <Eigen/Geometry>

#include "parmg/core/error.hpp"

namespace parmg::io_detail {

/// A CSV file read line by line; fields split at commas (the formats have no quoting). Blank lines
/// and lines starting with '#' are skipped; the first other line is the header.
struct Csv {
  std::filesystem::path file;
  std::vector<std::string> header;
  std::vector<std::pair<std::size_t, std::vector<std::string>>> rows;  // (line number, fields)

  [[nodiscard]] std::size_t Column(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw InputError(file.string() + ": header lacks the column '" + name + "'");
    return static_cast<std::size_t>(it - header.begin());
  }
};

/// InputError naming the file: missing, empty, or a row whose field count is not the header's.
Csv ReadCsv(const std::filesystem::path& file);
/// A finite number; InputError naming file, line and column.
double Number(const Csv& csv, std::size_t line, std::size_t column, const std::string& text);
/// A finite number that a float holds.
float FloatNumber(const Csv& csv, std::size_t line, std::size_t column, const std::string& text);
/// An integer timestamp in microseconds within what MRPT's clock holds.
std::int64_t Stamp(const Csv& csv, std::size_t line, std::size_t column, const std::string& text);
/// MRPT's time point of a timestamp in microseconds.
mrpt::Clock::time_point TimeOf(std::int64_t stamp_us);

/// Poses over time, interpolated by MRPT (linear position, SLERP rotation) within [first, last].
struct EgoPoses {
  std::filesystem::path file;
  mrpt::poses::CPose3DInterpolator path;
  std::int64_t first = 0, last = 0;
  std::size_t count = 0;

  EgoPoses() { path.setInterpolationMethod(mrpt::poses::imLinearSlerp); }
  /// Adds the pose at t (any order; first and last follow).
  void Add(std::int64_t t, const Eigen::Isometry3d& pose);
  /// The pose at t, clamped to [first, last]; InputError naming the file if it is not finite.
  [[nodiscard]] Eigen::Isometry3d At(std::int64_t t) const;
};

/// ego_poses.csv (timestamp_us, x, y, z, qw, qx, qy, qz): strictly increasing timestamps, unit quaternions.
EgoPoses ReadEgoPoses(const std::filesystem::path& file);

}  // namespace parmg::io_detail
