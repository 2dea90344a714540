// SPDX-License-Identifier: BSD-3-Clause
// Plain sequence directories: cycles, interpolated poses (MRPT), and named errors.
#include "parmg/io/sequence_dir.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "parmg/core/error.hpp"
#include "temp_dir.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

class SequenceDir : public ::testing::Test {
 protected:
  void SetUp() override {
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
  void Write(const std::string& name, const std::string& text) const { std::ofstream(dir_ / name) << text; }
  void ExpectError(const std::string& phrase) const {
    try {
      LoadSequenceDir(dir_);
      ADD_FAILURE() << "no error; expected '" << phrase << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    }
  }
  const test::TempDir tmp_{"seq"};
  const fs::path dir_ = tmp_.path();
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

namespace parmg {
namespace {

TEST_F(SequenceDir, PolarDetectionsWithRcsInSquareMetresAndEgoCompensation) {
  // The ego drives +x at 10 m/s (poses 0 .. 1 s); sensor F looks forward from (3.4, 0, 0.5).
  Write("ego_poses.csv", "timestamp_us,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1000000,10,0,0,1,0,0,0\n");
  // A static target 20 m ahead, 30° left, 5.739° up: it closes at 10 m/s · cos 30° cos 5.739°.
  const double closing = -10.0 * std::cos(M_PI / 6) * std::cos(5.739 * M_PI / 180);
  Write("detections.csv",
        "timestamp_us,sensor,range_m,azimuth_deg,elevation_deg,radial_speed_mps,rcs_m2\n"
        "500000,F,20,30,5.739," +
            std::to_string(closing) +
            ",4\n"
            "500000,F,10,0,0,0,0.01\n");
  const Sequence seq = LoadSequenceDir(dir_);
  ASSERT_EQ(seq.scans.size(), 1U);
  const auto& d = seq.scans[0].scan.detections;
  ASSERT_EQ(d.size(), 2U);
  const double el = 5.739 * M_PI / 180;
  EXPECT_NEAR(d[0].x_m, 20 * std::cos(el) * std::cos(M_PI / 6), 1e-5);
  EXPECT_NEAR(d[0].y_m, 20 * std::cos(el) * std::sin(M_PI / 6), 1e-5);
  EXPECT_NEAR(d[0].z_m, 20 * std::sin(el), 1e-5);
  EXPECT_NEAR(d[0].rcs_dbsm, 10 * std::log10(4.0), 1e-5);  // 6.02 dBsm
  EXPECT_NEAR(d[1].rcs_dbsm, -20.0, 1e-5);                 // 0.01 m²
  // Relative radial speed split along the line of sight; compensated: the target does not move.
  EXPECT_NEAR(d[0].vx_mps, closing * std::cos(el) * std::cos(M_PI / 6), 1e-4);
  EXPECT_NEAR(d[0].vx_comp_mps, 0.0, 1e-4);
  EXPECT_NEAR(d[0].vy_comp_mps, 0.0, 1e-4);
  // A target dead ahead with zero relative speed moves with the ego: +10 m/s compensated.
  EXPECT_NEAR(d[1].vx_comp_mps, 10.0, 1e-4);
}

TEST_F(SequenceDir, ValuesBeyondTheirTypesAreNamed) {
  // Found by tests/fuzz (sequence_dir) or with it: each was read before, some undefined (UBSan).
  const std::string header = "timestamp_us,sensor,x,y,z,rcs,vx_comp,vy_comp,id\n";
  Write("detections.csv", header + "500000,F,1,0,0,0,0,0,1e10\n");  // cast to int16
  ExpectError("detections.csv:2: column 'id': 1e10 is not an integer in [-32768, 32767]");
  Write("detections.csv", header + "500000,F,1,0,0,0,0,0,7.5\n");
  ExpectError("detections.csv:2: column 'id': 7.5 is not an integer in [-32768, 32767]");
  Write("detections.csv", header + "500000,F,1e300,0,0,0,0,0,7\n");  // an infinite float
  ExpectError("detections.csv:2: column 'x': '1e300' does not fit a 32-bit float");
  Write("detections.csv", header + "500000,F,1\r2,0,0,0,0,0,7\n");  // one line in the message
  ExpectError("column 'x': '1\\r2' is not a finite number");
  SetUp();
  // MRPT's clock counts 100 ns in 64 bits (the conversion overflowed).
  Write("ego_poses.csv", "timestamp_us,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n9223372036854775807,1,0,0,1,0,0,0\n");
  ExpectError("ego_poses.csv:3: column 'timestamp_us': 9223372036854775807 us is beyond the +-922337203685477580 us");
  // Finite poses whose interpolation is not.
  Write("ego_poses.csv", "timestamp_us,x,y,z,qw,qx,qy,qz\n0,1e308,0,0,1,0,0,0\n1000000,-1e308,0,0,1,0,0,0\n");
  ExpectError("ego_poses.csv: the pose interpolated at 500000 us is not finite");
  SetUp();
  // Keys and names that are no text (yaml-cpp's exception escaped), or not UTF-8.
  Write("sequence.yaml", "name: lab\n? [sensors]\n: 1\n");
  ExpectError("sequence.yaml: a key must be text, got [sensors]");
  Write("sequence.yaml", "name: {a: 1}\nsensors:\n  - {name: F}\n");
  ExpectError("sequence.yaml: name: must be text, got {a: 1}");
  Write("sequence.yaml", "sensors:\n  - {name: F, {x: 1}: 2}\n");
  ExpectError("sequence.yaml: sensors[0]: a key must be text, got {x: 1}");
  Write("sequence.yaml", "sensors:\n  - {name: F\xf8}\n");
  ExpectError("sequence.yaml: sensors[0].name: is not UTF-8 text");
}

TEST_F(SequenceDir, PolarBadValuesNameTheColumn) {
  Write("detections.csv",
        "timestamp_us,sensor,range_m,azimuth_deg,elevation_deg,radial_speed_mps,rcs_m2\n"
        "500000,F,20,30,0,0,0\n");
  ExpectError("detections.csv:2: column 'rcs_m2': 0 must be positive (linear m², converted to dBsm)");
  Write("detections.csv",
        "timestamp_us,sensor,range_m,azimuth_deg,elevation_deg,radial_speed_mps,rcs_m2\n"
        "500000,F,-3,30,0,0,1\n");
  ExpectError("detections.csv:2: column 'range_m': -3 is negative");
  Write("detections.csv", "timestamp_us,sensor,range_m,azimuth_deg,radial_speed_mps,rcs_m2\n500000,F,20,30,0,1\n");
  ExpectError("elevation_deg");
}

TEST(SequenceUmrrFixture, StaticWorldCompensatesToStandingStill) {
  const Sequence seq = LoadSequenceDir(std::filesystem::path(PARMG_FIXTURES_DIR) / "sequence_umrr");
  ASSERT_EQ(seq.sensors.size(), 2U);
  EXPECT_EQ(seq.sensors[0].model, "umrr_ism");
  std::size_t n = 0;
  for (const SequenceScan& s : seq.scans) {
    for (const RadarDetection& d : s.scan.detections) {
      ++n;
      EXPECT_LT(std::hypot(d.vx_comp_mps, d.vy_comp_mps), 0.3F);  // noise 0.05 m/s, angles noisy
    }
  }
  EXPECT_GT(n, 2000U);
}

}  // namespace
}  // namespace parmg
