// SPDX-License-Identifier: BSD-3-Clause
// The rasteriser: the free area against a per-cell reference: every window cell's azimuth bin by
// atan2, its range by hypot, its value by the documented PolarEvidence rule, in double precision.
#include "parmg/core/polar_rasterizer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "parmg/core/rules.hpp"
#include "parmg/core/simd.hpp"
#include "random_evidence.hpp"
#include "simd_levels.hpp"

namespace parmg {
namespace {

struct Reference {
  float value = 0.0F;
  bool near_boundary = false;  // within rounding of a bin edge, a reach or a range bin
};

// What a cell centre gets from one scan, computed directly from the definition.
Reference Expected(const PolarEvidence& e, const SensorPose2D& pose, double x, double y) {
  const double dx = x - pose.x_m, dy = y - pose.y_m;
  const double u = std::cos(pose.yaw_rad) * dx + std::sin(pose.yaw_rad) * dy;
  const double v = -std::sin(pose.yaw_rad) * dx + std::cos(pose.yaw_rad) * dy;
  const double r = std::hypot(u, v);
  const double bin_f = (std::atan2(v, u) - e.grid.azimuth_min_rad) / e.grid.azimuth_step_rad;
  Reference ref;
  const double eps_angle = 2e-5 / std::max(r, 1e-3) / e.grid.azimuth_step_rad;  // 20 µm across, in bins
  ref.near_boundary = std::abs(bin_f - std::round(bin_f)) < eps_angle + 1e-5;
  if (r == 0.0 || bin_f < 0.0 || bin_f >= e.grid.azimuth_bins) return ref;
  const auto bin = static_cast<std::size_t>(bin_f);
  const double free = e.free_reach_m[bin], los = e.los_reach_m[bin];
  const double range_bin_f = r / e.grid.range_step_m;
  ref.near_boundary = ref.near_boundary || std::abs(r - free) < 1e-4 * (1.0 + r) ||
                      std::abs(r - los) < 1e-4 * (1.0 + r) || std::abs(range_bin_f - std::round(range_bin_f)) < 1e-4;
  if (r > free) return ref;
  const auto rb = std::min<std::size_t>(static_cast<std::size_t>(range_bin_f), e.grid.range_bins - 1);
  ref.value = r <= los ? e.free_los_log_odds[rb] : e.free_nlos_log_odds[rb];
  return ref;
}

struct Comparison {
  std::size_t expected_cells = 0;  // cells the reference gives free evidence
  std::size_t mismatches = 0;
  std::size_t unexplained = 0;  // mismatches away from every boundary
};

Comparison Compare(const PolarEvidence& e, const SensorPose2D& pose, const ScrollingLayers& layers) {
  Comparison c;
  const double res = layers.resolution_m();
  for (std::int64_t gy = layers.origin_y(); gy < layers.origin_y() + layers.side_cells(); ++gy) {
    for (std::int64_t gx = layers.origin_x(); gx < layers.origin_x() + layers.side_cells(); ++gx) {
      const Reference ref = Expected(e, pose, (gx + 0.5) * res, (gy + 0.5) * res);
      const float got = layers.static_layer()[layers.Slot(gx, gy)];
      c.expected_cells += ref.value != 0.0F ? 1 : 0;
      if (got == ref.value) continue;
      ++c.mismatches;
      if (!ref.near_boundary) {
        if (++c.unexplained <= 5) {
          ADD_FAILURE() << "cell (" << gx << ", " << gy << "): got " << got << ", expected " << ref.value;
        }
      }
    }
  }
  return c;
}

// Sensor poses that exercise every case: all headings (the field of view straddling ±π, an edge
// exactly along a row), sensors off the cell grid, and a window whose ring buffer wraps inside
// the scan.
std::vector<SensorPose2D> Poses(const PolarGrid& g) {
  std::vector<SensorPose2D> poses = {{0.0, 0.0, 0.0},           {3.3, -2.7, M_PI / 2.0}, {-1.1, 0.6, M_PI},
                                     {0.06, 0.31, -M_PI / 2.0}, {2.0, 1.0, 2.9},         {-4.2, 3.3, -2.4}};
  // Edge 37 exactly along +x in the world (its direction has a zero y component).
  const double edge37 = static_cast<double>(g.azimuth_min_rad) + 37.0 * static_cast<double>(g.azimuth_step_rad);
  poses.push_back({0.7, -0.4, -edge37});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-5.0, 5.0), yaw(-M_PI, M_PI);
  for (int i = 0; i < 6; ++i) poses.push_back({pos(rng), pos(rng), yaw(rng)});
  return poses;
}

ScrollingLayers WrappedWindow() {
  ScrollingLayers layers(0.25, 361);  // 90 m: holds every 40 m reach from sensors near the centre
  layers.CenterOnCell(37, -53);       // origin off a multiple of the side: rows and columns wrap
  return layers;
}

TEST(PolarRasterizer, FreeAreaMatchesThePerCellDefinition) {
  const PolarGrid grid = TestGrid();
  std::size_t total_expected = 0, total_mismatches = 0;
  std::uint32_t seed = 1;
  for (const SensorPose2D& pose : Poses(grid)) {
    for (const PastSight past : {PastSight::kOwnTable, PastSight::kNothing, PastSight::kSameTable}) {
      const PolarEvidence e = RandomEvidence(seed++, past);
      ScrollingLayers layers = WrappedWindow();
      PolarRasterizer rasterizer(grid);
      const RasterStats stats = rasterizer.Apply(e, pose, layers, 7.0F);
      const Comparison c = Compare(e, pose, layers);
      SCOPED_TRACE("pose (" + std::to_string(pose.x_m) + ", " + std::to_string(pose.y_m) + ", " +
                   std::to_string(pose.yaw_rad) + ")");
      EXPECT_EQ(c.unexplained, 0U);
      EXPECT_GT(c.expected_cells, 1000U);
      // Every filled cell counted once: the count is the cells that changed, give or take the
      // boundary cells the reference cannot decide.
      EXPECT_LE(static_cast<double>(std::max(stats.free_cells, c.expected_cells) -
                                    std::min(stats.free_cells, c.expected_cells)),
                static_cast<double>(c.mismatches));
      total_expected += c.expected_cells;
      total_mismatches += c.mismatches;
    }
  }
  // Boundary cells are rare: under 0.1 % of the filled ones.
  EXPECT_LT(static_cast<double>(total_mismatches), 1e-3 * static_cast<double>(total_expected));
  std::printf("free area: %zu cells filled by the reference, %zu on a boundary decided otherwise\n", total_expected,
              total_mismatches);
}

// With one reach per wedge the rasteriser clips each wedge's row interval to the reach; with
// two it tests every cell against per-column reaches. A table past line of sight that differs
// only in a range bin no wedge reaches forces the second path with the same meaning: both must
// change the same cells to the same bits, at every SIMD level.
TEST(PolarRasterizer, ClippedIntervalsFillWhatThePerCellTestFills) {
  const PolarGrid grid = TestGrid();
  const std::size_t last = grid.range_bins - 1;
  std::uint32_t seed = 300;
  for (const SensorPose2D& pose : Poses(grid)) {
    for (const PastSight past : {PastSight::kSameTable, PastSight::kNothing}) {
      const PolarEvidence clipped = RandomEvidence(++seed, past);
      PolarEvidence tested = clipped;
      ASSERT_LT(*std::max_element(clipped.free_reach_m.begin(), clipped.free_reach_m.end()),
                static_cast<float>(last) * grid.range_step_m);
      tested.free_nlos_log_odds[last] = -0.25F;  // never reached: only the path changes
      if (past == PastSight::kNothing) {
        // Past line of sight nothing, in both: the reach of the first is min(los, free).
        for (std::size_t k = 0; k < grid.azimuth_bins; ++k) tested.free_reach_m[k] = tested.los_reach_m[k];
      }
      for (const SimdLevel level : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
        if (!CpuHas(level)) {  // the Levels/ tests report a missing level as skipped (or, required, failed)
          ExpectLevelNotRequired(level);
          continue;
        }
        LimitSimd(level);
        ScrollingLayers a = WrappedWindow(), b = WrappedWindow();
        PolarRasterizer ra(grid), rb(grid);
        const RasterStats sa = ra.Apply(clipped, pose, a, 7.0F);
        const RasterStats sb = rb.Apply(tested, pose, b, 7.0F);
        const auto n = static_cast<std::size_t>(a.side_cells() * a.side_cells());
        SCOPED_TRACE("seed " + std::to_string(seed) + ", level " + std::to_string(static_cast<int>(level)));
        EXPECT_EQ(std::memcmp(a.static_layer(), b.static_layer(), n * sizeof(float)), 0);
        EXPECT_EQ(sa.free_cells, sb.free_cells);
        EXPECT_GT(sa.free_cells, 1000U);
      }
    }
  }
  LimitSimd(SimdLevel::kAvx512);
}

TEST(PolarRasterizer, BadGridsAndScansThatMissTheWindow) {
  PolarGrid infinite = TestGrid();
  infinite.range_step_m = 1e38F;  // range_step · bins overflows to infinity
  EXPECT_THROW(PolarRasterizer{infinite}, std::invalid_argument);
  // A sensor far outside the window: no wedge reaches one of its rows; nothing changes.
  const PolarEvidence e = RandomEvidence(5, PastSight::kSameTable);
  for (const SensorPose2D& pose : {SensorPose2D{0.0, 500.0, 0.0}, SensorPose2D{500.0, 0.0, M_PI}}) {
    ScrollingLayers layers = WrappedWindow();
    PolarRasterizer rasterizer(TestGrid());
    const RasterStats stats = rasterizer.Apply(e, pose, layers, 7.0F);
    EXPECT_EQ(stats.free_cells, 0U);
    const auto n = static_cast<std::size_t>(layers.side_cells() * layers.side_cells());
    EXPECT_TRUE(std::all_of(layers.static_layer(), layers.static_layer() + n, [](float v) { return v == 0.0F; }));
  }
}

TEST(PolarRasterizer, RepeatedScansAddAndClamp) {
  const PolarGrid grid = TestGrid();
  const PolarEvidence e = RandomEvidence(99, PastSight::kOwnTable);
  const SensorPose2D pose{1.3, -0.8, 0.4};
  ScrollingLayers once = WrappedWindow(), many = WrappedWindow();
  PolarRasterizer rasterizer(grid);
  rasterizer.Apply(e, pose, once, 7.0F);
  for (int i = 0; i < 12; ++i) rasterizer.Apply(e, pose, many, 1.0F);
  const auto n = static_cast<std::size_t>(once.side_cells() * once.side_cells());
  std::size_t clamped = 0;
  for (std::size_t i = 0; i < n; ++i) {
    // 12 updates of v <= -0.4 reach the clamp -1 and stay there; untouched cells stay 0.
    ASSERT_EQ(many.static_layer()[i], once.static_layer()[i] == 0.0F ? 0.0F : -1.0F) << i;
    clamped += many.static_layer()[i] == -1.0F ? 1 : 0;
  }
  EXPECT_GT(clamped, 1000U);
}

class RasterizerAtLevel : public AtVectorLevel {};
PARMG_AT_EACH_VECTOR_LEVEL(RasterizerAtLevel);

TEST_P(RasterizerAtLevel, VectorAndScalarCodeGiveTheSameBits) {
  const SimdLevel level = GetParam();
  const PolarGrid grid = TestGrid();
  std::uint32_t seed = 50;
  for (const SensorPose2D& pose : Poses(grid)) {
    ++seed;
    PolarEvidence e = RandomEvidence(seed, static_cast<PastSight>(seed % 3));
    AddRandomPatches(e, seed);
    ScrollingLayers scalar = WrappedWindow();
    // Start from a busy layer so the clamp and the add both matter.
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> start(-7.0F, 7.0F);
    const auto n = static_cast<std::size_t>(scalar.side_cells() * scalar.side_cells());
    for (std::size_t i = 0; i < n; ++i) scalar.static_layer()[i] = start(rng);
    const std::vector<float> initial(scalar.static_layer(), scalar.static_layer() + n);
    PolarRasterizer reference(grid);
    LimitSimd(SimdLevel::kScalar);
    const RasterStats sb = reference.Apply(e, pose, scalar, 7.0F);
    ScrollingLayers simd = WrappedWindow();
    std::copy(initial.begin(), initial.end(), simd.static_layer());
    PolarRasterizer a(grid);
    LimitSimd(level);
    ASSERT_EQ(ActiveSimd(), level);
    const RasterStats sa = a.Apply(e, pose, simd, 7.0F);
    EXPECT_EQ(sa.free_cells, sb.free_cells);
    EXPECT_EQ(sa.occupied_cells, sb.occupied_cells);
    EXPECT_GT(sa.occupied_cells, 100U);
    EXPECT_EQ(std::memcmp(simd.static_layer(), scalar.static_layer(), n * sizeof(float)), 0);
    EXPECT_EQ(std::memcmp(simd.dynamic_layer(), scalar.dynamic_layer(), n * sizeof(float)), 0);
  }
}

// A busy evidential window: about a third of the cells hit (occupied evidence in (0, 7], its
// discount, free evidence in [-7, 0] and the value they show), the rest never hit (the free
// evidence in the static layer, and garbage in the other layers, which must not be read).
ScrollingLayers BusyEvidentialWindow(std::uint32_t seed, float kappa) {
  ScrollingLayers layers = WrappedWindow();
  layers.EnableEvidence(kappa);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> occupied(0.01F, 7.0F), free(-7.0F, 0.0F), share(0.0F, 1.0F);
  const auto n = static_cast<std::size_t>(layers.side_cells() * layers.side_cells());
  for (std::size_t i = 0; i < n; ++i) {
    const bool hit = share(rng) < 0.33F;
    layers.hit_layer()[i] = hit ? 1 : 0;
    layers.free_layer()[i] = free(rng);
    layers.occupied_layer()[i] = hit ? occupied(rng) : 99.0F;
    layers.discount_layer()[i] = hit ? FreeDiscount(layers.occupied_layer()[i], kappa) : -5.0F;
    layers.static_layer()[i] =
        hit ? EvidentialLogOdds(layers.occupied_layer()[i], layers.discount_layer()[i], layers.free_layer()[i], 7.0F)
            : free(rng);
  }
  return layers;
}

struct EvidentialCells {
  std::vector<std::uint8_t> hit;
  std::vector<float> shown, free, occupied, discount;
};

EvidentialCells Snapshot(const ScrollingLayers& l) {
  auto& m = const_cast<ScrollingLayers&>(l);  // the accessors of the extra layers are non-const
  const auto n = static_cast<std::size_t>(l.side_cells() * l.side_cells());
  return {{m.hit_layer(), m.hit_layer() + n},
          {l.static_layer(), l.static_layer() + n},
          {m.free_layer(), m.free_layer() + n},
          {m.occupied_layer(), m.occupied_layer() + n},
          {m.discount_layer(), m.discount_layer() + n}};
}

// One scan on the evidential layers against the rules applied cell by cell. What each cell gets
// comes from two scans of the same evidence on empty Bayes layers, which the tests above check
// against the definition: without the patches, its free evidence v; with them, its occupied
// evidence l > 0 where a static patch wins (a cell a patch touches without static evidence keeps
// 0 there). Free cells add v to F (never hit: to the value itself); hit cells add l to O (the
// first hit moves the value into F), and each shows EvidentialLogOdds.
TEST(PolarRasterizer, EvidentialLayersFollowTheRulesCellByCell) {
  const PolarGrid grid = TestGrid();
  const float kappa = 2.0F;
  std::uint32_t seed = 700;
  for (const SensorPose2D& pose : Poses(grid)) {
    ++seed;
    PolarEvidence free_only = RandomEvidence(seed, static_cast<PastSight>(seed % 3));
    PolarEvidence e = free_only;
    AddRandomPatches(e, seed);
    ScrollingLayers bayes_free = WrappedWindow(), bayes_patch = WrappedWindow();
    PolarRasterizer(grid).Apply(free_only, pose, bayes_free, 7.0F);
    PolarRasterizer(grid).Apply(e, pose, bayes_patch, 7.0F);
    ScrollingLayers layers = BusyEvidentialWindow(seed, kappa);
    const EvidentialCells before = Snapshot(layers);
    PolarRasterizer(grid).Apply(e, pose, layers, 7.0F);
    const EvidentialCells after = Snapshot(layers);
    std::size_t hits = 0, frees = 0, first_hits = 0;
    for (std::size_t i = 0; i < before.shown.size(); ++i) {
      const float v = bayes_free.static_layer()[i], l = bayes_patch.static_layer()[i];
      EvidentialCells want = {
          {before.hit[i]}, {before.shown[i]}, {before.free[i]}, {before.occupied[i]}, {before.discount[i]}};
      if (l > 0.0F) {  // a static patch's cell
        const bool was_hit = before.hit[i] != 0;
        first_hits += was_hit ? 0 : 1;
        want.free[0] = was_hit ? before.free[i] : before.shown[i];
        want.occupied[0] = AddOccupiedEvidence(was_hit ? before.occupied[i] : 0.0F, l, 7.0F);
        want.discount[0] = FreeDiscount(want.occupied[0], kappa);
        want.shown[0] = EvidentialLogOdds(want.occupied[0], want.discount[0], want.free[0], 7.0F);
        want.hit[0] = 1;
        ++hits;
      } else if (l == v && v < 0.0F) {  // a free cell no patch touched
        if (before.hit[i] != 0) {
          want.free[0] = AddFreeEvidence(before.free[i], v, 7.0F);
          want.shown[0] = EvidentialLogOdds(before.occupied[i], before.discount[i], want.free[0], 7.0F);
        } else {
          want.shown[0] = AddFreeEvidence(before.shown[i], v, 7.0F);
        }
        ++frees;
      }
      ASSERT_EQ(after.hit[i], want.hit[0]) << i;
      ASSERT_EQ(after.shown[i], want.shown[0]) << i << " v " << v << " l " << l;
      ASSERT_EQ(after.free[i], want.free[0]) << i;
      ASSERT_EQ(after.occupied[i], want.occupied[0]) << i;
      ASSERT_EQ(after.discount[i], want.discount[0]) << i;
    }
    EXPECT_GT(hits, 50U);
    EXPECT_GT(first_hits, 20U);
    EXPECT_GT(frees, 1000U);
  }
}

TEST_P(RasterizerAtLevel, EvidentialVectorAndScalarCodeGiveTheSameBits) {
  const SimdLevel level = GetParam();
  const PolarGrid grid = TestGrid();
  std::uint32_t seed = 900;
  for (const SensorPose2D& pose : Poses(grid)) {
    ++seed;
    PolarEvidence e = RandomEvidence(seed, static_cast<PastSight>(seed % 3));
    AddRandomPatches(e, seed);
    ScrollingLayers scalar = BusyEvidentialWindow(seed, 2.0F), simd = BusyEvidentialWindow(seed, 2.0F);
    LimitSimd(SimdLevel::kScalar);
    const RasterStats sb = PolarRasterizer(grid).Apply(e, pose, scalar, 7.0F);
    LimitSimd(level);
    ASSERT_EQ(ActiveSimd(), level);
    const RasterStats sa = PolarRasterizer(grid).Apply(e, pose, simd, 7.0F);
    EXPECT_EQ(sa.free_cells, sb.free_cells);
    EXPECT_GT(sa.free_cells, 1000U);
    const EvidentialCells a = Snapshot(simd), b = Snapshot(scalar);
    EXPECT_EQ(a.hit, b.hit);
    EXPECT_EQ(std::memcmp(a.shown.data(), b.shown.data(), a.shown.size() * sizeof(float)), 0);
    EXPECT_EQ(std::memcmp(a.free.data(), b.free.data(), a.free.size() * sizeof(float)), 0);
    EXPECT_EQ(std::memcmp(a.occupied.data(), b.occupied.data(), a.occupied.size() * sizeof(float)), 0);
    EXPECT_EQ(std::memcmp(a.discount.data(), b.discount.data(), a.discount.size() * sizeof(float)), 0);
  }
}

}  // namespace
}  // namespace parmg

namespace parmg {
namespace {

// The decay by hand: 2 -> 1 -> 0.5; -0.3 -> -0.15 -> 0.075 < 0.1, forgotten and no longer
// tracked; a value at the limit stays within it.
TEST(ScrollingLayers, DecayHalvesForgetsBelowTheThresholdAndUntracks) {
  ScrollingLayers layers(0.5, 64);
  const std::size_t a = layers.Slot(0, 0), b = layers.Slot(1, 0), c = layers.Slot(2, 0);
  for (const auto& [slot, v] : {std::pair<std::size_t, float>{a, 2.0F}, {b, -0.3F}, {c, 7.0F}}) {
    layers.SetDynamic(slot, v);
    layers.ActivateDynamic(slot);
  }
  layers.DecayDynamic(0.5F, 0.1F, 7.0F);
  EXPECT_EQ(layers.DynamicValue(a), 1.0F);
  EXPECT_EQ(layers.DynamicValue(b), -0.15F);
  EXPECT_EQ(layers.DynamicValue(c), 3.5F);
  EXPECT_EQ(layers.active_dynamic_slots().size(), 3U);
  layers.DecayDynamic(0.5F, 0.1F, 7.0F);
  EXPECT_EQ(layers.DynamicValue(a), 0.5F);
  EXPECT_EQ(layers.DynamicValue(b), 0.0F);
  EXPECT_EQ(layers.active_dynamic_slots().size(), 2U);
  layers.DecayDynamic(1.0F, 0.1F, 1.0F);  // a lower limit clamps
  EXPECT_EQ(layers.DynamicValue(c), 1.0F);
}

TEST(ScrollingLayers, StepsClearExactlyTheCellsThatEnterAndKeepTheRest) {
  // Marks every cell with its world coordinates, scrolls by steps that make the ring wrap in
  // both axes and both directions, and checks each cell: kept if it was in the window before,
  // 0 if it entered.
  constexpr std::int64_t kSide = 37;
  ScrollingLayers layers(0.5, kSide);
  auto mark = [](std::int64_t gx, std::int64_t gy) { return static_cast<float>(1 + (gx + 500) * 1000 + (gy + 500)); };
  auto fill = [&]() {
    for (std::int64_t gy = layers.origin_y(); gy < layers.origin_y() + kSide; ++gy) {
      for (std::int64_t gx = layers.origin_x(); gx < layers.origin_x() + kSide; ++gx) {
        layers.static_layer()[layers.Slot(gx, gy)] = mark(gx, gy);
        layers.SetDynamic(layers.Slot(gx, gy), -mark(gx, gy));
        layers.ActivateDynamic(layers.Slot(gx, gy));
      }
    }
  };
  layers.CenterOnCell(5, -3);
  fill();
  for (const auto& [cx, cy] : {std::pair<std::int64_t, std::int64_t>{21, -3}, {21, 13}, {-2, 13}, {-2, -30}, {30, 0}}) {
    const std::int64_t old_x = layers.origin_x(), old_y = layers.origin_y();
    layers.CenterOnCell(cx, cy);
    std::size_t kept_cells = 0;
    for (std::int64_t gy = layers.origin_y(); gy < layers.origin_y() + kSide; ++gy) {
      for (std::int64_t gx = layers.origin_x(); gx < layers.origin_x() + kSide; ++gx) {
        const bool kept = gx >= old_x && gx < old_x + kSide && gy >= old_y && gy < old_y + kSide;
        ASSERT_EQ(layers.static_layer()[layers.Slot(gx, gy)], kept ? mark(gx, gy) : 0.0F) << gx << ", " << gy;
        ASSERT_EQ(layers.dynamic_layer()[layers.Slot(gx, gy)], kept ? -mark(gx, gy) : 0.0F) << gx << ", " << gy;
        kept_cells += kept ? 1 : 0;
      }
    }
    EXPECT_EQ(layers.active_dynamic_slots().size(), kept_cells);  // the cells that entered are no longer tracked
    fill();
  }
}

}  // namespace
}  // namespace parmg

namespace parmg {
namespace {

// Fills one scan of one-bin wedges and counts cells filled twice and cells missed well inside.
struct FillCount {
  std::size_t twice = 0, missed = 0, inside = 0;
};

FillCount CountFills(const PolarGrid& g, const PolarEvidence& e, const SensorPose2D& pose, double resolution,
                     std::int64_t side, double reach) {
  ScrollingLayers layers(resolution, side);
  PolarRasterizer rasterizer(g);
  rasterizer.Apply(e, pose, layers, 7.0F);
  FillCount n;
  for (std::int64_t gy = layers.origin_y(); gy < layers.origin_y() + layers.side_cells(); ++gy) {
    for (std::int64_t gx = layers.origin_x(); gx < layers.origin_x() + layers.side_cells(); ++gx) {
      const float v = layers.static_layer()[layers.Slot(gx, gy)];
      n.twice += v < -1.0F ? 1 : 0;
      const double dx = (gx + 0.5) * resolution - pose.x_m, dy = (gy + 0.5) * resolution - pose.y_m;
      const double u = std::cos(pose.yaw_rad) * dx + std::sin(pose.yaw_rad) * dy;
      const double w = -std::sin(pose.yaw_rad) * dx + std::cos(pose.yaw_rad) * dy;
      const double r = std::hypot(u, w), a = std::atan2(w, u);
      if (r > 0.5 && r < reach - 0.1 && a > g.azimuth_min_rad + 1e-3 && a < g.azimuth_max_rad() - 1e-3) {
        ++n.inside;  // well inside: must be filled
        n.missed += v == 0.0F ? 1 : 0;
      }
    }
  }
  return n;
}

// One-bin wedges (reaches alternate by 1 mm) and one table value (-1) everywhere.
PolarEvidence OneBinWedges(const PolarGrid& g, float reach) {
  PolarEvidence e;
  e.Reset(g);
  for (std::uint32_t k = 0; k < g.azimuth_bins; ++k) {
    e.free_reach_m[k] = e.los_reach_m[k] = k % 2 == 0 ? reach : reach - 0.001F;
  }
  std::fill(e.free_los_log_odds.begin(), e.free_los_log_odds.end(), -1.0F);
  std::fill(e.free_nlos_log_odds.begin(), e.free_nlos_log_odds.end(), -1.0F);
  return e;
}

TEST(PolarRasterizer, ANearlyLevelEdgeFarOutFillsLikeAnyOther) {
  // Two wedges meeting at azimuth 0 exactly, each 1.5 rad wide; yaw π turns that edge to
  // sin π = 1.2e-16: its crossing moves 3.3e17 cells per metre of row at 0.025 m and leaves the
  // 64-bit range beyond 28 m, while the wide wedge reaches rows 35 m away.
  PolarGrid g;
  g.azimuth_min_rad = -1.5F;
  g.azimuth_step_rad = 0.0078125F;  // edge 192 at 0 exactly
  g.azimuth_bins = 384;
  g.range_step_m = 0.1F;
  g.range_bins = 400;
  PolarEvidence e;
  e.Reset(g);
  for (std::uint32_t k = 0; k < g.azimuth_bins; ++k) e.free_reach_m[k] = e.los_reach_m[k] = k < 192 ? 35.0F : 34.999F;
  std::fill(e.free_los_log_odds.begin(), e.free_los_log_odds.end(), -1.0F);
  std::fill(e.free_nlos_log_odds.begin(), e.free_nlos_log_odds.end(), -1.0F);
  for (const SimdLevel level : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
    if (!CpuHas(level)) {  // the Levels/ tests report a missing level as skipped (or, required, failed)
      ExpectLevelNotRequired(level);
      continue;
    }
    LimitSimd(level);
    const FillCount n = CountFills(g, e, SensorPose2D{0.0, 0.0, M_PI}, 0.025, 2817, 35.0);
    EXPECT_EQ(n.twice, 0U) << static_cast<int>(level);
    EXPECT_EQ(n.missed, 0U) << static_cast<int>(level);
    EXPECT_GT(n.inside, 2500000U) << static_cast<int>(level);
  }
  LimitSimd(SimdLevel::kAvx512);
}

TEST(PolarRasterizer, EveryCellOfTheFreeAreaIsFilledExactlyOnce) {
  // One-bin wedges (reaches alternate by 1 mm) with one table value: a cell filled twice would hold
  // -2, a cell missed between two wedges 0. Edges on exact binary angles, an edge exactly along the
  // rows (yaw 0, azimuth 0) and a nearly level one (yaw π: sin π = 1.2e-16, a crossing slope of
  // 1e16 cells per metre) are the hard cases.
  PolarGrid g;
  g.azimuth_min_rad = -0.5F;        // exact in binary, as is the step: edge 64 lies at 0 exactly
  g.azimuth_step_rad = 0.0078125F;  // 2^-7 rad
  g.azimuth_bins = 128;
  g.range_step_m = 0.1F;
  g.range_bins = 300;
  const PolarEvidence e = OneBinWedges(g, 25.0F);
  for (const SensorPose2D& pose :
       {SensorPose2D{0.0, 0.0, 0.0}, SensorPose2D{0.125, 0.125, 0.0}, SensorPose2D{0.0, 0.0, M_PI},
        SensorPose2D{0.3, -0.7, M_PI / 2.0}, SensorPose2D{0.0, 0.0, -M_PI / 2.0}}) {
    for (const SimdLevel level : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
      if (!CpuHas(level)) {  // the Levels/ tests report a missing level as skipped (or, required, failed)
        ExpectLevelNotRequired(level);
        continue;
      }
      LimitSimd(level);
      const FillCount n = CountFills(g, e, pose, 0.125, 501, 25.0);
      const std::string where =
          "yaw " + std::to_string(pose.yaw_rad) + ", level " + std::to_string(static_cast<int>(level));
      EXPECT_EQ(n.twice, 0U) << where;
      EXPECT_EQ(n.missed, 0U) << where;
      EXPECT_GT(n.inside, 15000U) << where;
    }
  }
  LimitSimd(SimdLevel::kAvx512);
}

}  // namespace
}  // namespace parmg
