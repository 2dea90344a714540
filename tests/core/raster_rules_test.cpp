// SPDX-License-Identifier: BSD-3-Clause
// The rasteriser's rules on grids small enough to compute by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <utility>

#include "parmg/core/polar_rasterizer.hpp"
#include "parmg/core/rules.hpp"
#include "raster/touched_cells.hpp"

namespace parmg {
namespace {

// Two azimuth bins of 20° (bin 0: [-20°, 0°), bin 1: [0°, 20°)), four range bins of 1 m.
PolarGrid TwoBins() {
  PolarGrid g;
  g.azimuth_min_rad = static_cast<float>(-20.0 * M_PI / 180.0);
  g.azimuth_step_rad = static_cast<float>(20.0 * M_PI / 180.0);
  g.azimuth_bins = 2;
  g.range_step_m = 1.0F;
  g.range_bins = 4;
  return g;
}

// The static layer's non-zero cells, by world cell.
std::map<std::pair<std::int64_t, std::int64_t>, float> NonZero(const ScrollingLayers& layers) {
  std::map<std::pair<std::int64_t, std::int64_t>, float> cells;
  for (std::int64_t gy = layers.origin_y(); gy < layers.origin_y() + layers.side_cells(); ++gy) {
    for (std::int64_t gx = layers.origin_x(); gx < layers.origin_x() + layers.side_cells(); ++gx) {
      const float v = layers.static_layer()[layers.Slot(gx, gy)];
      if (v != 0.0F) cells[{gx, gy}] = v;
    }
  }
  return cells;
}

// A cell belongs to the bin that holds the azimuth of its centre, start edge inclusive. The
// sensor sits at the centre of row 0 (y = 0.5 m) facing +x, so row 0's centres lie on the 0°
// edge: they are bin 1's, not bin 0's. With 1 m cells and a 3 m reach in bin 1:
//   row 0, centres x = 0.5, 1.5, 2.5 (azimuth 0, r <= 3): free; x = 3.5: beyond the reach.
//   row 1, centres (0.5, 1), (1.5, 1), (2.5, 1): azimuths 63°, 34°, 22°, all past bin 1's 20°.
TEST(RasterRules, ACellBelongsToTheBinHoldingItsCentreStartEdgeInclusive) {
  const PolarGrid grid = TwoBins();
  const SensorPose2D pose{0.0, 0.5, 0.0};
  for (const std::uint32_t bin : {0U, 1U}) {
    PolarEvidence e;
    e.Reset(grid);
    e.los_reach_m[bin] = e.free_reach_m[bin] = 3.0F;
    e.free_los_log_odds = {-0.5F, -0.5F, -0.5F, -0.5F};
    e.free_nlos_log_odds = e.free_los_log_odds;
    ScrollingLayers layers(1.0, 16);
    PolarRasterizer rasterizer(grid);
    const RasterStats stats = rasterizer.Apply(e, pose, layers, 7.0F);
    const auto cells = NonZero(layers);
    if (bin == 1) {
      const std::map<std::pair<std::int64_t, std::int64_t>, float> expected = {
          {{0, 0}, -0.5F}, {{1, 0}, -0.5F}, {{2, 0}, -0.5F}};
      EXPECT_EQ(cells, expected);
      EXPECT_EQ(stats.free_cells, 3U);
    } else {
      // Bin 0's end edge (0°) is exclusive: row 0 is not its; row -1's centres lie at y = -1 m,
      // (0.5, -1), (1.5, -1), (2.5, -1): azimuths -63°, -34°, -22°, all before -20°.
      EXPECT_TRUE(cells.empty());
      EXPECT_EQ(stats.free_cells, 0U);
    }
  }
}

// The free evidence of a cell is its range bin's: r = 0.5 is in bin 0, 1.5 in bin 1, 2.5 in bin 2.
TEST(RasterRules, AFreeCellTakesTheEvidenceOfItsRangeBinOncePerScan) {
  const PolarGrid grid = TwoBins();
  PolarEvidence e;
  e.Reset(grid);
  e.los_reach_m[1] = e.free_reach_m[1] = 3.0F;
  e.free_los_log_odds = {-0.1F, -0.2F, -0.3F, -0.4F};
  e.free_nlos_log_odds = e.free_los_log_odds;
  ScrollingLayers layers(1.0, 16);
  PolarRasterizer rasterizer(grid);
  rasterizer.Apply(e, SensorPose2D{0.0, 0.5, 0.0}, layers, 7.0F);
  rasterizer.Apply(e, SensorPose2D{0.0, 0.5, 0.0}, layers, 0.5F);  // the second scan is clamped to ±0.5
  const std::map<std::pair<std::int64_t, std::int64_t>, float> expected = {
      {{0, 0}, UpdateLogOdds(-0.1F, -0.1F, 0.5F)}, {{1, 0}, -0.4F}, {{2, 0}, -0.5F}};
  EXPECT_EQ(NonZero(layers), expected);
}

// One target's footprint: a 2 × 2 patch (range [2, 3) and [3, 4) m, azimuth [-0.2, 0) and
// [0, 0.2) rad, values 1 2 / 3 4 range-major), the sensor at the origin facing +x, 1 m cells.
// Cell centres and the bins that hold them:
//   (2.5,  0.5): r 2.55, azimuth  0.197: bin (0, 1) = 2, but it holds the detection (3 m, 0.1 rad
//                at (2.985, 0.300)), which is sampled at the detection: bin (1, 1) = 4
//   (3.5,  0.5): r 3.54, azimuth  0.142: bin (1, 1) = 4
//   (2.5, -0.5): r 2.55, azimuth -0.197: bin (0, 0) = 1
//   (3.5, -0.5): r 3.54, azimuth -0.142: bin (1, 0) = 3
//   (1.5, ±0.5): r 1.58 < 2; (2.5, 1.5), (3.5, 1.5): azimuths 0.54, 0.40 > 0.2; (4.5, 0.5): r 4.53.
TEST(RasterRules, OneTargetsFootprintTakesTheBinOfEachCellCentre) {
  const PolarGrid grid = TwoBins();
  PolarEvidence e;
  e.Reset(grid);
  OccupiedPatch patch;
  patch.range0_m = 2.0F, patch.range_step_m = 1.0F, patch.range_bins = 2;
  patch.azimuth0_rad = -0.2F, patch.azimuth_step_rad = 0.2F, patch.azimuth_bins = 2;
  patch.peak_range_m = 3.0F, patch.peak_azimuth_rad = 0.1F;
  e.patches.push_back(patch);
  e.patch_values = {1.0F, 2.0F, 3.0F, 4.0F};
  ScrollingLayers layers(1.0, 16);
  PolarRasterizer rasterizer(grid);
  const RasterStats stats = rasterizer.Apply(e, SensorPose2D{0.0, 0.0, 0.0}, layers, 7.0F);
  const std::map<std::pair<std::int64_t, std::int64_t>, float> expected = {
      {{2, 0}, 4.0F}, {{3, 0}, 4.0F}, {{2, -1}, 1.0F}, {{3, -1}, 3.0F}};
  EXPECT_EQ(NonZero(layers), expected);
  EXPECT_EQ(stats.occupied_cells, 4U);
  std::vector<std::uint32_t> hits;
  rasterizer.StaticHitSlots(hits);
  EXPECT_EQ(hits.size(), 4U);
}

TEST(TouchedCells, FindsEachSlotOnceKeepsFirstTouchOrderAndClears) {
  raster::TouchedCells cells;
  cells.Find(7).Take(1.0F, false);
  cells.Find(9).Take(2.0F, true);
  cells.Find(7).Take(3.0F, false);
  cells.Find(7).Take(0.5F, false);
  cells.AddUnique(11).Take(-1.0F, false);
  ASSERT_EQ(cells.size(), 3U);
  auto it = cells.begin();
  EXPECT_EQ(it->slot, 7U);
  EXPECT_EQ(it->static_max, 3.0F);  // the maximum
  EXPECT_TRUE(it->has_static);
  EXPECT_FALSE(it->has_dynamic);
  ++it;
  EXPECT_EQ(it->slot, 9U);
  EXPECT_EQ(it->dynamic_max, 2.0F);
  EXPECT_FALSE(it->has_static);
  ++it;
  EXPECT_EQ(it->slot, 11U);
  EXPECT_EQ(it->static_max, -1.0F);  // the first value, however low
  cells.Clear();
  EXPECT_EQ(cells.size(), 0U);
  EXPECT_EQ(cells.Find(7).has_static, false);  // forgotten, and found again as new
}

TEST(TouchedCells, GrowsPastItsFirstTableAndStillFindsEverySlot) {
  raster::TouchedCells cells;
  for (std::uint32_t s = 0; s < 10000; ++s) cells.Find(s * 4096U).Take(static_cast<float>(s), false);
  EXPECT_GE(cells.buckets(), 2U * cells.size());  // at most half full
  for (std::uint32_t s = 0; s < 10000; ++s) {
    ASSERT_EQ(cells.Find(s * 4096U).static_max, static_cast<float>(s));
  }
  EXPECT_EQ(cells.size(), 10000U);
}

TEST(Rules, UpdateClampDecayAndTheOutputRule) {
  EXPECT_EQ(UpdateLogOdds(6.5F, 1.0F, 7.0F), 7.0F);
  EXPECT_EQ(UpdateLogOdds(-6.5F, -1.0F, 7.0F), -7.0F);
  EXPECT_EQ(UpdateLogOdds(1.0F, -0.25F, 7.0F), 0.75F);
  EXPECT_EQ(DecayLogOdds(2.0F, 0.5F, 7.0F, 0.01F), 1.0F);
  EXPECT_EQ(DecayLogOdds(0.015F, 0.5F, 7.0F, 0.01F), 0.0F);  // 0.0075 < 0.01: forgotten
  EXPECT_EQ(ShownLogOdds(1.0F, 2.0F), 2.0F);                 // dynamic above static
  EXPECT_EQ(ShownLogOdds(3.0F, 2.0F), 3.0F);                 // static above dynamic
  EXPECT_EQ(ShownLogOdds(-3.0F, -1.0F), -3.0F);              // negative dynamic evidence never shows
  EXPECT_NEAR(Probability(Logit(0.7)), 0.7, 1e-12);
}

// The evidential rules by hand (limit 7, kappa 2): free and occupied evidence each summed and
// clamped on its own side of 0; the discount e^(-O/kappa); the shown value O + d·F, clamped.
TEST(Rules, EvidentialSumsEachSideApartAndDiscountsFreeByOccupied) {
  EXPECT_EQ(AddFreeEvidence(-1.0F, -0.5F, 7.0F), -1.5F);
  EXPECT_EQ(AddFreeEvidence(-6.75F, -0.5F, 7.0F), -7.0F);  // clamped at -limit
  EXPECT_EQ(AddFreeEvidence(-0.25F, 0.5F, 7.0F), 0.0F);    // never above 0
  EXPECT_EQ(AddOccupiedEvidence(1.0F, 0.5F, 7.0F), 1.5F);
  EXPECT_EQ(AddOccupiedEvidence(6.75F, 0.5F, 7.0F), 7.0F);   // clamped at limit
  EXPECT_EQ(AddOccupiedEvidence(0.25F, -0.5F, 7.0F), 0.0F);  // never below 0
  EXPECT_EQ(FreeDiscount(0.0F, 2.0F), 1.0F);                 // never hit: free counts in full
  EXPECT_FLOAT_EQ(FreeDiscount(2.0F, 2.0F), 0.36787944F);    // e^-1
  EXPECT_FLOAT_EQ(FreeDiscount(4.0F, 2.0F), 0.13533528F);    // e^-2
  // Hit once with 2 (d = e^-1), then missed by four scans of -1: S = 2 - 4/e = 0.5285, still
  // occupied; the Bayes layer would show 2 - 4 = -2, free.
  EXPECT_FLOAT_EQ(EvidentialLogOdds(2.0F, FreeDiscount(2.0F, 2.0F), -4.0F, 7.0F), 0.52848224F);
  EXPECT_EQ(EvidentialLogOdds(7.0F, 1.0F, 0.0F, 7.0F), 7.0F);
  EXPECT_EQ(EvidentialLogOdds(0.0F, 1.0F, -7.0F, 7.0F), -7.0F);  // never hit: S = F
  EXPECT_EQ(EvidentialLogOdds(7.0F, 1.0F, 3.0F, 7.0F), 7.0F);    // clamped
}

}  // namespace
}  // namespace parmg
