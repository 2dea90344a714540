// SPDX-License-Identifier: BSD-3-Clause
// The ego view's orientation convention, the probability table and the two-slice height cells.
#include "parmg/core/ego_view.hpp"
#include "parmg/core/simd.hpp"

#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "kernels/fast_round.hpp"
#include "parmg/core/rules.hpp"
#include "simd_levels.hpp"

namespace parmg {
namespace {

// Writes 'value' into the static layer at world point (x, y).
void Put(ScrollingLayers& layers, double x, double y, float value) {
  const auto gx = static_cast<std::int64_t>(std::floor(x / layers.resolution_m()));
  const auto gy = static_cast<std::int64_t>(std::floor(y / layers.resolution_m()));
  ASSERT_TRUE(layers.Contains(gx, gy));
  layers.static_layer()[layers.Slot(gx, gy)] = value;
}

TEST(Logistic, MatchesTheLogisticFunctionAndIsExactAtZero) {
  EXPECT_EQ(Logistic(0.0F), 0.5F);
  double worst_map = 0.0, worst_wide = 0.0;  // relative error in the map's range and far beyond it
  for (float l = -40.0F; l <= 40.0F; l += 0.00137F) {
    const double exact = Probability(l);
    const double error = std::abs(Logistic(l) - exact) / exact;
    (std::abs(l) <= 10.0F ? worst_map : worst_wide) = std::max(std::abs(l) <= 10.0F ? worst_map : worst_wide, error);
  }
  EXPECT_LT(worst_map, 1e-6);
  EXPECT_LT(worst_wide, 3e-6);
  EXPECT_NEAR(Logistic(7.0F), Probability(7.0), 2e-7);
  EXPECT_NEAR(Logistic(-7.0F), Probability(-7.0), 1e-9);
}

TEST(EgoView, UpIsForwardLeftIsLeftAndTheReferenceIsTheCentreCell) {
  ScrollingLayers layers(0.5, 64);
  layers.CenterOnCell(0, 0);
  // Vehicle at (3.25, -2.25) heading +90° (world +y): forward is world +y, left is world -x.
  Put(layers, 3.25, -2.25, 2.0F);         // the reference view itself
  Put(layers, 3.25, -2.25 + 5.0, 3.0F);   // 5 m ahead
  Put(layers, 3.25 - 4.0, -2.25, -1.0F);  // 4 m to the left
  EgoGrid view;
  RenderEgoView(layers, 3.25, -2.25, M_PI / 2, 21, view);
  ASSERT_EQ(view.size_cells, 21);
  const std::int64_t c = 10;
  EXPECT_NEAR(view.at(c, c), Probability(2.0), 1e-5);
  EXPECT_NEAR(view.at(c - 10, c), Probability(3.0), 1e-5);  // 5 m ahead = 10 rows up
  EXPECT_NEAR(view.at(c, c - 8), Probability(-1.0), 1e-5);  // 4 m left = 8 columns left
  EXPECT_EQ(view.at(c + 5, c + 5), 0.5F);
  // Outside the window: unknown.
  RenderEgoView(layers, 500.0, 0.0, 0.0, 21, view);
  for (const float p : view.probability) EXPECT_EQ(p, 0.5F);
}

TEST(EgoView, DynamicMarksShowOverTheStaticMapOnly) {
  ScrollingLayers layers(1.0, 32);
  layers.CenterOnCell(0, 0);
  Put(layers, 2.5, 0.5, -3.0F);  // free in the static layer ...
  const std::size_t slot = layers.Slot(2, 0);
  layers.SetDynamic(slot, 1.5F);  // ... with a moving car on it
  layers.ActivateDynamic(slot);
  Put(layers, 4.5, 0.5, 5.0F);  // static wall stronger than the dynamic mark on it
  layers.SetDynamic(layers.Slot(4, 0), 1.0F);
  layers.ActivateDynamic(layers.Slot(4, 0));
  EgoGrid view;
  RenderEgoView(layers, 0.5, 0.5, 0.0, 11, view);
  EXPECT_NEAR(view.at(5 - 2, 5), Probability(1.5), 1e-5);
  EXPECT_NEAR(view.at(5 - 4, 5), Probability(5.0), 1e-5);
  EXPECT_EQ(view.at(5, 5), 0.5F);
}

// Two windows alike except that one holds random dynamic marks and the other has them folded
// into its static layer by the overlay's rule (shown where d > 0 and d > static).
struct MarkedAndFolded {
  ScrollingLayers with_marks, folded;
  std::size_t marks = 0;
  MarkedAndFolded(double resolution, std::int64_t side) : with_marks(resolution, side), folded(resolution, side) {
    with_marks.CenterOnCell(-411, 95);
    folded.CenterOnCell(-411, 95);
    std::uint32_t state = 777;
    auto next = [&]() { return state = state * 1664525U + 1013904223U; };
    const auto n = static_cast<std::size_t>(side * side);
    for (std::size_t i = 0; i < n; ++i) {
      const float st = static_cast<float>((next() >> 8) % 14001) / 1000.0F - 7.0F;
      with_marks.static_layer()[i] = st;
      folded.static_layer()[i] = st;
      if ((next() >> 8) % 7 != 0) continue;  // one cell in seven has a moving object on it
      const float d = static_cast<float>((next() >> 8) % 7001) / 1000.0F;
      with_marks.SetDynamic(i, d);
      with_marks.ActivateDynamic(i);
      if (d > 0.0F && d > st) folded.static_layer()[i] = d, ++marks;
    }
  }
};

TEST(EgoView, TheOverlayMarksExactlyTheCellsTheStaticPassSamples) {
  // The overlay maps each dynamic cell back to the view cells that sample it; the folded map,
  // drawn without overlay, must come out bit for bit alike, at every SIMD level. The wide view
  // checks the fixed-point steps' drift along 1601-cell rows.
  for (const auto& [side, view_size] : {std::pair<std::int64_t, std::int64_t>{300, 281}, {2300, 1601}}) {
    const MarkedAndFolded maps(0.2, side);
    ASSERT_GT(maps.marks, 1000U);
    for (const double yaw : {0.0, 0.01, 0.5, M_PI / 4, 1.7, M_PI, -2.2}) {
      for (const SimdLevel level : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
        if (!CpuHas(level)) {  // the Levels/ tests report a missing level as skipped (or, required, failed)
          ExpectLevelNotRequired(level);
          continue;
        }
        LimitSimd(level);
        EgoGrid a, b;
        RenderEgoView(maps.with_marks, -78.31, 19.07, yaw, view_size, a);
        RenderEgoView(maps.folded, -78.31, 19.07, yaw, view_size, b);
        std::size_t differ = 0;
        for (std::size_t i = 0; i < a.probability.size(); ++i) differ += a.probability[i] != b.probability[i] ? 1 : 0;
        EXPECT_EQ(differ, 0U) << "view " << view_size << ", yaw " << yaw << ", level " << static_cast<int>(level);
      }
    }
    LimitSimd(SimdLevel::kAvx512);
  }
}

TEST(EgoView, ViewsWiderThanTheWidestWindowAllowsAreRefused) {
  ScrollingLayers layers(0.5, 64);
  EgoGrid view;
  EXPECT_THROW(RenderEgoView(layers, 0.0, 0.0, 0.0, kMaxEgoViewCells + 1, view), std::invalid_argument);
  EXPECT_THROW(RenderEgoView(layers, 0.0, 0.0, 0.0, 0, view), std::invalid_argument);
  EXPECT_NO_THROW(RenderEgoView(layers, 0.0, 0.0, 0.0, 1, view));
  EXPECT_EQ(view.probability.size(), 1U);
}

class EgoViewAtLevel : public AtVectorLevel {};
PARMG_AT_EACH_VECTOR_LEVEL(EgoViewAtLevel);

TEST_P(EgoViewAtLevel, VectorAndScalarRowsGiveTheSameBits) {
  const SimdLevel level = GetParam();
  ScrollingLayers layers(0.1, 400);
  layers.CenterOnCell(1234, -567);
  std::uint32_t state = 12345;
  for (std::int64_t i = 0; i < 400 * 400; ++i) {
    state = state * 1664525U + 1013904223U;
    layers.static_layer()[i] = (state >> 8) % 3 == 0 ? 0.0F : static_cast<float>((state >> 8) % 14001) / 1000.0F - 7.0F;
  }
  for (const double yaw : {0.0, 0.3, M_PI / 4, 2.0, -2.9}) {
    EgoGrid scalar;
    LimitSimd(SimdLevel::kScalar);
    RenderEgoView(layers, 123.43, -56.71, yaw, 251, scalar);
    EgoGrid simd;
    LimitSimd(level);
    ASSERT_EQ(ActiveSimd(), level);
    RenderEgoView(layers, 123.43, -56.71, yaw, 251, simd);
    ASSERT_EQ(simd.probability.size(), scalar.probability.size());
    EXPECT_EQ(std::memcmp(simd.probability.data(), scalar.probability.data(), simd.probability.size() * sizeof(float)),
              0)
        << yaw;
  }
}

}  // namespace
}  // namespace parmg

namespace parmg {
namespace {

// The ego view's row starts round with FastLround: std::llround's results, halves included.
TEST(FastLround, IsLlroundOnHalvesNeighboursAndTheViewsRange) {
  std::vector<double> xs = {0.0,
                            -0.0,
                            0.5,
                            -0.5,
                            1.5,
                            -1.5,
                            2.5,
                            -2.5,
                            0.49999999999999994,
                            -0.49999999999999994,
                            1073741823.5,
                            -1073741824.5,
                            65535.999999,
                            -65536.000001};
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> any(-16384.0 * 65536.0, 16384.0 * 65536.0);
  for (int i = 0; i < 100000; ++i) xs.push_back(any(rng));
  for (int i = -1000; i <= 1000; ++i) {
    xs.push_back(i + 0.5);
    xs.push_back(std::nextafter(i + 0.5, 1e9));
    xs.push_back(std::nextafter(i + 0.5, -1e9));
  }
  for (const double x : xs) EXPECT_EQ(kernels::FastLround(x), std::llround(x)) << x;
}

}  // namespace
}  // namespace parmg
