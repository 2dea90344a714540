// SPDX-License-Identifier: BSD-3-Clause
// The second in-tree model (plugins/umrr_ism), loaded through the ABI like any vendor's.
#include <cmath>

#include <gtest/gtest.h>

#include "parmg/core/error.hpp"
#include "parmg/model/plugin_loader.hpp"

namespace parmg {
namespace {

RadarDetection At(double r, double az_deg, double z = 0.0, double rcs_m2 = 1.0) {
  RadarDetection d;
  d.x_m = static_cast<float>(r * std::cos(az_deg * M_PI / 180));
  d.y_m = static_cast<float>(r * std::sin(az_deg * M_PI / 180));
  d.z_m = static_cast<float>(z);
  d.rcs_dbsm = static_cast<float>(10 * std::log10(rcs_m2));
  return d;
}

PolarEvidence Evaluate1(const SensorModel& m, const std::vector<RadarDetection>& detections) {
  RadarScan scan;
  scan.detections = detections;
  PolarEvidence out;
  out.Reset(m.Grid());
  m.Evaluate(scan, std::vector<std::uint8_t>(detections.size(), 0), out);
  return out;
}

float Peak(const PolarEvidence& e, std::size_t i) {
  const OccupiedPatch& p = e.patches[i];
  float best = 0;
  for (std::size_t k = 0; k < static_cast<std::size_t>(p.range_bins) * p.azimuth_bins; ++k)
    best = std::max(best, e.patch_values[p.values_offset + k]);
  return best;
}

TEST(UmrrIsm, ItsOwnAccuracyElevationGateAndLinearRcsWeight) {
  const LoadedPlugin& plugin = LoadPluginByName("umrr_ism");
  EXPECT_EQ(std::string(plugin.entry->name), "umrr_ism");
  const auto model = CreateModel(plugin, ModelParams("params"));
  const PolarGrid g = model->Grid();
  EXPECT_NEAR(g.azimuth_max_rad(), 50 * M_PI / 180, g.azimuth_step_rad);
  EXPECT_NEAR(g.max_range_m(), 55.0, g.range_step_m);
  // Outside the ±50° view, beyond 55 m, and an overhead sign (z 4 m > 2.5 m): no evidence at all.
  const PolarEvidence none = Evaluate1(*model, {At(20, 55), At(60, 0), At(20, 0, 4.0)});
  EXPECT_TRUE(none.patches.empty());
  for (const float r : none.free_reach_m) EXPECT_EQ(r, 0.0F);
  // σ_r = max(0.15 m, 0.5 % r): equal at 5 and 20 m, 0.25 m at 50 m; the patch spans 2·k·σ_r (k = 2).
  const PolarEvidence e = Evaluate1(*model, {At(5, 0), At(20, 20), At(50, -20)});
  ASSERT_EQ(e.patches.size(), 3U);
  auto span = [&](std::size_t i) { return e.patches[i].range_step_m * static_cast<float>(e.patches[i].range_bins); };
  EXPECT_NEAR(span(0), 4 * 0.15, 1e-5);
  EXPECT_NEAR(span(1), 4 * 0.15, 1e-5);
  EXPECT_NEAR(span(2), 4 * 0.25, 1e-5);
  // σ_θ = 0.5° / cos θ: the 20° patch is 1/cos 20° wider in azimuth than the boresight one.
  auto width = [&](std::size_t i) {
    return e.patches[i].azimuth_step_rad * static_cast<float>(e.patches[i].azimuth_bins);
  };
  EXPECT_NEAR(width(1) / width(0), 1.0 / std::cos(20 * M_PI / 180), 1e-4);
  // Line of sight only: free up to r - 2σ_r, nothing past a target, no penetration.
  for (std::size_t k = 0; k < e.free_reach_m.size(); ++k) EXPECT_EQ(e.free_reach_m[k], e.los_reach_m[k]);
  for (const float v : e.free_nlos_log_odds) EXPECT_EQ(v, 0.0F);
  const auto bin = static_cast<std::size_t>((0.0F - g.azimuth_min_rad) / g.azimuth_step_rad);
  EXPECT_NEAR(e.los_reach_m[bin], 5 - 2 * 0.15, 1e-5);
  EXPECT_NEAR(e.free_los_log_odds[10], std::log(0.4 / 0.6), 1e-6);
  // RCS on the linear scale: 1 m² (the reference) gives p_hit 0.75 at the peak, 0.01 m² the
  // floor weight 0.3 (p = 0.575), 0.25 m² sqrt(0.25) = 0.5 (p = 0.625).
  const PolarEvidence w = Evaluate1(*model, {At(10, -10, 0, 1.0), At(10, 0, 0, 0.01), At(10, 10, 0, 0.25)});
  auto logit = [](double p) { return static_cast<float>(std::log(p / (1 - p))); };
  // (13 bins per axis put a bin centre on the detection.)
  EXPECT_NEAR(Peak(w, 0), logit(0.75), 1e-5);
  EXPECT_NEAR(Peak(w, 1), logit(0.5 + 0.25 * 0.3), 1e-5);
  EXPECT_NEAR(Peak(w, 2), logit(0.5 + 0.25 * 0.5), 1e-5);
}

TEST(UmrrIsm, BadParamsNameTheKey) {
  const LoadedPlugin& plugin = LoadPluginByName("umrr_ism");
  for (const auto& [key, value, phrase] : std::vector<std::tuple<std::string, double, std::string>>{
           {"p_free", 0.7, "params.p_free: must lie in (0, 0.5)"},
           {"half_fov_deg", 95, "params.half_fov_deg: must be below 89"},
           {"sigma_range_m", -1, "params.sigma_range_m: must be a positive number"},
           {"min_z_m", 5, "params.max_z_m: must be above min_z_m"},
           {"gain", 2, "params.gain: is not a parameter of this model"}}) {
    ModelParams p("params");
    p.SetNumbers(key, {value});
    try {
      CreateModel(plugin, p);
      ADD_FAILURE() << key;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("libparmg_umrr_ism.so: model 'umrr_ism'"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace parmg
