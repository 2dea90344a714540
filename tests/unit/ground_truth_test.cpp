// SPDX-License-Identifier: BSD-3-Clause
// Ground-truth folders: written, read back, and what the radars could see of them.
#include "parmg/io/ground_truth.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "parmg/core/accuracy.hpp"
#include "parmg/core/error.hpp"
#include "temp_dir.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

class GroundTruthFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    // A 10 × 8 m raster at 0.5 m from (100, 200): one occupied block x in [104, 106), y in [203, 204).
    raster_.resolution_m = 0.5;
    raster_.origin_x_m = 100.0;
    raster_.origin_y_m = 200.0;
    raster_.width = 20;
    raster_.height = 16;
    raster_.occupied.assign(320, 0);
    for (int r = 6; r < 8; ++r)
      for (int c = 8; c < 12; ++c) raster_.occupied[r * 20 + c] = 1;
    // A 2 × 1 m car moving +x at 1 m/s from (102, 206), sampled at 0 and 1 s.
    objects_ = {{0, "car", "vehicle.car", 102.0, 206.0, 0.0, 2.0, 1.0, 1.5},
                {1000000, "car", "vehicle.car", 103.0, 206.0, 0.0, 2.0, 1.0, 1.5}};
  }
  const test::TempDir tmp_{"gt", test::TempDir::Create::kNo};  // WriteGroundTruth makes the folder
  const fs::path dir_ = tmp_.path();
  GroundTruthRaster raster_;
  std::vector<GroundTruthObject> objects_;
};

TEST_F(GroundTruthFiles, RoundTripAndRosConventions) {
  WriteGroundTruth(dir_, raster_, objects_);
  // ROS map_server: image row 0 is the top (largest y), black = occupied.
  const cv::Mat image = cv::imread((dir_ / "static.pgm").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_EQ(image.rows, 16);
  ASSERT_EQ(image.cols, 20);
  EXPECT_EQ(image.at<std::uint8_t>(15 - 6, 8), 0);
  EXPECT_EQ(image.at<std::uint8_t>(6, 8), 254);
  const GroundTruth gt(dir_);
  EXPECT_EQ(gt.raster().occupied, raster_.occupied);
  EXPECT_DOUBLE_EQ(gt.raster().origin_x_m, 100.0);
  EXPECT_EQ(gt.tracks(), 1U);
  EXPECT_TRUE(gt.raster().OccupiedAt(104.1, 203.1));
  EXPECT_TRUE(gt.raster().OccupiedAt(105.9, 203.9));
  EXPECT_FALSE(gt.raster().OccupiedAt(106.1, 203.5));
  EXPECT_FALSE(gt.raster().OccupiedAt(50.0, 50.0));  // outside: free
}

// What VisibleGroundTruth counts as occupied at a scan's time: the static raster, and the moving
// objects' boxes interpolated along their tracks.
TEST_F(GroundTruthFiles, MovingBoxesAreInterpolatedBetweenSamplesAndGoneAfterTheirTrack) {
  WriteGroundTruth(dir_, raster_, objects_);
  const GroundTruth gt(dir_);
  std::vector<OrientedBox> boxes;
  gt.ObjectsAt(500000, boxes);  // the car's centre at (102.5, 206)
  ASSERT_EQ(boxes.size(), 1U);
  EXPECT_TRUE(gt.raster().OccupiedAt(104.5, 203.5));  // the block: x in 104 .. 106, y 203 .. 204
  EXPECT_FALSE(gt.raster().OccupiedAt(103.5, 203.5));
  EXPECT_TRUE(boxes[0].Contains(102.0, 206.0));  // the car at 0.5 s covers x 101.5 .. 103.5
  EXPECT_TRUE(boxes[0].Contains(103.5, 206.0));
  EXPECT_FALSE(boxes[0].Contains(100.5, 206.0));
  gt.ObjectsAt(3000000, boxes);  // 2 s after the track ends: gone
  EXPECT_TRUE(boxes.empty());
}

TEST_F(GroundTruthFiles, RaysFromTheRadarLabelVisibleFreeAndSurfaceCellsAndTheLatestRayWins) {
  // A 0.6 m box ahead of the radar at t = 0 that has moved 3 m away (out of reach) at t = 1 s.
  objects_.push_back({0, "box", "movable_object.barrier", 105.25, 202.75, 0.0, 0.6, 0.6, 1.0});
  objects_.push_back({1000000, "box", "movable_object.barrier", 108.25, 202.75, 0.0, 0.6, 0.6, 1.0});
  WriteGroundTruth(dir_, raster_, objects_);
  auto gt = std::make_shared<const GroundTruth>(dir_);
  RadarFieldOfView fov;
  fov.range_gate_m = 1.5;
  VisibleGroundTruth visible(gt, 0.5, fov);
  // The radar at (105.25, 201.6) looking +y; the map's cells at 0.5 m: column 210 is x 105 .. 105.5,
  // row 403 is y 201.5 .. 202; the block's lower face is row 406 (y 203 .. 203.5).
  EgoGrid view;
  view.size_cells = 9;
  view.resolution_m = 0.5;
  view.reference_x_m = 105.25;  // the centre of cell (210, 403)
  view.reference_y_m = 201.75;
  view.yaw_rad = M_PI / 2;
  std::vector<std::uint8_t> labels;
  auto ahead = [&](int rows_ahead) { return labels[static_cast<std::size_t>((4 - rows_ahead) * 9 + 4)]; };
  visible.AddScan(0, 105.25, 201.6, M_PI / 2);
  view.stamp_us = 0;
  visible.Label(view, labels);
  EXPECT_EQ(ahead(0), kVisibleFree);
  EXPECT_EQ(ahead(1), kVisibleFree);
  EXPECT_EQ(ahead(2), kVisibleSurface);  // the box holds the centre of row 405
  EXPECT_EQ(ahead(3), kHidden);          // hidden behind it
  view.stamp_us = 200000;                // 0.2 s later, with no ray since: where the box was is unseen
  visible.Label(view, labels);
  EXPECT_EQ(ahead(2), kUnseen);
  view.stamp_us = 1000000;
  visible.AddScan(1000000, 105.25, 201.6, M_PI / 2);
  visible.Label(view, labels);
  EXPECT_EQ(ahead(2), kVisibleFree);  // the box has gone: the latest ray passes
  EXPECT_EQ(ahead(3), kVisibleSurface);
  EXPECT_EQ(ahead(4), kUnseen);           // inside the block
  EXPECT_EQ(ahead(-1), kUnseen);          // behind the radar, outside its ±60°
  EXPECT_EQ(labels[4 * 9 + 0], kUnseen);  // 2 m to the side: beyond the 1.5 m gate
  EXPECT_EQ(visible.scans(), 2U);
  // A radar whose reach leaves the raster (x from 100 m): the ground truth does not cover it.
  try {
    visible.AddScan(2000000, 100.5, 201.6, M_PI / 2);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("static.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("does not cover"), std::string::npos) << e.what();
  }
}

TEST_F(GroundTruthFiles, ARasterCellOnAMapCellEdgeUpToRoundingFillsOneMapCell) {
  // The simulator's origins are multiples of 0.1 m in binary: -99.80000000000001. Column 58 then
  // starts at -94.00000000000001 m, a hair below the 0.25 m map cell edge at -94.0: it must fill
  // cell [-94.0, -93.75) only, not the one before it too.
  GroundTruthRaster raster;
  raster.resolution_m = 0.1;
  raster.origin_x_m = -998 * 0.1;
  raster.origin_y_m = -92.0;
  raster.width = 80;
  raster.height = 80;
  raster.occupied.assign(80 * 80, 0);
  for (int r = 0; r < 80; ++r) raster.occupied[static_cast<std::size_t>(r * 80 + 58)] = 1;
  WriteGroundTruth(dir_, raster, {});
  RadarFieldOfView fov;
  fov.range_gate_m = 3.0;
  VisibleGroundTruth visible(std::make_shared<const GroundTruth>(dir_), 0.25, fov);
  visible.AddScan(0, -96.7, -87.9, 0.0);  // looking +x at the wall
  EgoGrid view;                           // 3 x 3 cells, forward = +x, centred on (-94.125, -87.875)
  view.size_cells = 3;
  view.resolution_m = 0.25;
  view.reference_x_m = -94.125;
  view.reference_y_m = -87.875;
  std::vector<std::uint8_t> labels;
  visible.Label(view, labels);
  EXPECT_EQ(labels[1 * 3 + 1], kVisibleFree);     // [-94.25, -94.0): in front of the wall
  EXPECT_EQ(labels[0 * 3 + 1], kVisibleSurface);  // [-94.0, -93.75): the wall
}

TEST_F(GroundTruthFiles, BadFoldersNameTheFile) {
  EXPECT_THROW(GroundTruth(dir_ / "missing"), InputError);
  WriteGroundTruth(dir_, raster_, objects_);
  {
    std::ofstream out(dir_ / "dynamic_objects.csv", std::ios::app);
    out << "5,car,vehicle.car,1,2,nan,1,1,1\n";
  }
  try {
    GroundTruth g(dir_);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dynamic_objects.csv: line 4"), std::string::npos) << e.what();
  }
  WriteGroundTruth(dir_, raster_, {objects_[1], objects_[0]});
  try {
    GroundTruth g(dir_);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("must increase"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace parmg
