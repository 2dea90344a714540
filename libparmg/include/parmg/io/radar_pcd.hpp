// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "parmg/core/radar_scan.hpp"

namespace parmg {

/// One FIELDS entry of a PCD header with its SIZE, TYPE and COUNT.
struct PcdField {
  std::string name;
  int size_bytes = 0;  ///< 1, 2, 4 or 8.
  char type = 'F';     ///< 'F' float, 'I' signed, 'U' unsigned integer.
  int count = 1;       ///< Elements per point.
};

/// A validated PCD v0.7 header.
struct PcdHeader {
  std::string version;
  std::vector<PcdField> fields;
  std::uint64_t width = 0;
  std::uint64_t height = 0;
  std::array<double, 7> viewpoint{0, 0, 0, 1, 0, 0, 0};  ///< tx ty tz qw qx qy qz.
  std::uint64_t points = 0;
  std::string data;                    ///< "ascii", "binary" or "binary_compressed".
  std::uint64_t header_bytes = 0;      ///< Offset of the first data byte.
  std::uint64_t point_step_bytes = 0;  ///< Sum of size · count over the fields.
};

/// Which decoder read a PCD's point block.
enum class PcdBodyDecoder {
  kNone,            ///< Nothing to decode (POINTS 0).
  kNuScenesRecord,  ///< DATA binary with exactly the nuScenes record: decoded by our field table.
  kPcl,             ///< ascii, binary_compressed or another binary record: PCL's body decoders.
};

/// A nuScenes radar point cloud as read from its PCD file.
struct RadarPcd {
  PcdHeader header;
  /// All points of the file in file order; empty when the file is an empty cloud
  /// (zero points, or a NaN in the first point: the nuScenes devkit's marker).
  std::vector<RadarDetection> detections;
  bool empty_by_nan_marker = false;
  std::uint64_t file_bytes = 0;
  /// Bytes after the binary point block (nuScenes pads files to 4096 + 43·N bytes).
  std::uint64_t trailing_bytes = 0;
  bool trailing_bytes_all_zero = true;
  PcdBodyDecoder decoder = PcdBodyDecoder::kNone;
};

/// The parts of a nuScenes sample_data file name: `<log>__<CHANNEL>__<timestamp_us>.pcd`.
struct NuScenesFileName {
  std::string log;
  std::string channel;
  std::int64_t stamp_us = 0;
};

/// Reads and validates the header of a PCD file.
/// Throws InputError "<path>: <what is wrong>" for a missing file, a directory, a truncated or
/// inconsistent header (FIELDS/SIZE/TYPE/COUNT disagree, WIDTH·HEIGHT != POINTS, bad DATA).
PcdHeader ReadPcdHeader(const std::filesystem::path& path);

/// Reads a nuScenes radar PCD (ascii, binary or binary_compressed) with all 18 fields.
/// Throws InputError naming the file for everything ReadPcdHeader rejects, a missing required
/// field, a COUNT other than 1, a data block shorter than POINTS needs, declared POINTS that
/// reach into the nuScenes zero padding, or a value that does not fit its field's C++ type.
/// The header is parsed once, and drives the body: DATA binary with exactly the nuScenes record
/// is decoded directly; any other record, ascii and binary_compressed by PCL's body decoders
/// (other fields, orders and wider or floating types are accepted and converted by name).
RadarPcd ReadRadarPcd(const std::filesystem::path& path);

/// Writes detections as a nuScenes radar PCD, byte for byte in the layout of the real files: PCD
/// v0.7, DATA binary, the 18 fields as packed 43-byte records (header text and records from
/// kNuScenesRadarFields, as PCL's writer spells them), zero padding to 4096 + 43·N bytes.
/// No detections: one point with NaN in the float fields, the devkit's empty marker.
/// Atomic (temporary file, then rename); throws InputError naming 'path' if it cannot be written.
void WriteRadarPcd(const std::filesystem::path& path, const std::vector<RadarDetection>& detections);

/// Parses a nuScenes file name; nullopt if it does not follow the pattern.
std::optional<NuScenesFileName> ParseNuScenesFileName(std::string_view file_name);

}  // namespace parmg
