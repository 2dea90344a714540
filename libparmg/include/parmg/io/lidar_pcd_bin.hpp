// SPDX-License-Identifier: BSD-3-Clause
// nuScenes LiDAR sweeps (`LIDAR_TOP/*.pcd.bin`): headerless float32 records of x, y, z [m, the
// sensor frame], intensity (0..255 as nuScenes stores it) and ring (the beam, 0..31 on the
// HDL-32E). What `parmg fuse` and `parmg fog` read and write (docs/lidar.md).
#pragma once

#include <cstddef>
#include <filesystem>
#include <vector>

namespace parmg {

/// One point of a `.pcd.bin` file, in the file's own layout (20 bytes, no padding).
struct LidarPoint {
  float x = 0.0F;
  float y = 0.0F;
  float z = 0.0F;
  float intensity = 0.0F;
  float ring = 0.0F;
};
static_assert(sizeof(LidarPoint) == 20, "LidarPoint is the file's 20-byte record");

/// The ring value of points that are not LiDAR returns (the radar map's points in a fused file):
/// no beam index of any spinning LiDAR is negative.
inline constexpr float kRadarRing = -1.0F;

/// Bytes per point in a `.pcd.bin` file.
inline constexpr std::size_t kLidarRecordBytes = sizeof(LidarPoint);

/// Reads a `.pcd.bin` file into 'out' (resized; its capacity is kept, so a caller reading sweep
/// after sweep allocates only for a larger one). InputError naming the file for a missing or
/// unreadable file, a size that is not a multiple of 20 bytes, or a value that is not finite
/// (naming the point and the field).
void ReadLidarPcdBin(const std::filesystem::path& path, std::vector<LidarPoint>& out);
std::vector<LidarPoint> ReadLidarPcdBin(const std::filesystem::path& path);

/// Reads a RADIATE `velo_lidar/<frame>.csv` sweep into 'out': text lines of x, y, z [m, the
/// LiDAR's frame: x right, y forward, z up], intensity and ring, no header. InputError naming the
/// file and line for a missing file, a line without five numbers or a value that is not finite.
void ReadLidarCsv(const std::filesystem::path& path, std::vector<LidarPoint>& out);

/// Writes 'points' as a `.pcd.bin` file atomically (a temporary file in the same folder, renamed
/// over 'path'); InputError naming the file if it cannot be written whole (a full disk, a size limit).
void WriteLidarPcdBin(const std::filesystem::path& path, const std::vector<LidarPoint>& points);

}  // namespace parmg
