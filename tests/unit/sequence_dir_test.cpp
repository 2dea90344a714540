// SPDX-License-Identifier: BSD-3-Clause
// Plain sequence directories: cycles, interpolated poses (MRPT), and named errors.
#include "parmg/io/sequence_dir.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "parmg/core/error.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

class SequenceDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("parmg_seq_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    Write("sequence.yaml",
          "name: lab\nsensors:\n  - {name: F, translation: [3.4, 0, 0.5], rotation: [1, 0, 0, 0], model: umrr}\n"
          "  - {name: L, translation: [2.4, 0.8, 0.7], rotation: [0.7071067811865476, 0, 0, 0.7071067811865476]}\n");
    // 0 s at the origin heading +x; 1 s at (10, 0) heading +y (a 90° turn in place of a curve).
    Write(
        "ego_poses.csv",
        "timestamp_us,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1000000,10,0,0,0.7071067811865476,0,0,0.7071067811865476\n");
    Write("detections.csv",
          "timestamp_us,sensor,x,y,z,rcs,vx_comp,vy_comp,snr\n"
          "500000,L,5,1,0,3.5,0,0,12\n"
          "500000,F,10,0,0,-2,0.5,0,20\n"
          "250000,F,8,2,0,7,0,0,15\n"
          "500000,F,11,-1,0,1,0,0,9\n");
  }
  void TearDown() override { fs::remove_all(dir_); }
  void Write(const std::string& name, const std::string& text) const { std::ofstream(dir_ / name) << text; }
  void ExpectError(const std::string& phrase) const {
    try {
      LoadSequenceDir(dir_);
      ADD_FAILURE() << "no error; expected '" << phrase << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    }
  }
  fs::path dir_;
};

TEST_F(SequenceDir, CyclesInTimeOrderWithInterpolatedPoses) {
  const Sequence seq = LoadSequenceDir(dir_);
  EXPECT_EQ(seq.name, "lab");
  ASSERT_EQ(seq.sensors.size(), 2U);
  EXPECT_EQ(seq.sensors[0].model, "umrr");
  EXPECT_NEAR(seq.sensors[1].ego_from_sensor.linear()(1, 0), 1.0, 1e-12);  // L looks left
  EXPECT_EQ(seq.extra_columns, std::vector<std::string>({"snr"}));
  ASSERT_EQ(seq.scans.size(), 3U);  // (0.25 s, F), (0.5 s, F), (0.5 s, L)
  EXPECT_EQ(seq.scans[0].scan.stamp_us, 250000);
  EXPECT_EQ(seq.scans[1].scan.sensor, "F");
  EXPECT_EQ(seq.scans[2].scan.sensor, "L");
  EXPECT_EQ(seq.scans[1].scan.detections.size(), 2U);
  EXPECT_FLOAT_EQ(seq.scans[1].scan.detections[1].x_m, 11.0F);
  EXPECT_FLOAT_EQ(seq.scans[0].scan.detections[0].rcs_dbsm, 7.0F);
  // Absent quality columns pass the default filters.
  EXPECT_EQ(seq.scans[0].scan.detections[0].ambig_state, 3);
  EXPECT_EQ(seq.scans[0].scan.detections[0].invalid_state, 0);
  // Linear position, SLERP rotation: at 0.5 s, (5, 0) heading 45°; at 0.25 s, (2.5, 0) heading 22.5°.
  const Eigen::Isometry3d& half = seq.scans[1].world_from_ego;
  EXPECT_NEAR(half.translation().x(), 5.0, 1e-9);
  EXPECT_NEAR(std::atan2(half.linear()(1, 0), half.linear()(0, 0)), M_PI / 4, 1e-9);
  const Eigen::Isometry3d& quarter = seq.scans[0].world_from_ego;
  EXPECT_NEAR(quarter.translation().x(), 2.5, 1e-9);
  EXPECT_NEAR(std::atan2(quarter.linear()(1, 0), quarter.linear()(0, 0)), M_PI / 8, 1e-9);
}

TEST_F(SequenceDir, BadInputNamesFileLineAndColumn) {
  Write("detections.csv", "timestamp_us,sensor,x,y,z,rcs,vx_comp,vy_comp\n2000000,F,1,0,0,0,0,0\n");
  ExpectError("detections.csv:2: cycle at 2000000 us is outside the ego poses [0, 1000000] us (no extrapolation)");
  Write("detections.csv", "timestamp_us,sensor,x,y,z,rcs,vx_comp,vy_comp\n500000,FF,1,0,0,0,0,0\n");
  ExpectError("detections.csv:2: sensor 'FF' is not in sequence.yaml (closest: 'F')");
  Write("detections.csv", "timestamp_us,sensor,x,y,z,rcs,vx_comp,vy_comp\n500000,F,1,zero,0,0,0,0\n");
  ExpectError("detections.csv:2: column 'y': 'zero' is not a finite number");
  Write("detections.csv", "timestamp_us,sensor,x,y,z,rcs,vx_comp\n");
  ExpectError("detections.csv: header lacks the column 'vy_comp'");
  Write("detections.csv", "timestamp_us,sensor,x,y,z,rcs,vx_comp,vy_comp\n500000,F,1,0,0\n");
  ExpectError("detections.csv:2: 5 fields, the header has 8");
  SetUp();
  Write("ego_poses.csv", "timestamp_us,x,y,z,qw,qx,qy,qz\n10,0,0,0,1,0,0,0\n10,1,0,0,1,0,0,0\n");
  ExpectError("ego_poses.csv:3: timestamp 10 does not increase (previous 10)");
  Write("ego_poses.csv", "timestamp_us,x,y,z,qw,qx,qy,qz\n0,0,0,0,2,0,0,0\n");
  ExpectError("ego_poses.csv:2: rotation is not a unit quaternion");
  SetUp();
  Write("sequence.yaml", "name: lab\nsensor: []\n");
  ExpectError("sensor: unknown key (did you mean 'sensors'?)");
  Write("sequence.yaml", "name: lab\nsensors:\n  - {name: F, translaton: [0, 0, 0]}\n");
  ExpectError("sensors[0].translaton: unknown key (did you mean 'translation'?)");
  fs::remove(dir_ / "ego_poses.csv");
  ExpectError("sequence.yaml");  // still the first file checked
  SetUp();
  fs::remove(dir_ / "ego_poses.csv");
  ExpectError("ego_poses.csv: file not found");
}

}  // namespace
}  // namespace parmg
