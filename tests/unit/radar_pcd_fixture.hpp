// SPDX-License-Identifier: BSD-3-Clause
// What the PCD reader's tests share (radar_pcd_test.cpp, radar_pcd_fields_test.cpp): the three
// real nuScenes sweeps of the fixtures and RadarPcdFiles, a scratch folder to write variants of
// them into with the checks of an expected error, and PCL's own ascii and binary_compressed copies.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

#include <gtest/gtest.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include "files.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/radar_pcd.hpp"
#include "temp_dir.hpp"

namespace parmg::test {

inline const std::filesystem::path kFixtures = std::filesystem::path(PARMG_FIXTURES_DIR) / "nuscenes_radar";
inline const std::filesystem::path kBackLeft =
    kFixtures / "RADAR_BACK_LEFT/n015-2018-07-25-16-15-50+0800__RADAR_BACK_LEFT__1532506682462345.pcd";
inline const std::filesystem::path kBackRight =
    kFixtures / "RADAR_BACK_RIGHT/n008-2018-08-01-15-34-25-0400__RADAR_BACK_RIGHT__1533152711219287.pcd";
inline const std::filesystem::path kFront =
    kFixtures / "RADAR_FRONT/n008-2018-05-21-11-06-59-0400__RADAR_FRONT__1526915243042374.pcd";

class RadarPcdFiles : public ::testing::Test {
 protected:
  std::filesystem::path Write(const std::string& name, const std::string& bytes) const {
    const std::filesystem::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }

  // The front sweep split at the end of its DATA line.
  static std::pair<std::string, std::string> FrontHeaderAndBody() {
    const std::string all = Slurp(kFront);
    const std::size_t end = all.find("DATA binary\n") + std::string("DATA binary\n").size();
    return {all.substr(0, end), all.substr(end)};
  }

  static std::string Replace(std::string s, const std::string& from, const std::string& to) {
    const std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) s.replace(at, from.size(), to);
    return s;
  }

  // Expects ReadRadarPcd to throw an InputError naming the file and containing 'phrase'.
  static void ExpectError(const std::filesystem::path& path, const std::string& phrase) {
    try {
      const RadarPcd pcd = ReadRadarPcd(path);
      ADD_FAILURE() << path << ": read " << pcd.detections.size() << " points, expected an error with '" << phrase
                    << "'";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path.string() + ": ", 0), 0U) << what;
      EXPECT_NE(what.find(phrase), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << "one line: " << what;
    }
  }

  // PCL's own copies of 'source' (read by PCL, written by its writer): ascii with 9 digits as
  // <stem>_ascii.pcd and binary_compressed as <stem>_compressed.pcd. Call it inside
  // ASSERT_NO_FATAL_FAILURE.
  void WritePclCopies(const std::filesystem::path& source, const std::string& stem, std::filesystem::path& ascii,
                      std::filesystem::path& compressed) const {
    pcl::PCDReader reader;
    pcl::PCLPointCloud2 cloud;
    ASSERT_EQ(reader.read(source.string(), cloud), 0);
    ascii = dir_ / (stem + "_ascii.pcd");
    compressed = dir_ / (stem + "_compressed.pcd");
    pcl::PCDWriter writer;
    ASSERT_EQ(writer.writeASCII(ascii.string(), cloud, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity(), 9), 0);
    ASSERT_EQ(writer.writeBinaryCompressed(compressed.string(), cloud), 0);
  }

  const test::TempDir tmp_{"pcd"};
  const std::filesystem::path dir_ = tmp_.path();
};

}  // namespace parmg::test
