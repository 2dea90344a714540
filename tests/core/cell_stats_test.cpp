// SPDX-License-Identifier: BSD-3-Clause
// The metrics of ego views from per-slot records (parmg/core/cell_stats.hpp): the record of a cell
// by hand, record sums against ComputeMetrics, and ShownCellStats against a recount of the drawn
// view after every kind of change the layers take.
#include "parmg/core/cell_stats.hpp"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "parmg/core/polar_rasterizer.hpp"
#include "parmg/core/rules.hpp"
#include "parmg/core/simd.hpp"
#include "random_evidence.hpp"
#include "simd_levels.hpp"

namespace parmg {
namespace {

double H(double p) {
  return -p * std::log2(p) - (1 - p) * std::log2(1 - p);
}

TEST(CellStatsRecord, FieldsByHand) {
  constexpr std::uint32_t kOne = 1U << 29;  // one bit of entropy
  constexpr std::uint32_t kOccupied = 1U << 30, kEmpty = 1U << 31;
  EXPECT_EQ(CellStatsRecord(0.5F), kOne);    // unknown, one bit
  EXPECT_EQ(CellStatsRecord(0.0F), kEmpty);  // left out of the entropy sum, as in ComputeMetrics
  EXPECT_EQ(CellStatsRecord(1.0F), kOccupied);
  EXPECT_EQ(CellStatsRecord(0.9F), kOccupied | static_cast<std::uint32_t>(std::llround(H(0.9F) * kOne)));
  EXPECT_EQ(CellStatsRecord(0.1F), kEmpty | static_cast<std::uint32_t>(std::llround(H(0.1F) * kOne)));
  // The thresholds' own values are unknown (p > 0.55 is occupied, p < 0.45 empty).
  EXPECT_EQ(CellStatsRecord(0.55F) & (kOccupied | kEmpty), 0U);
  EXPECT_EQ(CellStatsRecord(0.45F) & (kOccupied | kEmpty), 0U);
  EXPECT_EQ(CellStatsRecord(0.6F, CellStateThresholds{0.7F, 0.3F}) & (kOccupied | kEmpty), 0U);
}

TEST(RecordMetrics, CountsAsComputeMetricsAndTheEntropyWithinTheBound) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> p(0.0F, 1.0F);
  std::vector<float> grid(250000);
  for (std::size_t i = 0; i < grid.size(); ++i) grid[i] = i % 4 == 0 ? 0.5F : i % 97 == 0 ? 1.0F : p(rng);
  const GridMetrics a = RecordMetrics(grid), b = ComputeMetrics(grid);
  EXPECT_EQ(a.cells, b.cells);
  EXPECT_EQ(a.occupied, b.occupied);
  EXPECT_EQ(a.empty, b.empty);
  EXPECT_EQ(a.unknown, b.unknown);
  EXPECT_EQ(a.sparsity, b.sparsity);
  EXPECT_LE(std::abs(a.entropy - b.entropy), EntropyBound(grid.size()));
  // The bound: half a unit of 2^-29 bit, and the double sum's rounding of 250 000 terms.
  EXPECT_NEAR(EntropyBound(grid.size()), std::ldexp(1.0, -30) + 250008.0 * std::ldexp(1.0, -53), 1e-25);
  EXPECT_LT(EntropyBound(11585 * 11585), 2e-8);  // far below metrics.csv's sixth digit at the widest view
}

// A wrapped window, evidence at random poses, dynamic marks that decay, steps and jumps of the
// window; after each, the records against a recount of the drawn view at random view poses.
class ShownCellStatsChanges : public ::testing::Test {
 protected:
  static constexpr std::int64_t kSide = 333;
  static constexpr std::int64_t kView = 201;
  static constexpr double kRes = 0.2;

  // The view from the records and the recount of the drawn one, at 'views' random view poses.
  void ExpectViewsAgree(ScrollingLayers& layers, ShownCellStats& stats, std::mt19937& rng, const char* after) {
    stats.Update(layers);
    std::uniform_real_distribution<double> off(-5.0, 5.0), yaw(-M_PI, M_PI);
    const double cx = (static_cast<double>(layers.origin_x()) + kSide / 2.0) * kRes;
    const double cy = (static_cast<double>(layers.origin_y()) + kSide / 2.0) * kRes;
    for (int k = 0; k < 3; ++k) {
      const double x = cx + off(rng), y = cy + off(rng), a = k == 0 ? 0.0 : yaw(rng);
      EgoGrid view;
      RenderEgoView(layers, x, y, a, kView, view);
      const GridMetrics drawn = RecordMetrics(view.probability), kept = stats.EgoViewMetrics(layers, x, y, a, kView);
      ASSERT_EQ(kept.cells, drawn.cells) << after;
      ASSERT_EQ(kept.occupied, drawn.occupied) << after << " view " << k;
      ASSERT_EQ(kept.empty, drawn.empty) << after << " view " << k;
      ASSERT_EQ(kept.unknown, drawn.unknown) << after << " view " << k;
      ASSERT_EQ(kept.entropy, drawn.entropy) << after << " view " << k;  // the same integer sum
      const GridMetrics full = ComputeMetrics(view.probability);
      ASSERT_EQ(kept.occupied, full.occupied);
      ASSERT_LE(std::abs(kept.entropy - full.entropy), EntropyBound(full.cells));
    }
  }
};

TEST_F(ShownCellStatsChanges, TheRecordsFollowEveryKindOfChange) {
  ScrollingLayers layers(kRes, kSide);
  layers.CenterOnCell(1000, -2000);
  ShownCellStats stats;
  std::mt19937 rng(11);
  ExpectViewsAgree(layers, stats, rng, "the empty window");
  const PolarGrid grid = TestGrid();
  std::uniform_real_distribution<double> pos(-20.0, 20.0), yaw(-M_PI, M_PI);
  std::uniform_int_distribution<int> step(-6, 6);
  std::int64_t cx = 1000, cy = -2000;
  std::size_t busy = 0;
  for (std::uint32_t seed = 1; seed <= 40; ++seed) {
    PolarEvidence e = RandomEvidence(seed, static_cast<PastSight>(seed % 3));
    AddRandomPatches(e, seed);
    const SensorPose2D pose{(static_cast<double>(cx) + 0.5) * kRes + pos(rng),
                            (static_cast<double>(cy) + 0.5) * kRes + pos(rng), yaw(rng)};
    PolarRasterizer rasterizer(grid);
    rasterizer.Apply(e, pose, layers, 7.0F);  // free cells, touched cells, dynamic marks
    ExpectViewsAgree(layers, stats, rng, "a scan");
    busy = std::max(busy, stats.last_update_slots());
    layers.DecayDynamic(0.5F, 0.05F, 7.0F);  // decays, and forgets some marks
    ExpectViewsAgree(layers, stats, rng, "a decay");
    cx += step(rng), cy += step(rng);
    layers.CenterOnCell(cx, cy);  // columns and rows scroll in
    ExpectViewsAgree(layers, stats, rng, "a scroll");
    if (seed % 13 == 0) {
      cx += 5 * kSide;
      layers.CenterOnCell(cx, cy);  // a jump: everything unknown
      ExpectViewsAgree(layers, stats, rng, "a jump");
    }
  }
  // Only what changed is read again: a scan's cells, not the window.
  EXPECT_GT(busy, 0U);
  EXPECT_LT(busy, static_cast<std::size_t>(kSide * kSide) / 2);
}

TEST_F(ShownCellStatsChanges, AWriteThatIsNotNotedIsNotSeen) {
  // The contract the writers keep: a layer written behind the change log's back stays unseen.
  ScrollingLayers layers(kRes, kSide);
  ShownCellStats stats;
  stats.Update(layers);
  const std::size_t slot = layers.Slot(layers.origin_x() + kSide / 2, layers.origin_y() + kSide / 2);
  layers.static_layer()[slot] = 5.0F;
  stats.Update(layers);
  const double x = (static_cast<double>(layers.origin_x()) + kSide / 2.0 + 0.5) * kRes;
  const double y = (static_cast<double>(layers.origin_y()) + kSide / 2.0 + 0.5) * kRes;
  EXPECT_EQ(stats.EgoViewMetrics(layers, x, y, 0.0, kView).occupied, 0U);
  layers.NoteChanged(slot);
  stats.Update(layers);
  EXPECT_EQ(stats.EgoViewMetrics(layers, x, y, 0.0, kView).occupied, 1U);
}

constexpr double kRes0 = 0.25;
constexpr std::int64_t kSide0 = 301;

class CellStatsAtLevel : public AtVectorLevel {};
PARMG_AT_EACH_VECTOR_LEVEL(CellStatsAtLevel);

TEST_P(CellStatsAtLevel, VectorAndScalarSumsAreEqual) {
  ScrollingLayers layers(kRes0, kSide0);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> l(-7.0F, 7.0F);
  for (std::int64_t i = 0; i < kSide0 * kSide0; ++i) layers.static_layer()[i] = i % 3 == 0 ? 0.0F : l(rng);
  layers.CenterOnCell(77, -31);  // a wrapped ring
  ShownCellStats stats;
  stats.Update(layers);
  std::uniform_real_distribution<double> off(-30.0, 30.0), yaw(-M_PI, M_PI);
  for (int k = 0; k < 20; ++k) {
    const double x = 77 * kRes0 + off(rng), y = -31 * kRes0 + off(rng), a = yaw(rng);
    const std::int64_t size = 150 + 7 * k;  // rows that end on every lane
    LimitSimd(SimdLevel::kScalar);
    const GridMetrics scalar = stats.EgoViewMetrics(layers, x, y, a, size);
    LimitSimd(GetParam());
    const GridMetrics vector = stats.EgoViewMetrics(layers, x, y, a, size);
    EXPECT_EQ(vector.occupied, scalar.occupied);
    EXPECT_EQ(vector.empty, scalar.empty);
    EXPECT_EQ(vector.entropy, scalar.entropy);
    EXPECT_GT(scalar.occupied, 0U);
  }
}

}  // namespace
}  // namespace parmg

namespace parmg {
namespace {

TEST(ScrollingLayersChangeLog, ALogThatOutgrowsTheWindowSaysAllChanged) {
  ScrollingLayers layers(0.5, 10);
  layers.NoteChanged(3);
  EXPECT_TRUE(layers.changed_runs().empty());  // off until a consumer turns it on
  layers.EnableChangeLog();
  for (int i = 0; i < 100; ++i) layers.NoteChanged(static_cast<std::size_t>(i));
  EXPECT_EQ(layers.changed_runs().size(), 100U);
  EXPECT_FALSE(layers.all_changed());
  layers.NoteChanged(0);  // 101 slots noted in a window of 100
  EXPECT_TRUE(layers.all_changed());
  EXPECT_TRUE(layers.changed_runs().empty());
  layers.NoteChanged(5);
  EXPECT_TRUE(layers.changed_runs().empty());
  layers.ClearChangeLog();
  EXPECT_FALSE(layers.all_changed());
  layers.NoteChanged(5, 2);
  ASSERT_EQ(layers.changed_runs().size(), 1U);
  EXPECT_EQ(layers.changed_runs()[0].slot, 5U);
  EXPECT_EQ(layers.changed_runs()[0].count, 2U);
}

}  // namespace
}  // namespace parmg
