// SPDX-License-Identifier: BSD-3-Clause
// The LiDAR-visible reference on scans small enough to label by hand: which cells a LiDAR ray
// passes and hits, what a radar's rays could see of them, and moving objects from annotations.
#include "parmg/io/lidar_reference.hpp"

#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "parmg/core/accuracy.hpp"
#include "parmg/core/error.hpp"

namespace parmg {
namespace {

constexpr double kRes = 0.5;

// A view of 81 x 81 cells at 0.5 m, heading +x, its cell centres on the world cells' centres:
// the cell holding world (x, y) is row 40 - floor(x / 0.5), column 40 - floor(y / 0.5).
EgoGrid View(std::int64_t stamp_us) {
  EgoGrid v;
  v.size_cells = 81;
  v.resolution_m = kRes;
  v.reference_x_m = 0.25;
  v.reference_y_m = 0.25;
  v.stamp_us = stamp_us;
  v.probability.assign(81 * 81, 0.5F);
  return v;
}

std::uint8_t LabelAt(const std::vector<std::uint8_t>& labels, double x, double y) {
  const auto row = 40 - static_cast<std::int64_t>(std::floor(x / kRes));
  const auto col = 40 - static_cast<std::int64_t>(std::floor(y / kRes));
  return labels[static_cast<std::size_t>(row * 81 + col)];
}

// A LiDAR 1 m up at the ego origin, the ego at the world origin; a radar at the origin looking +x
// over ±60°, 30 m.
struct Scene {
  std::shared_ptr<LidarReferenceInput> input = std::make_shared<LidarReferenceInput>();
  Eigen::Isometry3d lidar = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 1.0));
  RadarFieldOfView fov;
  Scene() {
    fov.near_half_fov_deg = 60.0;
    fov.near_range_at_deg = {0.0, 60.0};
    fov.near_range_m = {30.0, 30.0};
    fov.far_half_fov_deg = 0.0;
    fov.far_range_m = 0.0;
    fov.range_gate_m = 30.0;
  }
  [[nodiscard]] LidarReference Make() const { return LidarReference(input, kRes, fov, -40.0, -40.0, 40.0, 40.0); }
};

TEST(LidarReference, RaysPassBeforeTheirReturnAndTheRadarSeesUpToTheFirstSurface) {
  Scene s;
  LidarReference ref = s.Make();
  // Sensor frame (1 m below the LiDAR is the ground): a wall return straight ahead at 0.5 m up; a
  // ground return to the left-front; a ground return behind; a return on the vehicle itself; a
  // return 3 m up, whose ray climbs at once above 1 m and passes nothing.
  ref.AddSweep(0, Eigen::Isometry3d::Identity(), s.lidar,
               {{10.2F, 0.1F, -0.5F, 0.0F, 0.0F},
                {6.1F, 3.1F, -1.0F, 0.0F, 0.0F},
                {-6.1F, 0.1F, -1.0F, 0.0F, 0.0F},
                {1.0F, 0.0F, -0.5F, 0.0F, 0.0F},
                {10.2F, -5.1F, 2.0F, 0.0F, 0.0F}});
  ref.AddScan(0, 0.0, 0.0, 0.0);
  std::vector<std::uint8_t> labels;
  ref.Label(View(0), labels);
  EXPECT_EQ(LabelAt(labels, 10.25, 0.25), kVisibleSurface);  // the wall's cell: 1 hit, no pass
  EXPECT_EQ(LabelAt(labels, 5.25, 0.25), kVisibleFree);      // on the wall's ray, at most 1 m up
  EXPECT_EQ(LabelAt(labels, 6.25, 3.25), kVisibleFree);      // the ground return's own cell
  EXPECT_EQ(LabelAt(labels, 3.25, 1.75), kVisibleFree);      // on its ray
  EXPECT_EQ(LabelAt(labels, 12.25, 0.25), kHidden);          // behind the wall for the radar
  EXPECT_EQ(LabelAt(labels, -5.25, 0.25), kUnseen);          // free for the LiDAR, behind the radar
  EXPECT_EQ(LabelAt(labels, 5.25, -2.75), kUnseen);          // under the climbing ray: not passed
  EXPECT_EQ(LabelAt(labels, 5.25, -8.25), kUnseen);          // in the radar's view, no LiDAR ray
  EXPECT_EQ(ref.sweeps(), 1U);
}

TEST(LidarReference, ACellIsASurfaceWhileItsHitsAreAtLeastItsPasses) {
  Scene s;
  LidarReference ref = s.Make();
  const LidarPoint hit{10.2F, 0.1F, -0.5F, 0.0F, 0.0F};      // the cell x 10 .. 10.5, y 0 .. 0.5
  const LidarPoint beyond{14.2F, 0.14F, -1.0F, 0.0F, 0.0F};  // a ground return whose ray crosses it
  // Two sweeps hit it (twice in one sweep counts once), then passes: 1, 2, 3.
  ref.AddSweep(0, Eigen::Isometry3d::Identity(), s.lidar, {hit, hit});
  ref.AddSweep(50000, Eigen::Isometry3d::Identity(), s.lidar, {hit});
  std::vector<std::uint8_t> labels;
  const std::uint8_t want[] = {kVisibleSurface, kVisibleSurface, kVisibleFree};
  for (int k = 0; k < 3; ++k) {
    ref.AddSweep(100000 + 50000 * k, Eigen::Isometry3d::Identity(), s.lidar, {beyond});
    ref.AddScan(100000 + 50000 * k, 0.0, 0.0, 0.0);
    ref.Label(View(100000 + 50000 * k), labels);
    EXPECT_EQ(LabelAt(labels, 10.25, 0.25), want[k]) << k + 1 << " pass(es)";
  }
}

TEST(LidarReference, AnAnnotatedMovingObjectIsASurfaceOnlyWhileRecent) {
  // A car 4 m x 2 m at (10, -5) at 0 s and (15, -5) at 1 s: 5 m/s, moving; a parked one at
  // (10, 5) both times.
  const std::vector<NuScenesAnnotation> annotations = {{"car", 0, 10.0, -5.0, 0.0, 2.0, 1.0},
                                                       {"car", 1000000, 15.0, -5.0, 0.0, 2.0, 1.0},
                                                       {"parked", 0, 10.0, 5.0, 0.0, 2.0, 1.0},
                                                       {"parked", 1000000, 10.0, 5.0, 0.0, 2.0, 1.0}};
  const std::vector<OrientedBox> boxes = MovingBoxesAt(annotations, 500000, 0.5, 0.0);
  ASSERT_EQ(boxes.size(), 1U);
  EXPECT_DOUBLE_EQ(boxes[0].x_m, 12.5);
  EXPECT_DOUBLE_EQ(boxes[0].y_m, -5.0);
  EXPECT_TRUE(MovingBoxesAt(annotations, 1500000, 0.5, 0.0).empty());  // after its last annotation
  Scene s;
  s.input->annotations = annotations;
  LidarReference ref = s.Make();
  // Returns on the moving car's rear at 0.5 s and on the parked car.
  ref.AddSweep(500000, Eigen::Isometry3d::Identity(), s.lidar,
               {{10.6F, -5.2F, -0.3F, 0.0F, 0.0F}, {8.1F, 5.2F, -0.3F, 0.0F, 0.0F}});
  ref.AddScan(500000, 0.0, 0.0, 0.0);
  std::vector<std::uint8_t> labels;
  ref.Label(View(550000), labels);
  EXPECT_EQ(LabelAt(labels, 10.75, -5.25), kVisibleSurface);
  EXPECT_EQ(LabelAt(labels, 8.25, 5.25), kVisibleSurface);
  ref.Label(View(700000), labels);  // 0.2 s later, no ray since: where the car was is unseen
  EXPECT_EQ(LabelAt(labels, 10.75, -5.25), kUnseen);
  EXPECT_EQ(LabelAt(labels, 8.25, 5.25), kVisibleSurface);  // the parked car stays
}

TEST(LidarReference, ASweepThatCannotBeReadNamesItsFile) {
  Scene s;
  NuScenesSweep sweep;
  sweep.channel = "LIDAR_TOP";
  sweep.stamp_us = 0;
  sweep.file = "/nonexistent/LIDAR_TOP/sweep.pcd.bin";
  s.input->sweeps.push_back(sweep);
  LidarReference ref = s.Make();
  try {
    ref.AddScan(10, 0.0, 0.0, 0.0);
    ADD_FAILURE() << "read a missing sweep";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/LIDAR_TOP/sweep.pcd.bin"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LidarReference(nullptr, kRes, s.fov, -1.0, -1.0, 1.0, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace parmg
