// SPDX-License-Identifier: BSD-3-Clause
// What the PCD reader's tests share (radar_pcd_test.cpp, radar_pcd_fields_test.cpp): the three
// real nuScenes sweeps of the fixtures and RadarPcdFiles, a scratch folder to write variants of
// them into with the checks of an expected error.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

#include <gtest/gtest.h>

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

  const test::TempDir tmp_{"pcd"};
  const std::filesystem::path dir_ = tmp_.path();
};

}  // namespace parmg::test
