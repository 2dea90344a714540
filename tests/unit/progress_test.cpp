// SPDX-License-Identifier: BSD-3-Clause
// The status line of `parmg map --jobs N` (apps/progress.hpp): every running scene, the run's
// count and its ETA, worked out by hand.
#include <gtest/gtest.h>

#include "progress.hpp"

namespace parmg::cli {
namespace {

TEST(Progress, TheStatusLineCountsTheRunAndEstimatesItsEnd) {
  ProgressState s;
  s.scenes = 10;
  EXPECT_EQ(StatusLine(s), "scenes 0/10 done");
  // Two running: 100 of 400 at 50 scans/s and 300 of 400 at 150: 200 scans/s together. Left: 300 +
  // 100 of theirs, and the 8 not started at the mean of the 2 seen (400): 3,600 in all, 18 s;
  // 400 scanned of about 4,000.
  s.running["scene-0001"] = {100, 400, 50.0};
  s.running["scene-0002"] = {300, 400, 150.0};
  EXPECT_EQ(StatusLine(s),
            "scenes 0/10 done, running: scene-0001 100/400 scene-0002 300/400, scans 400/~4000, 200 scans/s, "
            "ETA 18 s");
  // scene-0001 done (mapped, 400 scans), scene-0003 started at 10 of 200 at 100 scans/s: the mean
  // of the three seen is (400 + 400 + 200) / 3 = 333 (whole scans); 7 not started: 2,331, plus
  // 100 + 190 left of the running ones: 2,621 at 250 scans/s, 10 s; 400 + 300 + 10 = 710 scanned.
  s.done = 1, s.done_scans = 400, s.mapped_done = 1;
  s.running.erase("scene-0001");
  s.running["scene-0003"] = {10, 200, 100.0};
  EXPECT_EQ(StatusLine(s),
            "scenes 1/10 done, running: scene-0002 300/400 scene-0003 10/200, scans 710/~3331, 250 scans/s, "
            "ETA 10 s");
  // No rate yet: no ETA.
  ProgressState first;
  first.scenes = 3;
  first.running["a"] = {0, 100, 0.0};
  EXPECT_EQ(StatusLine(first), "scenes 0/3 done, running: a 0/100, scans 0/~300, 0 scans/s, ETA -");
}

}  // namespace
}  // namespace parmg::cli
