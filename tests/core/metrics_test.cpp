// SPDX-License-Identifier: BSD-3-Clause
// Chapter 5 metrics on grids small enough to count by hand, and the thesis's raw-baseline figures.
#include "parmg/core/metrics.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace parmg {
namespace {

TEST(Metrics, CellStatesSparsityAndEntropyByHand) {
  // 0.9 occupied, 0.1 and 0.0 empty, 0.5 and 0.55 (boundary: unknown) unknown, 1.0 occupied.
  const std::vector<float> p = {0.9F, 0.1F, 0.0F, 0.5F, 0.55F, 1.0F};
  const GridMetrics m = ComputeMetrics(p);
  EXPECT_EQ(m.cells, 6U);
  EXPECT_EQ(m.occupied, 2U);
  EXPECT_EQ(m.empty, 2U);
  EXPECT_EQ(m.unknown, 2U);
  EXPECT_DOUBLE_EQ(m.sparsity, 2.0 / 6.0);
  auto h = [](double q) { return -q * std::log2(q) - (1 - q) * std::log2(1 - q); };
  // p = 0 and p = 1 are left out of the sum but stay in the mean's denominator.
  EXPECT_NEAR(m.entropy, (h(0.9F) + h(0.1F) + 1.0 + h(0.55F)) / 6.0, 1e-7);
}

TEST(Metrics, RawBaselineReproducesTheThesisEntropies) {
  // Thesis 5.2: raw entropy 0.9812 / 0.9952 / 0.9988 / 0.9997 on 100 m grids at 1 / 0.5 / 0.25 /
  // 0.125 m. Those are 1 - n/cells for n ≈ 192 detection cells: the 191.6 points per fused frame
  // of the whole range, not the 122.6 within 50 m (docs/radar-ism.md). 192 points in distinct cells:
  std::vector<std::pair<float, float>> detections;
  for (int i = 0; i < 16; ++i) {
    for (int j = 0; j < 12; ++j) detections.emplace_back(-45.0F + 6.0F * i + 0.3F, -40.0F + 7.0F * j + 0.3F);
  }
  const std::vector<std::pair<double, double>> expected = {
      {1.0, 0.9812}, {0.5, 0.9952}, {0.25, 0.9988}, {0.125, 0.9997}};
  for (const auto& [res, entropy] : expected) {
    const auto size = static_cast<std::int64_t>(std::llround(100.0 / res)) + 1;
    const GridMetrics m = RawDetectionMetrics(detections, size, res);
    EXPECT_EQ(m.occupied, 192U) << res;
    EXPECT_DOUBLE_EQ(m.entropy, 1.0 - 192.0 / static_cast<double>(size * size)) << res;
    EXPECT_NEAR(m.entropy, entropy, 0.00006) << res;  // the thesis's four figures, to their last digit
    // Its raw sparsity "above 98.7 %" is for the 122.6 points within 50 m.
    const std::vector<std::pair<float, float>> within_50m(detections.begin(), detections.begin() + 123);
    EXPECT_GT(RawDetectionMetrics(within_50m, size, res).sparsity, 0.987) << res;
  }
  // Two detections in one cell count once; one outside the grid not at all.
  const GridMetrics m = RawDetectionMetrics({{0.0F, 0.0F}, {0.1F, 0.1F}, {80.0F, 0.0F}}, 101, 1.0);
  EXPECT_EQ(m.occupied, 1U);
  EXPECT_EQ(m.unknown, 101U * 101U - 1U);
}

}  // namespace
}  // namespace parmg
