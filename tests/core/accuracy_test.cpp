// SPDX-License-Identifier: BSD-3-Clause
// Scores against the visible ground truth on grids small enough to count by hand.
#include "parmg/core/accuracy.hpp"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

namespace parmg {
namespace {

// A grid from two pictures. Truth: '#' visible surface, '.' visible free, 'h' hidden, 'x' unseen. Map: 'O'
// occupied (0.9), 'E' empty (0.1), '?' unknown (0.5), 'w' weakly occupied (0.6), 'e' weakly empty (0.4).
struct Case {
  std::vector<float> p;
  std::vector<std::uint8_t> labels;
};

Case Make(const std::vector<std::string>& truth, const std::vector<std::string>& map) {
  Case c;
  for (const std::string& row : truth) {
    for (const char ch : row) {
      c.labels.push_back(ch == '#' ? kVisibleSurface : ch == '.' ? kVisibleFree : ch == 'h' ? kHidden : kUnseen);
    }
  }
  for (const std::string& row : map) {
    for (const char ch : row) {
      c.p.push_back(ch == 'O' ? 0.9F : ch == 'E' ? 0.1F : ch == 'w' ? 0.6F : ch == 'e' ? 0.4F : 0.5F);
    }
  }
  return c;
}

TEST(Accuracy, EveryScoreByHand) {
  // A wall in column 2 seen from the left; the cells behind it are unseen.
  const Case c = Make({"..#x", "..#x", "..#x", "...."},  //
                      {"EEOO", "EE??", "EEE?", "OEE?"});
  const AccuracyMetrics m = ScoreAgainstVisibleTruth(c.p, c.labels, 4);
  EXPECT_EQ(m.visible_surface, 3U);
  EXPECT_EQ(m.visible_free, 10U);
  // Map-occupied cells of V: (0,2) on the wall and (3,0) far from it; (0,3) is unseen, not scored.
  EXPECT_EQ(m.map_occupied, 2U);
  EXPECT_DOUBLE_EQ(m.occupied_precision, 1.0 / 2.0);
  // Surfaces with a map-occupied cell within one cell: (0,2) itself, (1,2) through (0,2) or the
  // unseen (0,3); (2,2) has none (it is marked empty).
  EXPECT_DOUBLE_EQ(m.occupied_recall, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.occupied_f1, 4.0 / 7.0);
  // Map-empty cells of V: 8 on visible free cells and (2,2) on the wall.
  EXPECT_EQ(m.map_empty, 9U);
  EXPECT_EQ(m.surface_empty, 1U);
  EXPECT_DOUBLE_EQ(m.free_precision, 8.0 / 9.0);
  EXPECT_DOUBLE_EQ(m.free_recall, 8.0 / 10.0);
  EXPECT_EQ(m.map_known, 11U);
  EXPECT_DOUBLE_EQ(m.coverage, 11.0 / 13.0);
  // IoU without tolerance: occupied 1 / (1 + 1 false + 2 missed); free 8 / (9 + 10 - 8).
  EXPECT_DOUBLE_EQ(m.iou_occupied, 1.0 / 4.0);
  EXPECT_DOUBLE_EQ(m.iou_free, 8.0 / 11.0);
  EXPECT_DOUBLE_EQ(m.miou, (1.0 / 4.0 + 8.0 / 11.0) / 2.0);
  // Positives 0.9, 0.5, 0.1 against negatives 0.1 × 8, 0.9, 0.5: 9.5 + 8.5 + 4 of 30.
  EXPECT_DOUBLE_EQ(m.roc_auc, 22.0 / 30.0);
}

TEST(Accuracy, AModelOfOccupiedEvidenceOnlyLosesRecallForTheSurfacesItMisses) {
  // A wall of five surface cells; the model marks two of them and says nothing else.
  const Case c = Make({".....", ".....", "#####", "xxxxx", "xxxxx"},  //
                      {"?????", "?????", "O???O", "?????", "?????"});
  const AccuracyMetrics m = ScoreAgainstVisibleTruth(c.p, c.labels, 5);
  EXPECT_DOUBLE_EQ(m.occupied_precision, 1.0);
  // (2,0), (2,1) through (2,0); (2,3), (2,4) through (2,4); (2,2) has none within one cell.
  EXPECT_DOUBLE_EQ(m.occupied_recall, 4.0 / 5.0);
  EXPECT_TRUE(std::isnan(m.free_precision));
  EXPECT_DOUBLE_EQ(m.free_recall, 0.0);
  EXPECT_DOUBLE_EQ(m.coverage, 2.0 / 15.0);
  EXPECT_DOUBLE_EQ(m.iou_occupied, 2.0 / 5.0);
  EXPECT_DOUBLE_EQ(m.iou_free, 0.0);
  // Two positives at 0.9 beat all 10 negatives; three at 0.5 tie them: (20 + 15) / 50.
  EXPECT_DOUBLE_EQ(m.roc_auc, 35.0 / 50.0);
}

TEST(Accuracy, AnAllUnknownMapCoversNothingAndRanksAtChance) {
  const Case c = Make({"..#", "..#", "xxx"}, {"???", "???", "???"});
  const AccuracyMetrics m = ScoreAgainstVisibleTruth(c.p, c.labels, 3);
  EXPECT_DOUBLE_EQ(m.coverage, 0.0);
  EXPECT_DOUBLE_EQ(m.roc_auc, 0.5);
  EXPECT_DOUBLE_EQ(m.occupied_recall, 0.0);
  EXPECT_DOUBLE_EQ(m.free_recall, 0.0);
  EXPECT_TRUE(std::isnan(m.occupied_precision));
  EXPECT_DOUBLE_EQ(m.occupied_f1, 0.0);  // surfaces to find and none found: the worst, not undefined
  EXPECT_TRUE(std::isnan(m.free_precision));
  EXPECT_DOUBLE_EQ(m.miou, 0.0);
}

TEST(Accuracy, FreeEvidenceBehindTheSurfaceLeaksAndIsScoredNowhereElse) {
  // The wall of EveryScoreByHand with the cells behind it hidden (in the radar's reach, never
  // seen); the map paints two of them empty and leaves one unknown.
  const Case c = Make({"..#h", "..#h", "..#h", "...."},  //
                      {"EEOE", "EE?e", "EEE?", "OEE?"});
  const AccuracyMetrics m = ScoreAgainstVisibleTruth(c.p, c.labels, 4);
  EXPECT_EQ(m.hidden_empty, 2U);  // 'e' (0.4) is below empty_below (0.45) too
  EXPECT_EQ(m.map_empty, 9U);     // the visible cells as before: hidden ones are not in V
  EXPECT_DOUBLE_EQ(m.leaked_free, 2.0 / 11.0);
  EXPECT_DOUBLE_EQ(m.free_precision, 8.0 / 9.0);
  EXPECT_DOUBLE_EQ(m.coverage, 11.0 / 13.0);
  // No empty cell at all: undefined.
  EXPECT_TRUE(std::isnan(ScoreAgainstVisibleTruth(std::vector<float>(4, 0.5F), {kHidden, 1, 1, 2}, 2).leaked_free));
}

TEST(Accuracy, UnseenCellsAreNotScoredAndSizesAreChecked) {
  // Everything the map claims lies where no ray went.
  const Case c = Make({"xxx", "x.x", "xxx"}, {"OOO", "O?O", "EEE"});
  const AccuracyMetrics m = ScoreAgainstVisibleTruth(c.p, c.labels, 3);
  EXPECT_EQ(m.map_occupied, 0U);
  EXPECT_EQ(m.map_empty, 0U);
  EXPECT_TRUE(std::isnan(m.occupied_precision));
  EXPECT_TRUE(std::isnan(m.occupied_recall));  // no surface seen
  EXPECT_TRUE(std::isnan(m.occupied_f1));
  EXPECT_TRUE(std::isnan(m.roc_auc));  // one class only
  EXPECT_DOUBLE_EQ(m.coverage, 0.0);
  EXPECT_THROW(ScoreAgainstVisibleTruth(c.p, c.labels, 4), std::invalid_argument);
}

}  // namespace
}  // namespace parmg
