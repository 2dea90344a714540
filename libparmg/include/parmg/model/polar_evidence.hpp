// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace parmg {

/// The azimuth-range raster of one scan, in the sensor frame (x forward, y left, azimuth
/// counter-clockwise from x). Bin k covers [azimuth_min_rad + k·step, azimuth_min_rad + (k+1)·step).
struct PolarGrid {
  float azimuth_min_rad = 0.0F;
  float azimuth_step_rad = 0.0F;
  std::uint32_t azimuth_bins = 0;
  float range_step_m = 0.0F;     ///< Range bin width of the free-evidence tables.
  std::uint32_t range_bins = 0;  ///< The tables cover [0, range_bins · range_step_m).

  [[nodiscard]] float azimuth_max_rad() const {
    return azimuth_min_rad + azimuth_step_rad * static_cast<float>(azimuth_bins);
  }
  [[nodiscard]] float max_range_m() const { return range_step_m * static_cast<float>(range_bins); }
};

/// A raster symmetric about boresight: ceil(2·half_fov / azimuth_step) bins of azimuth_step centred
/// on 0, and ceil(max_range / range_step) range bins (what most models' Grid() returns).
inline PolarGrid SymmetricPolarGrid(double half_fov_rad, double azimuth_step_rad, double max_range_m,
                                    double range_step_m) {
  PolarGrid g;
  g.azimuth_bins = static_cast<std::uint32_t>(std::ceil(2.0 * half_fov_rad / azimuth_step_rad));
  g.azimuth_step_rad = static_cast<float>(azimuth_step_rad);
  g.azimuth_min_rad = static_cast<float>(-0.5 * g.azimuth_bins * azimuth_step_rad);
  g.range_step_m = static_cast<float>(range_step_m);
  g.range_bins = static_cast<std::uint32_t>(std::ceil(max_range_m / range_step_m));
  return g;
}

/// The occupied evidence of one detection: a small azimuth-range raster of log-odds around it.
/// Bin (i, j) is centred at range0_m + (i + 0.5)·range_step_m, azimuth0_rad + (j + 0.5)·azimuth_step_rad;
/// values outside the patch are 0 (no evidence). The map cell that holds the detection itself
/// is sampled at (peak_range_m, peak_azimuth_rad), so a footprint narrower than a cell is never lost.
struct OccupiedPatch {
  float range0_m = 0.0F;
  float azimuth0_rad = 0.0F;
  float range_step_m = 0.0F;
  float azimuth_step_rad = 0.0F;
  std::uint32_t range_bins = 0;
  std::uint32_t azimuth_bins = 0;
  float peak_range_m = 0.0F;
  float peak_azimuth_rad = 0.0F;
  bool dynamic = false;           ///< true: goes to the dynamic (forgetting) layer.
  std::size_t values_offset = 0;  ///< First value in PolarEvidence::patch_values, range-major.
};

/// What a sensor model says about one scan: the "pseudo-analog azimuth-range scan" of the thesis,
/// in a form the core can rasterise without re-evaluating the model per map cell.
///
/// Free evidence: at azimuth bin k and range r, a cell gets `free_los_log_odds[bin(r)]` if
/// r <= los_reach_m[k] (line of sight), else `free_nlos_log_odds[bin(r)]` if r <= free_reach_m[k]
/// (seen past a nearer target), else nothing. Occupied patches override free evidence in the
/// cells they cover (occupied evidence wins within one scan); overlapping patches take the maximum.
struct PolarEvidence {
  PolarGrid grid;
  std::vector<float> los_reach_m;         ///< Per azimuth bin.
  std::vector<float> free_reach_m;        ///< Per azimuth bin, >= los_reach_m.
  std::vector<float> free_los_log_odds;   ///< Per range bin, usually < 0.
  std::vector<float> free_nlos_log_odds;  ///< Per range bin, usually in [free_los, 0].
  std::vector<OccupiedPatch> patches;
  std::vector<float> patch_values;

  /// Sizes the per-bin arrays for 'g' and forgets the patches, keeping capacity (no allocation
  /// once warmed up).
  void Reset(const PolarGrid& g) {
    grid = g;
    los_reach_m.assign(g.azimuth_bins, 0.0F);
    free_reach_m.assign(g.azimuth_bins, 0.0F);
    free_los_log_odds.assign(g.range_bins, 0.0F);
    free_nlos_log_odds.assign(g.range_bins, 0.0F);
    patches.clear();
    patch_values.clear();
  }
};

}  // namespace parmg
