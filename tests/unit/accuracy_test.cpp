// SPDX-License-Identifier: BSD-3-Clause
// Scores against ground truth on grids small enough to count by hand.
#include "parmg/core/accuracy.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace parmg {
namespace {

// A 6 × 6 grid from a picture: ground truth '#' occupied, '.' free; map 'O' occupied (0.9),
// 'E' empty (0.1), '?' unknown (0.5), 'w' weakly occupied (0.6), 'e' weakly empty (0.4).
struct Case {
  std::vector<float> p;
  std::vector<std::uint8_t> gt;
};

Case Make(const std::vector<std::string>& truth, const std::vector<std::string>& map) {
  Case c;
  for (const std::string& row : truth)
    for (const char ch : row) c.gt.push_back(ch == '#' ? 1 : 0);
  for (const std::string& row : map) {
    for (const char ch : row) {
      c.p.push_back(ch == 'O' ? 0.9F : ch == 'E' ? 0.1F : ch == 'w' ? 0.6F : ch == 'e' ? 0.4F : 0.5F);
    }
  }
  return c;
}

TEST(Accuracy, PrecisionRecallFreePrecisionByHand) {
  // A wall in column 3, two cells thick in rows 4-5.
  const Case c = Make({"...#..", "...#..", "...#..", "...#..", "...##.", "...##."},
                      {"EEEO??", "EEEO??", "EEE???", "EEOE??", "OEE???", "??????"});
  const AccuracyMetrics m = ScoreAgainstGroundTruth(c.p, c.gt, 6);
  // Map occupied: (0,3), (1,3), (3,2), (4,0); the first three are within one cell of the wall.
  EXPECT_EQ(m.map_occupied, 4U);
  EXPECT_DOUBLE_EQ(m.occupied_precision, 3.0 / 4.0);
  // Map empty: 3 + 3 + 3 + 3 + 2 = 14 cells, of which (3,3) lies on the wall.
  EXPECT_EQ(m.map_empty, 14U);
  EXPECT_DOUBLE_EQ(m.free_precision, 13.0 / 14.0);
  // All 8 wall cells are surface cells (a free 4-neighbour each); (5,4) has no known cell within
  // one cell, so 7 are observed. A map-occupied cell within one cell: (0,3), (1,3), (2,3), (3,3)
  // and (4,3) (the last three through (1,3) or (3,2)); not (4,4) or (5,3).
  EXPECT_EQ(m.surface_observed, 7U);
  EXPECT_DOUBLE_EQ(m.occupied_recall, 5.0 / 7.0);
}

TEST(Accuracy, RocAucWithTiesByHand) {
  // One row of 5 known cells: truth occupied at 0 and 2 (surface: they have free neighbours).
  std::vector<std::uint8_t> gt = {1, 0, 1, 0, 0};
  std::vector<float> p = {0.9F, 0.6F, 0.6F, 0.1F, 0.1F};
  // 5 × 5 grid: put the row in row 0, everything else unknown and free.
  std::vector<std::uint8_t> g(25, 0);
  std::vector<float> q(25, 0.5F);
  for (int i = 0; i < 5; ++i) g[i] = gt[i], q[i] = p[i];
  const AccuracyMetrics m = ScoreAgainstGroundTruth(q, g, 5);
  // Positives 0.9, 0.6; negatives 0.6, 0.1, 0.1: 0.9 beats 3; 0.6 ties 1 (0.5) and beats 2. 5.5 / 6.
  EXPECT_EQ(m.scored_cells, 5U);
  EXPECT_DOUBLE_EQ(m.roc_auc, 5.5 / 6.0);
}

TEST(Accuracy, UndefinedRatesAreNaNAndSizesAreChecked) {
  const std::vector<float> unknown(16, 0.5F);
  const std::vector<std::uint8_t> free(16, 0);
  const AccuracyMetrics m = ScoreAgainstGroundTruth(unknown, free, 4);
  EXPECT_TRUE(std::isnan(m.occupied_precision));
  EXPECT_TRUE(std::isnan(m.occupied_recall));
  EXPECT_TRUE(std::isnan(m.free_precision));
  EXPECT_TRUE(std::isnan(m.roc_auc));
  EXPECT_THROW(ScoreAgainstGroundTruth(unknown, free, 3), std::invalid_argument);
}

}  // namespace
}  // namespace parmg
