// SPDX-License-Identifier: BSD-3-Clause
// Spinning-radar folders: synthetic Oxford-format and RADIATE folders with known bytes, their
// poses, the scene they make, and each bad input named.
#include "parmg/io/navtech_polar.hpp"

#include <cmath>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "parmg/core/accuracy.hpp"
#include "parmg/core/ego_view.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/lidar_pcd_bin.hpp"
#include "parmg/io/lidar_reference.hpp"
#include "parmg/pipeline/scene_run.hpp"
#include "temp_dir.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

void Write(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

// An Oxford row: stamp (8 bytes LE), counter (2 bytes LE), valid flag, then 'bins' power bytes.
struct OxRow {
  std::int64_t stamp;
  int counter;
  int valid = 255;
  int strong_bin = -1;  // this bin holds 200, the others 10
};

void WriteOxfordPng(const fs::path& file, const std::vector<OxRow>& rows, int bins) {
  cv::Mat img(static_cast<int>(rows.size()), 11 + bins, CV_8UC1, cv::Scalar(10));
  for (int r = 0; r < img.rows; ++r) {
    auto* p = img.ptr<std::uint8_t>(r);
    for (int b = 0; b < 8; ++b) p[b] = static_cast<std::uint8_t>((rows[r].stamp >> (8 * b)) & 0xFF);
    p[8] = static_cast<std::uint8_t>(rows[r].counter & 0xFF), p[9] = static_cast<std::uint8_t>(rows[r].counter >> 8);
    p[10] = static_cast<std::uint8_t>(rows[r].valid);
    if (rows[r].strong_bin >= 0) p[11 + rows[r].strong_bin] = 200;
  }
  fs::create_directories(file.parent_path());
  ASSERT_TRUE(cv::imwrite(file.string(), img));
}

constexpr char kOdometryHeader[] =
    "source_timestamp,destination_timestamp,x,y,z,roll,pitch,yaw,source_radar_timestamp,destination_radar_timestamp\n";

class OxfordFolder : public ::testing::Test {
 protected:
  // Two sweeps of four azimuths (90° apart, one not valid), 30 bins; the car drives forward at
  // 1 m per second: odometry rows 1 s apart, 1 m forward each.
  void SetUp() override {
    WriteOxfordPng(dir_ / "radar" / "1000000.png",
                   {{1000000, 0, 255, -1}, {1010000, 1400, 255, 10}, {1020000, 2800, 0, -1}, {1030000, 4200, 255, -1}},
                   30);
    WriteOxfordPng(dir_ / "radar" / "1040000.png",
                   {{1040000, 0, 255, 4}, {1050000, 1400, 255, -1}, {1060000, 2800, 255, -1}, {1070000, 4200, 255, -1}},
                   30);
    Write(dir_ / "radar.timestamps", "1000000 1\n1040000 1\n");
    Write(dir_ / "gt" / "radar_odometry.csv", std::string(kOdometryHeader) +
                                                  "0,0,1.0,0.0,0,0,0,0.0,1000000,0\n"
                                                  "0,0,1.0,0.0,0,0,0,0.0,2000000,1000000\n");
  }
  test::TempDir dir_{"navtech_oxford"};
};

TEST_F(OxfordFolder, SweepsReadAsWritten) {
  ASSERT_EQ(NavtechLayoutOf(dir_.path()), NavtechLayout::kOxford);
  const NavtechFolder f = OpenNavtechFolder(dir_.path(), 0.5);
  ASSERT_EQ(f.files.size(), 2U);
  EXPECT_EQ(f.stamps_us, (std::vector<std::int64_t>{1000000, 1040000}));
  EXPECT_EQ(f.pose_file, dir_ / "gt" / "radar_odometry.csv");
  const NavtechSweep s = ReadNavtechSweep(f, 0);
  // The row whose flag is not 255 is left out; azimuth = counter / 5600 · 2π.
  ASSERT_EQ(s.azimuth_us, (std::vector<std::int64_t>{1000000, 1010000, 1030000}));
  ASSERT_EQ(s.azimuth_rad.size(), 3U);
  EXPECT_DOUBLE_EQ(s.azimuth_rad[1], M_PI / 2.0);
  EXPECT_DOUBLE_EQ(s.azimuth_rad[2], 1.5 * M_PI);
  EXPECT_EQ(s.range_bins, 30);
  EXPECT_EQ(s.Row(1)[10], 200);
  EXPECT_EQ(s.Row(1)[9], 10);
  EXPECT_EQ(s.Row(0)[10], 10);
}

TEST_F(OxfordFolder, OdometryChainsInTheRadarsAxes) {
  // Row 2 of a second file: 1 m forward, 1 m to the right (Oxford's +y), turned 0.1 rad clockwise
  // (Oxford's +yaw): in x forward, y left, anticlockwise yaw: (2, -1), yaw -0.1.
  Write(dir_ / "gt" / "radar_odometry.csv", std::string(kOdometryHeader) +
                                                "0,0,1.0,0.0,0,0,0,0.0,2000000,1000000\n"
                                                "0,0,1.0,1.0,0,0,0,0.1,3000000,2000000\n");
  const RadarPoseTrack poses = ReadNavtechPoses(OpenNavtechFolder(dir_.path(), 0.5));
  EXPECT_TRUE(poses.At(1000000, "t").isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  EXPECT_NEAR(poses.At(1500000, "t").translation().x(), 0.5, 1e-9);
  const Eigen::Isometry3d p3 = poses.At(3000000, "t");
  EXPECT_NEAR(p3.translation().x(), 2.0, 1e-9);
  EXPECT_NEAR(p3.translation().y(), -1.0, 1e-9);
  EXPECT_NEAR(std::atan2(p3.linear()(1, 0), p3.linear()(0, 0)), -0.1, 1e-9);
}

TEST_F(OxfordFolder, EachDetectionStandsWhereItsAzimuthsPoseSaysAndViewsAtTheSweepsStamp) {
  // One strong bin (200) among 10s, k-strongest with k = 1 at least 100. The car is at x = 1 m at
  // 1 s, driving 1 m/s: sweep 1 sees bin 10 (5 m) at 90° clockwise (the right: -y) at 1.01 s, when
  // the car was at 1.01 m: world (1.01, -5); sweep 2 sees bin 4 (2 m) straight ahead at 1.04 s:
  // world (3.04, 0).
  SpinningRadarConfig c;
  c.detect.detector = PolarDetector::kKStrongest;
  c.detect.k_strongest = 1;
  c.detect.threshold = 100.0;
  c.min_range_m = 0.0;
  c.range_step_m = 0.5;
  c.sector_deg = 90.0;
  const pipeline::SceneInput in = pipeline::FromNavtech(dir_.path(), c, 50.0);
  EXPECT_EQ(in.format, "oxford");
  ASSERT_EQ(in.mounts.size(), 4U);
  // Sector 1 spans 90°-180° clockwise: it looks at -135° anticlockwise.
  EXPECT_NEAR(std::atan2(in.mounts[1].ego_from_sensor.linear()(1, 0), in.mounts[1].ego_from_sensor.linear()(0, 0)),
              -0.75 * M_PI, 1e-12);
  std::vector<Eigen::Vector3d> world;
  for (const pipeline::Cycle& cycle : in.cycles) {
    const auto mount =
        std::find_if(in.mounts.begin(), in.mounts.end(), [&](const SensorMount& m) { return m.name == cycle.sensor; });
    ASSERT_NE(mount, in.mounts.end());
    ASSERT_TRUE(cycle.view_world_from_ego.has_value());
    for (const RadarDetection& d : cycle.detections)
      world.push_back(cycle.world_from_ego * mount->ego_from_sensor * Eigen::Vector3d(d.x_m, d.y_m, d.z_m));
  }
  // Sweep 1 has azimuths in sectors 0, 1 and 3 (one row not valid); sweep 2 in all four.
  EXPECT_EQ(in.cycles.size(), 7U);
  EXPECT_EQ(in.cycles[1].stamp_us, 1010000);  // a sector of one azimuth: its time
  EXPECT_NEAR(in.cycles[1].world_from_ego.translation().x(), 1.01, 1e-9);
  EXPECT_NEAR(in.cycles[6].view_world_from_ego->translation().x(), 1.04, 1e-9);  // sweep 2's stamp
  ASSERT_EQ(world.size(), 2U);
  EXPECT_NEAR(world[0].x(), 1.01, 1e-5);
  EXPECT_NEAR(world[0].y(), -5.0, 1e-5);
  EXPECT_NEAR(world[1].x(), 3.04, 1e-5);
  EXPECT_NEAR(world[1].y(), 0.0, 1e-5);
}

TEST_F(OxfordFolder, TheDenseScanReferenceLabelsTheStrongestCellsSurfacesAndTheWeakestFree) {
  // Sweep 2 again, bins 0-9 at 5 counts, 10-29 at 10, bin 4 of the forward azimuth at 200: a view
  // at its stamp (1.04 s, the car at x = 1.04 m, heading +x), 0.5 m cells, 41 a side.
  std::vector<OxRow> rows = {{1040000, 0}, {1050000, 1400}, {1060000, 2800}, {1070000, 4200}};
  cv::Mat img(4, 11 + 30, CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < 4; ++r) {
    auto* p = img.ptr<std::uint8_t>(r);
    for (int b = 0; b < 8; ++b) p[b] = static_cast<std::uint8_t>((rows[r].stamp >> (8 * b)) & 0xFF);
    p[8] = static_cast<std::uint8_t>(rows[r].counter & 0xFF), p[9] = static_cast<std::uint8_t>(rows[r].counter >> 8);
    p[10] = 255;
    for (int b = 0; b < 30; ++b) p[11 + b] = b < 10 ? 5 : 10;
  }
  img.at<std::uint8_t>(0, 11 + 4) = 200;
  ASSERT_TRUE(cv::imwrite((dir_ / "radar" / "1040000.png").string(), img));
  const DenseScanReference reference(OpenNavtechFolder(dir_.path(), 0.5), 0.0, 50.0);
  EgoGrid view;
  view.size_cells = 41, view.resolution_m = 0.5, view.stamp_us = 1040000 + 30000;  // a sector's time in sweep 2
  view.reference_x_m = 1.04, view.reference_y_m = 0.0, view.yaw_rad = 0.0;
  std::vector<std::uint8_t> labels;
  reference.Label(view, labels);
  ASSERT_EQ(labels.size(), 41U * 41U);
  // The 200 lies 2 m ahead (row 20 - 4, column 20): the one surface (the 10s are not above the
  // median, 10). Bins 0-9 (5 counts) are free: the cells within 4.5 m along the four azimuths,
  // the centre shared (one cell has the 200 instead); the rest is unseen.
  std::size_t surfaces = 0, free = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    surfaces += labels[i] == kVisibleSurface;
    free += labels[i] == kVisibleFree;
  }
  EXPECT_EQ(labels[16 * 41 + 20], kVisibleSurface);
  EXPECT_EQ(surfaces, 1U);
  EXPECT_EQ(labels[20 * 41 + 20], kVisibleFree);  // r = 0 of every azimuth: the centre
  EXPECT_EQ(labels[20 * 41 + 29], kVisibleFree);  // 4.5 m along 90° clockwise: the right, column 20 + 9
  EXPECT_EQ(labels[20 * 41 + 30], kUnseen);       // 5 m out: 10 counts, neither
  EXPECT_EQ(free, 4U * 9U + 1U - 1U);             // 9 cells a direction past the centre, less the 200's
  // A view before the first sweep: all unseen.
  view.stamp_us = 999999;
  reference.Label(view, labels);
  EXPECT_EQ(std::count(labels.begin(), labels.end(), kUnseen), 41 * 41);
}

// Runs 'f' and returns the InputError's message ("" if none).
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST_F(OxfordFolder, BadInputIsNamed) {
  const fs::path png = dir_ / "radar" / "1040000.png";
  const std::string png_name = png.string();
  auto read_second = [&](double step) { return ReadNavtechSweep(OpenNavtechFolder(dir_.path(), step), 1); };
  // A width that is not Oxford's 3779 pixels, with no range step given.
  EXPECT_EQ(ErrorOf([&] { read_second(0.0); }), png_name + ": 41 pixels wide, not the Oxford format's 3779");
  // Azimuth counters that go backwards.
  WriteOxfordPng(png, {{1040000, 0}, {1050000, 2800}, {1060000, 1400}, {1070000, 4200}}, 30);
  EXPECT_EQ(ErrorOf([&] { read_second(0.5); }),
            png_name + ": row 2: azimuth counter 1400 does not increase (previous 2800)");
  // A first azimuth out of step with radar.timestamps.
  WriteOxfordPng(png, {{1040001, 0}, {1050000, 1400}}, 30);
  EXPECT_EQ(ErrorOf([&] { read_second(0.5); }), png_name + ": first azimuth stamped 1040001, out of step with " +
                                                    (dir_ / "radar.timestamps").string() + " (1040000)");
  // A truncated PNG.
  WriteOxfordPng(png, {{1040000, 0}, {1050000, 1400}}, 30);
  const auto size = fs::file_size(png);
  fs::resize_file(png, size / 2);
  EXPECT_EQ(ErrorOf([&] { read_second(0.5); }), png_name + ": not a readable PNG (truncated or damaged)");
  // A stamps file that lists an image that is not there, or stamps that do not increase.
  Write(dir_ / "radar.timestamps", "1000000 1\n1040000 1\n1080000 1\n");
  EXPECT_EQ(ErrorOf([&] { OpenNavtechFolder(dir_.path(), 0.5); }), (dir_ / "radar.timestamps").string() + ":3: lists " +
                                                                       (dir_ / "radar" / "1080000.png").string() +
                                                                       ", which is not there");
  Write(dir_ / "radar.timestamps", "1040000 1\n1000000 1\n");
  EXPECT_EQ(ErrorOf([&] { OpenNavtechFolder(dir_.path(), 0.5); }),
            (dir_ / "radar.timestamps").string() + ":2: stamp 1000000 does not increase (previous 1040000)");
  Write(dir_ / "radar.timestamps", "1000000 1\n");
  // A sweep outside the poses' time range (they start at 1.5 s).
  Write(dir_ / "gt" / "radar_odometry.csv", std::string(kOdometryHeader) + "0,0,1.0,0.0,0,0,0,0.0,2500000,1500000\n");
  SpinningRadarConfig c;
  c.range_step_m = 0.5;
  const std::string outside = ErrorOf([&] { pipeline::FromNavtech(dir_.path(), c, 50.0); });
  EXPECT_NE(outside.find((dir_ / "radar" / "1000000.png").string() + ": swept at 1000000 us, outside the poses of "),
            std::string::npos)
      << outside;
  // No pose source.
  fs::remove(dir_ / "gt" / "radar_odometry.csv");
  EXPECT_EQ(ErrorOf([&] { OpenNavtechFolder(dir_.path(), 0.5); }),
            dir_.path().string() + ": no pose source (gt/radar_odometry.csv or ego_poses.csv)");
}

TEST(RadiateFolder, ColumnsAreAzimuthsSpreadOverTheGapAndLidarPosesTurnIntoTheRadarsAxes) {
  test::TempDir dir("navtech_radiate");
  // 6 range rows x 400 azimuth columns; column 100 (90° clockwise) holds 200 at row 3.
  for (const char* frame : {"000001", "000002"}) {
    cv::Mat img(6, 400, CV_8UC1, cv::Scalar(10));
    img.at<std::uint8_t>(3, 100) = 200;
    fs::create_directories(dir / "Navtech_Polar");
    ASSERT_TRUE(cv::imwrite((dir / "Navtech_Polar" / (std::string(frame) + ".png")).string(), img));
  }
  // Nine decimals, as RADIATE writes them: rounded to the microsecond.
  Write(dir / "Navtech_Polar.txt", "Frame: 000001 Time: 10.000000400\nFrame: 000002 Time: 10.200000600\n");
  Write(dir / "config" / "config.yaml", "sync:\n  lidar: 0.25\nradar_calib:\n  range_res: 0.5\n");
  // LiDAR poses (x right, y forward): identity at 9.5 s, 1 m along LiDAR y at 10.5 s.
  Write(dir / "derived" / "kiss_icp_lidar_poses.txt",
        "# frame time T_world_lidar\n1 9.5 1 0 0 0 0 1 0 0 0 0 1 0\n2 10.5 1 0 0 0 0 1 0 1 0 0 1 0\n");
  const NavtechFolder f = OpenNavtechFolder(dir.path());
  EXPECT_EQ(f.layout, NavtechLayout::kRadiate);
  EXPECT_EQ(f.stamps_us, (std::vector<std::int64_t>{10000000, 10200001}));
  EXPECT_DOUBLE_EQ(f.range_step_m, 0.5);
  EXPECT_DOUBLE_EQ(f.pose_time_offset_s, 0.25);
  const NavtechSweep s = ReadNavtechSweep(f, 1);
  ASSERT_EQ(s.azimuth_us.size(), 400U);
  EXPECT_EQ(s.range_bins, 6);
  EXPECT_EQ(s.Row(100)[3], 200);
  EXPECT_EQ(s.Row(100)[2], 10);
  EXPECT_DOUBLE_EQ(s.azimuth_rad[100], M_PI / 2.0);
  // The last column at the stamp, the others evenly over the 200001 us since the sweep before.
  EXPECT_EQ(s.azimuth_us[399], 10200001);
  EXPECT_EQ(s.azimuth_us[0], 10200001 - std::llround(200001.0 * 399 / 400));
  // The LiDAR's stamps plus the sync offset; radar forward = LiDAR y, radar left = -LiDAR x.
  const RadarPoseTrack poses = ReadNavtechPoses(f);
  EXPECT_EQ(poses.first_us(), 9750000);
  const Eigen::Isometry3d p = poses.At(10250000, "t");
  EXPECT_NEAR(p.translation().y(), 0.5, 1e-9);
  EXPECT_TRUE((p.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE((p.linear() * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitX(), 1e-12));
  // No velo_lidar.txt: no LiDAR stream, and why.
  std::string why;
  EXPECT_EQ(RadiateLidarStream(f, poses, &why), nullptr);
  EXPECT_EQ(why, "no LiDAR stream (velo_lidar.txt)");
  // Three stamped frames: 000003's file is missing, 000004 lies past the poses (10.75 s on the
  // radar's clock); 000002 at 10.0 s LiDAR time is 10.25 s on the radar's.
  Write(dir / "velo_lidar.txt", "Frame: 000002 Time: 10.000000\nFrame: 000003 Time: 10.1\nFrame: 000004 Time: 10.6\n");
  Write(dir / "velo_lidar" / "000002.csv", "0,10,-1.1,5,12\n");
  Write(dir / "velo_lidar" / "000004.csv", "0,10,-1.1,5,12\n");
  const auto stream = RadiateLidarStream(f, poses, &why);
  ASSERT_NE(stream, nullptr);
  ASSERT_EQ(stream->sweeps.size(), 1U);
  const NuScenesSweep& sweep = stream->sweeps[0];
  EXPECT_EQ(sweep.stamp_us, 10250000);
  EXPECT_EQ(sweep.file, dir / "velo_lidar" / "000002.csv");
  EXPECT_TRUE(sweep.world_from_ego.isApprox(poses.At(10250000, "t"), 1e-12));
  // A return 10 m along LiDAR y (forward), 1.1 m below the LiDAR: 10 m ahead, 1.0 m above the ground.
  const Eigen::Vector3d ego = sweep.ego_from_sensor * Eigen::Vector3d(0.0, 10.0, -1.1);
  EXPECT_TRUE(ego.isApprox(Eigen::Vector3d(10.0, 0.0, 1.0), 1e-12)) << ego.transpose();
  EXPECT_TRUE((sweep.ego_from_sensor.linear() * Eigen::Vector3d::UnitX()).isApprox(-Eigen::Vector3d::UnitY(), 1e-12));
  // A PNG with another number of azimuth columns.
  cv::Mat narrow(6, 399, CV_8UC1, cv::Scalar(10));
  ASSERT_TRUE(cv::imwrite((dir / "Navtech_Polar" / "000002.png").string(), narrow));
  EXPECT_EQ(ErrorOf([&] { ReadNavtechSweep(f, 1); }),
            (dir / "Navtech_Polar" / "000002.png").string() + ": 399 columns, not RADIATE's 400 azimuths");
}

}  // namespace
}  // namespace parmg

namespace parmg {
namespace {

TEST(NavtechFixture, TheRealScansHoldWhatTheirReadmeSays) {
  const NavtechFolder f = OpenNavtechFolder(std::filesystem::path(PARMG_FIXTURES_DIR) / "oxford_polar_mini");
  ASSERT_EQ(f.files.size(), 3U);
  EXPECT_DOUBLE_EQ(f.range_step_m, 0.0432);
  for (std::size_t i = 0; i < f.files.size(); ++i) {
    const NavtechSweep s = ReadNavtechSweep(f, i);
    ASSERT_EQ(s.azimuth_rad.size(), 400U) << s.file;
    EXPECT_EQ(s.range_bins, 3768);
    // Counters 13, 27, ..., 5599: 14 counts (0.9°) apart.
    for (std::size_t a = 0; a < 400; ++a) EXPECT_NEAR(s.azimuth_rad[a], (13.0 + 14.0 * a) / 5600.0 * 2.0 * M_PI, 1e-12);
    EXPECT_EQ(s.azimuth_us.front(), std::stoll(s.file.stem().string()));
    for (std::size_t a = 1; a < 400; ++a) EXPECT_GT(s.azimuth_us[a], s.azimuth_us[a - 1]);
    const double sweep_s = static_cast<double>(s.azimuth_us.back() - s.azimuth_us.front()) * 1e-6;
    EXPECT_GE(sweep_s, 0.247);
    EXPECT_LE(sweep_s, 0.253);
    EXPECT_LE(*std::max_element(s.power.begin(), s.power.end()), 136);  // values seen: 0-136
  }
  const RadarPoseTrack poses = ReadNavtechPoses(f);
  // The first row leads back to the scan before the sample, 2.478813 m behind (x forward).
  EXPECT_EQ(poses.first_us(), 1547131046100947);
  EXPECT_NEAR(poses.At(1547131046353776, "t").translation().x(), 2.478813, 1e-9);
  EXPECT_NEAR(poses.At(1547131046353776, "t").translation().y(), 0.013214, 1e-9);  // Oxford's y right: -(-0.013214)
}

}  // namespace
}  // namespace parmg

namespace parmg {
namespace {

TEST(LidarCsv, RadiateSweepsReadAsWrittenAndBadLinesNamed) {
  test::TempDir dir("lidar_csv");
  const fs::path file = dir / "000001.csv";
  Write(file, "1,2,3,4,5\n-0.5, 0.25 ,1e-3,0,31\r\n\n");
  std::vector<LidarPoint> points;
  ReadLidarCsv(file, points);
  ASSERT_EQ(points.size(), 2U);
  EXPECT_EQ(points[0].x, 1.0F);
  EXPECT_EQ(points[0].ring, 5.0F);
  EXPECT_EQ(points[1].x, -0.5F);
  EXPECT_EQ(points[1].y, 0.25F);
  EXPECT_EQ(points[1].z, 1e-3F);
  EXPECT_EQ(points[1].ring, 31.0F);
  const std::pair<const char*, const char*> bad[] = {
      {"1,2,3,4,5\n1,2,3,4\n", ":2: expected five comma-separated numbers"},
      {"1,2,x,4,5\n", ":1: expected five finite numbers x, y, z, intensity, ring"},
      {"1,2,nan,4,5\n", ":1: expected five finite numbers x, y, z, intensity, ring"},
      {"1,2,3,4,5,6\n", ":1: more than five fields"},
  };
  for (const auto& [text, message] : bad) {
    Write(file, text);
    EXPECT_EQ(ErrorOf([&] { ReadLidarCsv(file, points); }), file.string() + message) << text;
  }
  EXPECT_EQ(ErrorOf([&] { ReadLidarCsv(dir / "missing.csv", points); }),
            (dir / "missing.csv").string() + ": cannot open LiDAR sweep");
}

}  // namespace
}  // namespace parmg
