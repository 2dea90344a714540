// SPDX-License-Identifier: BSD-3-Clause
// Where a run's time goes: a steady clock whose laps add to the stage that just ended.
#pragma once

#include <chrono>

namespace parmg::pipeline {

/// Adds the time since the last lap (or since construction) to a stage's total, in seconds.
class StageClock {
 public:
  void Lap(double& stage_s) {
    const Clock::time_point now = Clock::now();
    stage_s += std::chrono::duration<double>(now - last_).count();
    last_ = now;
  }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point last_ = Clock::now();
};

}  // namespace parmg::pipeline
