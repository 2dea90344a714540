// SPDX-License-Identifier: BSD-3-Clause
// Detection along range: each detector on rows worked out by hand.
#include "parmg/core/polar_detect.hpp"

#include <vector>

#include <gtest/gtest.h>

namespace parmg {
namespace {

std::vector<std::int32_t> Bins(const std::vector<std::uint8_t>& row, const PolarDetectConfig& c, std::int32_t first = 0,
                               std::int32_t last = 1 << 20) {
  std::vector<PolarPeak> peaks;
  DetectAlongRange(row.data(), static_cast<std::int32_t>(row.size()), first, last, c, peaks);
  std::vector<std::int32_t> bins;
  for (const PolarPeak& p : peaks) {
    EXPECT_EQ(p.power, row[p.bin]);
    bins.push_back(p.bin);
  }
  return bins;
}

TEST(PolarDetect, CellAveragingCfarByHand) {
  // Guard 0, one training bin a side, 12 counts over their mean:
  // bin 3: (10 + 10) / 2 = 10, 40 > 22 detected; bin 2: (0 + 40) / 2 = 20, 10 is not; bin 8: (0 + 0) / 2,
  // 30 > 12 detected; bin 0 has only its right neighbour (0), and 0 is not above 12.
  PolarDetectConfig c;
  c.detector = PolarDetector::kCaCfar;
  c.guard_bins = 0, c.training_bins = 1, c.threshold = 12.0;
  EXPECT_EQ(Bins({0, 0, 10, 40, 10, 0, 0, 0, 30, 0}, c), (std::vector<std::int32_t>{3, 8}));
  // A guard of one: bin 3's noise is bins 1 and 5 (0): 40 > 12; bin 2's is bins 0 and 4 (5): 10 is
  // not above 17; bin 8's is bin 6 alone (the row ends before bin 10): 0, and 30 > 12.
  c.guard_bins = 1;
  EXPECT_EQ(Bins({0, 0, 10, 40, 10, 0, 0, 0, 30, 0}, c), (std::vector<std::int32_t>{3, 8}));
}

TEST(PolarDetect, OrderedStatisticSeesATargetBesideAStrongerOne) {
  // Guard 0, two training bins a side, 20 counts over the noise. Bin 3 (40) has 100 two bins on:
  // CA's noise (0 + 0 + 0 + 100) / 4 = 25 masks it (40 < 45); OS's median rank floor(0.5 · 3) = 1
  // of {0, 0, 0, 100} is 0, so 40 > 20 is detected. Bin 5 (100): CA (40 + 0 + 0 + 0) / 4 = 10, OS 0.
  const std::vector<std::uint8_t> row = {0, 0, 0, 40, 0, 100, 0, 0, 0};
  PolarDetectConfig c;
  c.guard_bins = 0, c.training_bins = 2, c.threshold = 20.0, c.os_rank = 0.5;
  c.detector = PolarDetector::kCaCfar;
  EXPECT_EQ(Bins(row, c), (std::vector<std::int32_t>{5}));
  c.detector = PolarDetector::kOsCfar;
  EXPECT_EQ(Bins(row, c), (std::vector<std::int32_t>{3, 5}));
  // The highest rank is the window's maximum: 100 beside bin 3 and 40 beside bin 5 both mask.
  c.os_rank = 1.0;
  EXPECT_EQ(Bins(row, c), (std::vector<std::int32_t>{5}));
}

TEST(PolarDetect, KStrongestKeepsTheMostPowerNearerFirstOnTies) {
  // At least 15 counts: bins 1 (80), 2 (20), 3 (80), 4 (90). The two strongest: 4, then the 80s'
  // nearer one, 1; in range order.
  const std::vector<std::uint8_t> row = {5, 80, 20, 80, 90, 10};
  PolarDetectConfig c;
  c.detector = PolarDetector::kKStrongest;
  c.threshold = 15.0, c.k_strongest = 2, c.peaks_only = false;
  EXPECT_EQ(Bins(row, c), (std::vector<std::int32_t>{1, 4}));
  // Three: 1, 3, 4; with peaks only, 3 and 4 are one run and 4 holds more.
  c.k_strongest = 3;
  EXPECT_EQ(Bins(row, c), (std::vector<std::int32_t>{1, 3, 4}));
  c.peaks_only = true;
  EXPECT_EQ(Bins(row, c), (std::vector<std::int32_t>{1, 4}));
  // Within bins [2, 6) only: 3 and 4 strongest, one run, 4.
  c.k_strongest = 2;
  EXPECT_EQ(Bins(row, c, 2, 6), (std::vector<std::int32_t>{4}));
  // Nothing reaches 100 counts.
  c.threshold = 100.0;
  EXPECT_TRUE(Bins(row, c).empty());
}

TEST(PolarDetect, PowerKeepsEveryBinOfAtLeastTheThresholdWithItsPower) {
  // At least 20 counts: bins 1 (80), 2 (20), 3 (80), 4 (90): every one, peaks_only or not (the
  // row itself is the evidence), each with its own power; within [2, 6): 2, 3, 4.
  const std::vector<std::uint8_t> row = {5, 80, 20, 80, 90, 10};
  PolarDetectConfig c;
  c.detector = PolarDetector::kPower;
  c.threshold = 20.0, c.peaks_only = true;
  EXPECT_EQ(Bins(row, c), (std::vector<std::int32_t>{1, 2, 3, 4}));
  std::vector<PolarPeak> out;
  DetectAlongRange(row.data(), static_cast<std::int32_t>(row.size()), 2, 6, c, out);
  ASSERT_EQ(out.size(), 3U);
  EXPECT_EQ(out[0].power, 20.0F);
  EXPECT_EQ(out[1].power, 80.0F);
  EXPECT_EQ(out[2].power, 90.0F);
}

TEST(PolarDetect, PeaksOnlyKeepsTheStrongestOfEachRunAndRangesAreClipped) {
  // CA, guard 0, training 3, 5 counts: the plateau 30, 50, 40 in zeros is detected at all three
  // bins (bin 4's noise (0 + 0 + 30 + 40 + 0 + 0) / 6 = 11.7, and 50 > 16.7; bin 3's (0 + 0 + 0 +
  // 50 + 40 + 0) / 6 = 15, 30 > 20; bin 5's (0 + 30 + 50 + 0 + 0 + 0) / 6 = 13.3, 40 > 18.3; bin 2's
  // five cells hold 120: 0 is not above 29); peaks only keeps 4.
  const std::vector<std::uint8_t> row = {0, 0, 0, 30, 50, 40, 0, 0, 0, 0};
  PolarDetectConfig c;
  c.detector = PolarDetector::kCaCfar;
  c.guard_bins = 0, c.training_bins = 3, c.threshold = 5.0, c.peaks_only = false;
  EXPECT_EQ(Bins(row, c), (std::vector<std::int32_t>{3, 4, 5}));
  c.peaks_only = true;
  EXPECT_EQ(Bins(row, c), (std::vector<std::int32_t>{4}));
  // Bins [5, 10) only: bin 5 alone; an empty or reversed range detects nothing.
  EXPECT_EQ(Bins(row, c, 5, 10), (std::vector<std::int32_t>{5}));
  EXPECT_TRUE(Bins(row, c, 6, 6).empty());
  EXPECT_TRUE(Bins(row, c, 8, 2).empty());
}

}  // namespace
}  // namespace parmg
