// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/lidar_pcd_bin.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "parmg/core/error.hpp"
#include "temp_dir.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

const fs::path kRealSweep = fs::path(PARMG_FIXTURES_DIR) / "nuscenes_lidar" /
                            "n015-2018-07-24-11-22-45+0800__LIDAR_TOP__1532402927647951.pcd.bin";

void WriteBytes(const fs::path& path, const std::vector<float>& values, std::size_t extra_bytes = 0) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * 4));
  for (std::size_t i = 0; i < extra_bytes; ++i) out.put('\0');
}

std::string ErrorOf(const fs::path& path) {
  try {
    (void)ReadLidarPcdBin(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The facts its README measured: 34 688 points, intensity integer 0..255 with median 12, every
// ring 0..31, 8 274 points within 1 m in x and y.
TEST(LidarPcdBin, ReadsTheRealSweepAsItsReadmeDescribesIt) {
  const std::vector<LidarPoint> points = ReadLidarPcdBin(kRealSweep);
  ASSERT_EQ(points.size(), 34688U);
  std::vector<float> intensity;
  std::vector<int> rings(32, 0);
  std::size_t near = 0;
  for (const LidarPoint& p : points) {
    intensity.push_back(p.intensity);
    EXPECT_EQ(p.intensity, std::round(p.intensity));
    ASSERT_GE(p.ring, 0.0F);
    ASSERT_LE(p.ring, 31.0F);
    ++rings[static_cast<std::size_t>(p.ring)];
    if (std::abs(p.x) < 1.0F && std::abs(p.y) < 1.0F) ++near;
  }
  std::nth_element(intensity.begin(), intensity.begin() + intensity.size() / 2, intensity.end());
  EXPECT_EQ(intensity[intensity.size() / 2], 12.0F);
  EXPECT_EQ(*std::max_element(intensity.begin(), intensity.end()), 255.0F);
  EXPECT_EQ(std::count(rings.begin(), rings.end(), 0), 0);
  EXPECT_EQ(near, 8274U);
}

TEST(LidarPcdBin, WritesWhatItReads) {
  test::TempDir dir("lidar_pcd_bin");
  const std::vector<LidarPoint> points = {{1.5F, -2.0F, 0.25F, 17.0F, 3.0F}, {-40.0F, 0.0F, -1.5F, 255.0F, kRadarRing}};
  WriteLidarPcdBin(dir / "a.pcd.bin", points);
  EXPECT_EQ(fs::file_size(dir / "a.pcd.bin"), 40U);
  const std::vector<LidarPoint> back = ReadLidarPcdBin(dir / "a.pcd.bin");
  ASSERT_EQ(back.size(), 2U);
  EXPECT_EQ(back[1].x, -40.0F);
  EXPECT_EQ(back[1].ring, kRadarRing);
  EXPECT_EQ(back[0].intensity, 17.0F);
  // The bytes are the floats in order, as numpy.fromfile(..., float32).reshape(-1, 5) reads them.
  std::ifstream in(dir / "a.pcd.bin", std::ios::binary);
  float first[5];
  in.read(reinterpret_cast<char*>(first), sizeof first);
  EXPECT_EQ(first[0], 1.5F);
  EXPECT_EQ(first[4], 3.0F);
  // No temporary file is left beside it.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
  // An empty sweep is a file of 0 bytes, read back as no point.
  WriteLidarPcdBin(dir / "empty.pcd.bin", {});
  EXPECT_TRUE(ReadLidarPcdBin(dir / "empty.pcd.bin").empty());
}

TEST(LidarPcdBin, RefusesTruncatedNonFiniteAndMissingFilesNamingThem) {
  test::TempDir dir("lidar_pcd_bin");
  WriteBytes(dir / "cut.pcd.bin", {1, 2, 3, 4, 5, 6, 7});
  EXPECT_EQ(ErrorOf(dir / "cut.pcd.bin"),
            (dir / "cut.pcd.bin").string() +
                ": 28 bytes is not a whole number of 20-byte points (x, y, z, intensity, ring float32): truncated "
                "or not a nuScenes .pcd.bin");
  WriteBytes(dir / "nan.pcd.bin", {1, 2, 3, 4, 5, 6, 7, std::numeric_limits<float>::quiet_NaN(), 9, 10});
  EXPECT_EQ(ErrorOf(dir / "nan.pcd.bin"), (dir / "nan.pcd.bin").string() + ": point 1 field z is NaN");
  WriteBytes(dir / "inf.pcd.bin", {1, 2, 3, std::numeric_limits<float>::infinity(), 5});
  EXPECT_EQ(ErrorOf(dir / "inf.pcd.bin"), (dir / "inf.pcd.bin").string() + ": point 0 field intensity is infinite");
  // Large finite values whose sum overflows are still points.
  WriteBytes(dir / "big.pcd.bin", {3e38F, 3e38F, 3e38F, 3e38F, 3e38F});
  EXPECT_EQ(ReadLidarPcdBin(dir / "big.pcd.bin").size(), 1U);
  EXPECT_EQ(ErrorOf(dir / "none.pcd.bin").rfind((dir / "none.pcd.bin").string() + ": cannot open LiDAR sweep: ", 0),
            0U);
  // A folder is no sweep, and cannot be written over.
  fs::create_directories(dir / "folder.pcd.bin");
  EXPECT_EQ(ErrorOf(dir / "folder.pcd.bin"), (dir / "folder.pcd.bin").string() + ": not a file");
  EXPECT_THROW(WriteLidarPcdBin(dir / "folder.pcd.bin", {{}}), InputError);
}

}  // namespace
}  // namespace parmg
