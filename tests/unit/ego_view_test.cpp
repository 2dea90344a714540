// SPDX-License-Identifier: BSD-3-Clause
// The ego view's orientation convention, the probability table and the two-slice height cells.
#include "parmg/core/ego_view.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "parmg/core/log_odds.hpp"

namespace parmg {
namespace {

// Writes 'value' into the static layer at world point (x, y).
void Put(ScrollingLayers& layers, double x, double y, float value) {
  const auto gx = static_cast<std::int64_t>(std::floor(x / layers.resolution_m()));
  const auto gy = static_cast<std::int64_t>(std::floor(y / layers.resolution_m()));
  ASSERT_TRUE(layers.Contains(gx, gy));
  layers.static_layer()[layers.Slot(gx, gy)] = value;
}

TEST(ProbabilityTable, MatchesTheLogisticAndIsExactAtZero) {
  const ProbabilityTable table(7.0F);
  EXPECT_EQ(table(0.0F), 0.5F);
  for (float l = -7.0F; l <= 7.0F; l += 0.0137F) EXPECT_NEAR(table(l), Probability(l), 1e-5) << l;
  EXPECT_NEAR(table(-9.0F), Probability(-7.0), 1e-6);  // beyond the clamp: the clamp's value
  EXPECT_NEAR(table(9.0F), Probability(7.0), 1e-6);
}

TEST(EgoView, UpIsForwardLeftIsLeftAndTheReferenceIsTheCentreCell) {
  ScrollingLayers layers(0.5, 64);
  layers.CenterOnCell(0, 0);
  const ProbabilityTable table(7.0F);
  // Vehicle at (3.25, -2.25) heading +90° (world +y): forward is world +y, left is world -x.
  Put(layers, 3.25, -2.25, 2.0F);         // the reference view itself
  Put(layers, 3.25, -2.25 + 5.0, 3.0F);   // 5 m ahead
  Put(layers, 3.25 - 4.0, -2.25, -1.0F);  // 4 m to the left
  EgoGrid view;
  RenderEgoView(layers, table, 3.25, -2.25, M_PI / 2, 21, view);
  ASSERT_EQ(view.size_cells, 21);
  const std::int64_t c = 10;
  EXPECT_NEAR(view.at(c, c), Probability(2.0), 1e-5);
  EXPECT_NEAR(view.at(c - 10, c), Probability(3.0), 1e-5);  // 5 m ahead = 10 rows up
  EXPECT_NEAR(view.at(c, c - 8), Probability(-1.0), 1e-5);  // 4 m left = 8 columns left
  EXPECT_EQ(view.at(c + 5, c + 5), 0.5F);
  // Outside the window: unknown.
  RenderEgoView(layers, table, 500.0, 0.0, 0.0, 21, view);
  for (const float p : view.probability) EXPECT_EQ(p, 0.5F);
}

TEST(EgoView, DynamicMarksShowOverTheStaticMapOnly) {
  ScrollingLayers layers(1.0, 32);
  layers.CenterOnCell(0, 0);
  const ProbabilityTable table(7.0F);
  Put(layers, 2.5, 0.5, -3.0F);  // free in the static layer ...
  const std::size_t slot = layers.Slot(2, 0);
  layers.dynamic_layer()[slot] = 1.5F;  // ... with a moving car on it
  layers.ActivateDynamic(slot);
  Put(layers, 4.5, 0.5, 5.0F);  // static wall stronger than the dynamic mark on it
  layers.dynamic_layer()[layers.Slot(4, 0)] = 1.0F;
  layers.ActivateDynamic(layers.Slot(4, 0));
  EgoGrid view;
  RenderEgoView(layers, table, 0.5, 0.5, 0.0, 11, view);
  EXPECT_NEAR(view.at(5 - 2, 5), Probability(1.5), 1e-5);
  EXPECT_NEAR(view.at(5 - 4, 5), Probability(5.0), 1e-5);
  EXPECT_EQ(view.at(5, 5), 0.5F);
}

TEST(TwoSlices, OccupiedUpFreeOnTheGroundUnknownLeftOut) {
  EgoGrid view;
  view.size_cells = 3;
  view.resolution_m = 0.5;
  view.probability = {0.5F, 0.9F, 0.5F,  //
                      0.2F, 0.5F, 0.5F,  //
                      0.5F, 0.5F, 0.56F};
  std::vector<SlicePoint> cells;
  TwoSliceCells(view, 1.56F, CellStateThresholds{}, cells);
  ASSERT_EQ(cells.size(), 3U);
  // (row 0, col 1): 0.5 m ahead, centred; occupied: at the reference height.
  EXPECT_FLOAT_EQ(cells[0].x_m, 0.5F);
  EXPECT_FLOAT_EQ(cells[0].y_m, 0.0F);
  EXPECT_FLOAT_EQ(cells[0].z_m, 1.56F);
  EXPECT_FLOAT_EQ(cells[0].probability, 0.9F);
  // (row 1, col 0): 0.5 m to the left; empty: on the road.
  EXPECT_FLOAT_EQ(cells[1].x_m, 0.0F);
  EXPECT_FLOAT_EQ(cells[1].y_m, 0.5F);
  EXPECT_FLOAT_EQ(cells[1].z_m, 0.0F);
  // (row 2, col 2): behind and to the right, just over the occupied threshold.
  EXPECT_FLOAT_EQ(cells[2].x_m, -0.5F);
  EXPECT_FLOAT_EQ(cells[2].y_m, -0.5F);
  EXPECT_FLOAT_EQ(cells[2].z_m, 1.56F);
}

}  // namespace
}  // namespace parmg
