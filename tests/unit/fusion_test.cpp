// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/lidar/fusion.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "parmg/core/rules.hpp"

namespace parmg::lidar {
namespace {

// A 40-cell window of 0.5 m cells around world cell (0, 0): cells -20 … 19 each way.
ScrollingLayers Layers() {
  ScrollingLayers layers(0.5, 40);
  layers.CenterOnCell(0, 0);
  return layers;
}

void Set(ScrollingLayers& layers, std::int64_t gx, std::int64_t gy, float log_odds) {
  layers.static_layer()[layers.Slot(gx, gy)] = log_odds;
}

const MapPoint* At(const std::vector<MapPoint>& points, double wx, double wy) {
  for (const MapPoint& p : points) {
    if (std::abs(p.world_x_m - wx) < 1e-9 && std::abs(p.world_y_m - wy) < 1e-9) return &p;
  }
  return nullptr;
}

// Blocks of 2 × 2 cells (1 m), by hand: the mean of the cells' probabilities (unknown = 0.5)
// against the band, the block's centre in the ego frame, the two-slice height.
TEST(MapPoints, BlocksByHand) {
  ScrollingLayers layers = Layers();
  ASSERT_EQ(layers.origin_x(), -20);
  // Block (2, 1): cells x 4-5, y 2-3 all at +2 log-odds: p = 0.8808.
  for (int gx = 4; gx <= 5; ++gx)
    for (int gy = 2; gy <= 3; ++gy) Set(layers, gx, gy, 2.0F);
  // Block (-3, 0): one cell at the clamp, three unknown: (0.99909 + 1.5) / 4 = 0.6248, occupied.
  Set(layers, -6, 0, 7.0F);
  // Block (0, -2): two empty cells at -2 and two unknown: (2·0.1192 + 1) / 4 = 0.3096, empty.
  Set(layers, 0, -4, -2.0F);
  Set(layers, 1, -3, -2.0F);
  // Block (3, 3): one cell at +0.4 (p = 0.5987): (0.5987 + 1.5) / 4 = 0.5247, in the band.
  Set(layers, 6, 6, 0.4F);
  // Block (-9, 8): occupied but outside the 12 m view (its centre at x = -8.5 m).
  for (int gx = -18; gx <= -17; ++gx)
    for (int gy = 16; gy <= 17; ++gy) Set(layers, gx, gy, 3.0F);

  // The vehicle at (1, 0) facing +y (yaw 90°); the reference view 0.5 m ahead of it, 1.5 m up.
  Eigen::Isometry3d world_from_ego = Eigen::Isometry3d::Identity();
  world_from_ego.translation() = Eigen::Vector3d(1.0, 0.0, 0.0);
  world_from_ego.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d ref_in_ego(0.5, 0.0, 1.5);
  MapPointOptions options;  // the thesis's: ×2, band 0.45-0.55, no empty cells
  std::vector<MapPoint> points;
  MapPoints(layers, world_from_ego, ref_in_ego, 12.0, 1.5F, options, points);
  ASSERT_EQ(points.size(), 2U);
  const MapPoint* a = At(points, 2.5, 1.5);
  ASSERT_NE(a, nullptr);
  EXPECT_NEAR(a->probability, Probability(2.0), 1e-4);
  // Relative to the vehicle (1.5, 1.5) in the world; facing +y, that is 1.5 m ahead and 1.5 m
  // to the right.
  EXPECT_NEAR(a->x_m, 1.5, 1e-6);
  EXPECT_NEAR(a->y_m, -1.5, 1e-6);
  EXPECT_EQ(a->z_m, 1.5F);
  const MapPoint* b = At(points, -2.5, 0.5);
  ASSERT_NE(b, nullptr);
  EXPECT_NEAR(b->probability, (Probability(7.0) + 1.5) / 4.0, 1e-4);
  EXPECT_NEAR(b->x_m, 0.5, 1e-6);  // (-3.5, 0.5) from the vehicle: 0.5 ahead, 3.5 to the left
  EXPECT_NEAR(b->y_m, 3.5, 1e-6);

  // Keeping the empty block: on the road.
  options.keep_empty = true;
  MapPoints(layers, world_from_ego, ref_in_ego, 12.0, 1.5F, options, points);
  ASSERT_EQ(points.size(), 3U);
  const MapPoint* e = At(points, 0.5, -1.5);
  ASSERT_NE(e, nullptr);
  EXPECT_NEAR(e->probability, (2.0 * Probability(-2.0) + 1.0) / 4.0, 1e-4);
  EXPECT_EQ(e->z_m, 0.0F);

  // A narrower band lets the block at 0.5247 through; a wider view the far one.
  options.keep_empty = false;
  options.band_high = 0.52F;
  MapPoints(layers, world_from_ego, ref_in_ego, 40.0, 1.5F, options, points);
  EXPECT_EQ(points.size(), 4U);
  EXPECT_NE(At(points, 3.5, 3.5), nullptr);
  EXPECT_NE(At(points, -8.5, 8.5), nullptr);

  // No downsampling: every known cell outside the band is a point of its own, at its centre.
  options.band_high = 0.55F;
  options.downsample = 1;
  MapPoints(layers, world_from_ego, ref_in_ego, 12.0, 1.5F, options, points);
  // The four +2 cells, the +7 one and the +0.4 one (p = 0.5987 > 0.55 alone).
  EXPECT_EQ(points.size(), 6U);
  EXPECT_NE(At(points, 2.25, 1.25), nullptr);
  EXPECT_NE(At(points, -2.75, 0.25), nullptr);
  ASSERT_NE(At(points, 3.25, 3.25), nullptr);
  EXPECT_NEAR(At(points, 3.25, 3.25)->probability, Probability(0.4), 1e-4);
}

// A dynamic mark shows where it exceeds the static value; a block the window cuts gives nothing.
TEST(MapPoints, DynamicMarksShowAndCutBlocksDoNot) {
  ScrollingLayers layers = Layers();
  const std::size_t slot = layers.Slot(2, 2);
  layers.ActivateDynamic(slot);
  layers.SetDynamic(slot, 6.0F);
  // The window's first column is cell -20, so with blocks of 3 cells block -7 (cells -21 … -19)
  // is cut by it; block -6 (-18 … -16) is inside.
  for (int gy = 0; gy < 3; ++gy) {
    Set(layers, -19, gy, 5.0F);
    Set(layers, -20, gy, 5.0F);
    Set(layers, -16, gy, 5.0F);
  }
  MapPointOptions options;
  options.downsample = 3;
  std::vector<MapPoint> points;
  MapPoints(layers, Eigen::Isometry3d::Identity(), Eigen::Vector3d::Zero(), 100.0, 1.0F, options, points);
  ASSERT_EQ(points.size(), 2U);
  ASSERT_NE(At(points, 0.75, 0.75), nullptr);  // block (0, 0): cells 0-2, centre 0.75 m
  EXPECT_NEAR(At(points, 0.75, 0.75)->probability, (Probability(6.0) + 8 * 0.5) / 9.0, 1e-4);
  EXPECT_NE(At(points, -8.25, 0.75), nullptr);  // block (-6, 0): cells -18 … -16
}

// The view turns with the vehicle: at 45° a cell near the turned square's corner is in and one
// near the unturned square's corner is out; a block the window's upper edge cuts gives nothing.
TEST(MapPoints, TheViewTurnsWithTheVehicleAndTheWindowsUpperEdgeCuts) {
  ScrollingLayers layers = Layers();
  Set(layers, 15, -1, 3.0F);  // centre (7.75, -0.25): 7.5/√2 = 5.30 ahead, 8/√2 = 5.66 right at 45°
  Set(layers, 11, 11, 3.0F);  // centre (5.75, 5.75): 11.5/√2 = 8.13 ahead at 45°, out of the 12 m view
  MapPointOptions options;
  options.downsample = 1;
  std::vector<MapPoint> points;
  Eigen::Isometry3d turned = Eigen::Isometry3d::Identity();
  turned.linear() = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  MapPoints(layers, turned, Eigen::Vector3d::Zero(), 12.0, 1.0F, options, points);
  ASSERT_EQ(points.size(), 1U);
  EXPECT_NEAR(points[0].world_x_m, 7.75, 1e-9);
  EXPECT_NEAR(points[0].x_m, 7.5 / std::sqrt(2.0), 1e-5);
  EXPECT_NEAR(points[0].y_m, -8.0 / std::sqrt(2.0), 1e-5);
  MapPoints(layers, Eigen::Isometry3d::Identity(), Eigen::Vector3d::Zero(), 12.0, 1.0F, options, points);
  ASSERT_EQ(points.size(), 1U);
  EXPECT_NEAR(points[0].world_x_m, 5.75, 1e-9);
  // The window's last cell is 19: with blocks of 3, block 6 (cells 18 … 20) is cut, block 5 not.
  ScrollingLayers edge = Layers();
  Set(edge, 18, 0, 5.0F);
  Set(edge, 17, 0, 5.0F);
  options.downsample = 3;
  MapPoints(edge, Eigen::Isometry3d::Identity(), Eigen::Vector3d::Zero(), 100.0, 1.0F, options, points);
  ASSERT_EQ(points.size(), 1U);
  EXPECT_NEAR(points[0].world_x_m, 8.25, 1e-9);  // block 5: cells 15 … 17
  options.downsample = 17;
  EXPECT_THROW(MapPoints(edge, Eigen::Isometry3d::Identity(), Eigen::Vector3d::Zero(), 100.0, 1.0F, options, points),
               std::invalid_argument);
}

TEST(MapIntensities, QuantilesByRankTiesShareTheirMeanRank) {
  std::vector<float> lidar;
  for (int i = 99; i >= 0; --i) lidar.push_back(static_cast<float>(i));  // 0 … 99, any order
  std::vector<float> out;
  MapIntensities({0.9F, 0.6F, 0.9F, 0.7F}, lidar, IntensityRule::kQuantile, out);
  // Ranks: 0.6 → 0, 0.7 → 1, the two 0.9 → 2 and 3, mean 2.5; u = (rank + 0.5) / 4.
  ASSERT_EQ(out.size(), 4U);
  EXPECT_EQ(out[1], 12.0F);  // u = 0.125: the value at index floor(12.5)
  EXPECT_EQ(out[3], 37.0F);  // u = 0.375
  EXPECT_EQ(out[0], 75.0F);  // u = 0.75
  EXPECT_EQ(out[2], 75.0F);
  MapIntensities({0.9F, 0.6F}, lidar, IntensityRule::kMedian, out);
  EXPECT_EQ(out, (std::vector<float>{50.0F, 50.0F}));
  std::vector<float> none;
  MapIntensities({0.9F}, none, IntensityRule::kQuantile, out);
  EXPECT_EQ(out, std::vector<float>{0.0F});
  // One radar point takes the median.
  MapIntensities({0.7F}, lidar, IntensityRule::kQuantile, out);
  EXPECT_EQ(out, std::vector<float>{50.0F});
  // Intensities that are not whole numbers 0 … 255 (a foggy sweep's, on a 0-1 scale) take the
  // sorting path, with the same ranks.
  std::vector<float> scaled;
  for (int i = 0; i < 100; ++i) scaled.push_back(static_cast<float>((i * 37) % 100) / 1000.0F);
  MapIntensities({0.9F, 0.6F, 0.9F, 0.7F}, scaled, IntensityRule::kQuantile, out);
  EXPECT_EQ(out, (std::vector<float>{0.075F, 0.012F, 0.075F, 0.037F}));
  MapIntensities({0.9F}, scaled, IntensityRule::kMedian, out);
  EXPECT_EQ(out, std::vector<float>{0.05F});
  // Repeated values: the histogram's ranks are the sorted array's.
  std::vector<float> repeated = {3, 3, 3, 7, 7, 200, 0, 0};  // sorted: 0 0 3 3 3 7 7 200
  MapIntensities({0.6F, 0.7F, 0.8F, 0.9F}, repeated, IntensityRule::kQuantile, out);
  EXPECT_EQ(out, (std::vector<float>{0.0F, 3.0F, 7.0F, 200.0F}));  // ranks 1, 3, 5, 7 of 8
}

}  // namespace
}  // namespace parmg::lidar
