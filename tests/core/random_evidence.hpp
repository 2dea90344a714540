// SPDX-License-Identifier: BSD-3-Clause
// Random polar evidence for the core tests: free reaches in runs, free log-odds that differ in every
// range bin, and occupied patches (some dynamic) around random detections.
#pragma once

#include <algorithm>
#include <cstdint>
#include <random>

#include "parmg/core/polar_rasterizer.hpp"

namespace parmg {

// A 114.6° field of view in 0.01 rad bins out to 40 m, like a corner radar at a coarse step.
inline PolarGrid TestGrid() {
  PolarGrid g;
  g.azimuth_min_rad = -1.0F;
  g.azimuth_step_rad = 0.01F;
  g.azimuth_bins = 200;
  g.range_step_m = 0.1F;
  g.range_bins = 400;
  return g;
}

// Reaches in runs of equal bins (as a radar model gives them: beams, cones, gaps with none),
// and free log-odds that differ in every range bin, so a wrong bin shows.
// Past line of sight: its own table, nothing (LiDAR-style), or the line-of-sight table (the
// thesis's penetration 1, where the line-of-sight reach changes nothing).
enum class PastSight { kOwnTable, kNothing, kSameTable };

inline PolarEvidence RandomEvidence(std::uint32_t seed, PastSight past) {
  std::mt19937 rng(seed);
  PolarEvidence e;
  e.Reset(TestGrid());
  std::uniform_int_distribution<std::uint32_t> length(1, 25);
  std::uniform_real_distribution<float> reach(0.0F, 39.0F);
  std::uniform_real_distribution<float> share(0.0F, 1.0F);
  for (std::uint32_t k = 0; k < e.grid.azimuth_bins;) {
    const std::uint32_t end = std::min(e.grid.azimuth_bins, k + length(rng));
    const float free = share(rng) < 0.15F ? 0.0F : reach(rng);
    const float los = share(rng) < 0.3F ? free : free * share(rng);
    for (; k < end; ++k) e.free_reach_m[k] = free, e.los_reach_m[k] = los;
  }
  for (std::uint32_t i = 0; i < e.grid.range_bins; ++i) {
    e.free_los_log_odds[i] = -0.4F - 0.001F * static_cast<float>(i);
    e.free_nlos_log_odds[i] = past == PastSight::kOwnTable  ? -0.1F - 0.0005F * static_cast<float>(i)
                              : past == PastSight::kNothing ? 0.0F
                                                            : e.free_los_log_odds[i];
  }
  return e;
}

// Occupied patches of a few bins around random detections, some of them dynamic.
inline void AddRandomPatches(PolarEvidence& e, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> range(1.0F, 38.0F), azimuth(-0.95F, 0.9F), value(0.05F, 2.0F);
  for (int k = 0; k < 40; ++k) {
    OccupiedPatch p;
    p.range_bins = 9;
    p.azimuth_bins = 7;
    p.range_step_m = 0.07F;
    p.azimuth_step_rad = 0.004F;
    p.peak_range_m = range(rng);
    p.peak_azimuth_rad = azimuth(rng);
    p.range0_m = p.peak_range_m - 4.5F * p.range_step_m;
    p.azimuth0_rad = p.peak_azimuth_rad - 3.5F * p.azimuth_step_rad;
    p.dynamic = k % 3 == 0;
    p.values_offset = e.patch_values.size();
    for (std::uint32_t i = 0; i < p.range_bins * p.azimuth_bins; ++i) {
      e.patch_values.push_back(i % 5 == 0 ? 0.0F : value(rng));  // some bins without evidence
    }
    e.patches.push_back(p);
  }
}

}  // namespace parmg
