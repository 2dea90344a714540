// SPDX-License-Identifier: BSD-3-Clause
// The power row as evidence: the "pseudo-analog azimuth-range" scan PARMG is named after, for a
// radar that ships its power along range (a Navtech's polar image), with no detection step.
//
// The spinning-radar reader's `power` detector hands over every bin of an azimuth whose power
// reaches `spinning_radar.threshold`, each as a detection whose rcs_dbsm carries that power
// (counts · 40 / 255 − 10, the reader's encoding; parmg/pipeline/scene_input.cpp). This model then
// turns each bin's power straight into occupied evidence, by a ramp in log-odds:
//   L(P) = logit(p_max) · clamp((P − power_floor) / (power_full − power_floor), 0, 1),
// over the bin's own cell of the radar's raster (range_width_m × azimuth_width_deg), and gives
// free evidence logit(p_free) along each azimuth up to the first bin of at least power_surface
// (line of sight: what the wave met first hides what lies behind it), or, in an azimuth with no
// such bin, up to its farthest bin (the wave went at least that far; past it nothing is known, and
// an azimuth with no bin at all says nothing, as the SDK's contract asks). A weak bin is weak
// evidence and a strong one strong: nothing is thrown away by a threshold but the floor.
// Built as a plugin against the public headers only, as a vendor's model would be.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "parmg/model/model_helpers.hpp"
#include "parmg/model/sensor_model.hpp"

namespace parmg::plugins {

using ism::Logit;
using ism::Radians;

/// Defaults: a Navtech CTS350-X seen through the reader's 22.5° sectors, the values of
/// config/navtech_power.yaml (docs/spinning-radar.md, "The power row as evidence", where they were
/// chosen and measured).
struct PowerRowParams {
  double half_fov_deg = 11.25;  ///< one sector
  double max_range_m = 100.0;
  double azimuth_width_deg = 0.9;  ///< what one azimuth covers: the 400-azimuth step
  double range_width_m = 0.25;     ///< what one bin covers along range (motion blur within a sweep included)
  double power_floor = 60.0;       ///< counts: no evidence at or below
  double power_full = 180.0;       ///< counts: p_max at or above
  double power_surface = 110.0;    ///< counts: the first bin this strong ends the free area
  double p_max = 0.8;
  double p_free = 0.45;
  double azimuth_step_deg = 0.45;  ///< of the free-area raster
  double range_step_m = 0.1;
  /// An azimuth with bins but none of power_surface: free to its farthest bin ("farthest_bin"), or
  /// to max_range_m ("max_range": every bin of a power radar is a measurement, so weak bins all
  /// the way out are taken as nothing there).
  bool open_to_max_range = false;
};

// The reader's power in counts from a detection's rcs_dbsm (the inverse of counts · 40 / 255 − 10),
// rounded: the image's counts are whole numbers, and a float's last bit must not move a bin across
// power_surface.
double PowerCounts(const RadarDetection& d) {
  return std::round((static_cast<double>(d.rcs_dbsm) + 10.0) * 255.0 / 40.0);
}

class PowerRowModel final : public SensorModel {
 public:
  explicit PowerRowModel(const ModelParams& params) : p_(Read(params)) {
    grid_ = SymmetricPolarGrid(Radians(p_.half_fov_deg), Radians(p_.azimuth_step_deg), p_.max_range_m, p_.range_step_m);
    free_log_odds_ = static_cast<float>(Logit(p_.p_free));
    max_log_odds_ = Logit(p_.p_max);
  }

  [[nodiscard]] PolarGrid Grid() const override { return grid_; }

  void Evaluate(const RadarScan& scan, const std::vector<std::uint8_t>& dynamic, PolarEvidence& out) const override {
    // 1. Free evidence along line of sight, the same at every range.
    std::fill(out.free_los_log_odds.begin(), out.free_los_log_odds.end(), free_log_odds_);
    std::fill(out.free_nlos_log_odds.begin(), out.free_nlos_log_odds.end(), 0.0F);
    thread_local std::vector<float> first_surface, farthest;
    first_surface.assign(grid_.azimuth_bins, -1.0F);
    farthest.assign(grid_.azimuth_bins, 0.0F);
    const double half_width = Radians(p_.azimuth_width_deg) / 2.0;
    for (std::size_t i = 0; i < scan.detections.size(); ++i) {
      const RadarDetection& d = scan.detections[i];
      const auto [r, a] = ism::ToPolar(d);
      if (r <= 0.0 || r > p_.max_range_m || std::abs(a) > Radians(p_.half_fov_deg)) continue;
      // 2. The bin's own occupied evidence, by its power.
      const double power = PowerCounts(d);
      const double ramp = std::clamp((power - p_.power_floor) / (p_.power_full - p_.power_floor), 0.0, 1.0);
      if (ramp > 0.0) AddBin(r, a, static_cast<float>(ramp * max_log_odds_), ism::IsDynamic(dynamic, i), out);
      // 3. A surface ends the free area of the azimuths it covers, half a bin before it; any bin
      //    shows how far the wave went.
      const float reach = static_cast<float>(std::max(0.0, r - p_.range_width_m / 2.0));
      const bool surface = power >= p_.power_surface;
      ism::ForAzimuthBins(grid_, a - half_width, a + half_width, [&](std::uint32_t k) {
        farthest[k] = std::max(farthest[k], reach);
        if (!surface) return;
        float& s = first_surface[k];
        s = s < 0.0F ? reach : std::min(s, reach);
      });
    }
    // 4. No surface in an azimuth: free out to its farthest bin (or the raster's range).
    for (std::uint32_t k = 0; k < grid_.azimuth_bins; ++k) {
      const float open = p_.open_to_max_range && farthest[k] > 0.0F ? grid_.max_range_m() : farthest[k];
      const float reach = std::min(first_surface[k] < 0.0F ? open : first_surface[k], grid_.max_range_m());
      out.los_reach_m[k] = reach;
      out.free_reach_m[k] = reach;
    }
  }

 private:
  static PowerRowParams Read(const ModelParams& in) {
    PowerRowParams p;
    using P = PowerRowParams;
    ism::ReadNumbers(in, p,
                     {{"half_fov_deg", &P::half_fov_deg},
                      {"max_range_m", &P::max_range_m},
                      {"azimuth_width_deg", &P::azimuth_width_deg},
                      {"range_width_m", &P::range_width_m},
                      {"power_floor", &P::power_floor},
                      {"power_full", &P::power_full},
                      {"power_surface", &P::power_surface},
                      {"p_max", &P::p_max},
                      {"p_free", &P::p_free},
                      {"azimuth_step_deg", &P::azimuth_step_deg},
                      {"range_step_m", &P::range_step_m}});
    const std::string open = in.String("open_azimuth", "farthest_bin");
    if (open != "farthest_bin" && open != "max_range") in.Throw("open_azimuth", "must be farthest_bin or max_range");
    p.open_to_max_range = open == "max_range";
    in.CheckAllUsed();
    ism::RequirePositive(in, {{"half_fov_deg", p.half_fov_deg},
                              {"max_range_m", p.max_range_m},
                              {"azimuth_width_deg", p.azimuth_width_deg},
                              {"range_width_m", p.range_width_m},
                              {"azimuth_step_deg", p.azimuth_step_deg},
                              {"range_step_m", p.range_step_m}});
    ism::RequireHalfFov(in, "half_fov_deg", p.half_fov_deg);
    if (!(std::isfinite(p.power_floor) && p.power_floor >= 0.0 && p.power_floor < 255.0))
      in.Throw("power_floor", "must lie in [0, 255) counts");
    if (!(std::isfinite(p.power_full) && p.power_full > p.power_floor && p.power_full <= 255.0))
      in.Throw("power_full", "must lie in (power_floor, 255] counts");
    if (!(std::isfinite(p.power_surface) && p.power_surface >= 0.0 && p.power_surface <= 255.0))
      in.Throw("power_surface", "must lie in [0, 255] counts");
    ism::RequireHitProbability(in, "p_max", p.p_max);
    ism::RequireFreeProbability(in, "p_free", p.p_free);
    return p;
  }

  // One bin's cell of the radar's raster, centred on it, holding 'log_odds' throughout.
  void AddBin(double range_m, double azimuth_rad, float log_odds, bool dyn, PolarEvidence& out) const {
    OccupiedPatch patch;
    patch.range0_m = static_cast<float>(std::max(0.0, range_m - p_.range_width_m / 2.0));
    patch.azimuth0_rad = static_cast<float>(azimuth_rad - Radians(p_.azimuth_width_deg) / 2.0);
    patch.range_step_m = static_cast<float>(p_.range_width_m);
    patch.azimuth_step_rad = static_cast<float>(Radians(p_.azimuth_width_deg));
    patch.range_bins = 1;
    patch.azimuth_bins = 1;
    patch.peak_range_m = static_cast<float>(range_m);
    patch.peak_azimuth_rad = static_cast<float>(azimuth_rad);
    patch.dynamic = dyn;
    patch.values_offset = out.patch_values.size();
    out.patch_values.push_back(log_odds);
    out.patches.push_back(patch);
  }

  PowerRowParams p_;
  PolarGrid grid_;
  float free_log_odds_ = 0.0F;
  double max_log_odds_ = 0.0;
};

}  // namespace parmg::plugins

PARMG_DEFINE_SENSOR_MODEL_PLUGIN("power_row",
                                 "A spinning radar's power row as evidence (no detection step): each bin's power "
                                 "ramped to occupied log-odds, free along line of sight to the first strong bin",
                                 parmg::plugins::PowerRowModel)
