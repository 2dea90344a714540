// SPDX-License-Identifier: BSD-3-Clause
// plugins/power_row, loaded through the ABI like any vendor's model: a spinning radar's power row
// as evidence. Powers are given in the reader's counts and encoded as it encodes them
// (rcs_dbsm = counts · 40 / 255 − 10); the expected log-odds are worked out by hand below.
#include <cmath>

#include <gtest/gtest.h>

#include "parmg/core/error.hpp"
#include "parmg/model/plugin_loader.hpp"

namespace parmg {
namespace {

RadarDetection Bin(double r, double az_deg, double counts) {
  RadarDetection d;
  d.x_m = static_cast<float>(r * std::cos(az_deg * M_PI / 180));
  d.y_m = static_cast<float>(r * std::sin(az_deg * M_PI / 180));
  d.rcs_dbsm = static_cast<float>(counts) / 255.0F * 40.0F - 10.0F;  // the reader's encoding
  return d;
}

PolarEvidence Evaluate1(const SensorModel& m, const std::vector<RadarDetection>& bins) {
  RadarScan scan;
  scan.detections = bins;
  PolarEvidence out;
  out.Reset(m.Grid());
  m.Evaluate(scan, std::vector<std::uint8_t>(bins.size(), 0), out);
  return out;
}

std::uint32_t AzimuthBin(const PolarGrid& g, double az_deg) {
  return static_cast<std::uint32_t>(std::floor((az_deg * M_PI / 180 - g.azimuth_min_rad) / g.azimuth_step_rad));
}

TEST(PowerRow, EachBinsPowerRampedToItsOwnEvidence) {
  const auto model = CreateModel(LoadPluginByName("power_row"), ModelParams("params"));
  // Defaults (config/navtech_power.yaml's): floor 60, full 180 counts, p_max 0.8 (logit
  // 1.386294), bins 0.25 m x 0.9 deg.
  const double full = std::log(0.8 / 0.2);
  // 60 counts: nothing (at the floor); 120: half way ((120 - 60) / 120), 0.693147; 180 and 200:
  // the full 1.386294.
  const PolarEvidence e = Evaluate1(*model, {Bin(10, 0, 60), Bin(20, 0, 120), Bin(30, 5, 180), Bin(40, -5, 200)});
  ASSERT_EQ(e.patches.size(), 3U);
  const double expected[] = {0.5 * full, full, full};
  const double ranges[] = {20, 30, 40}, azimuths_deg[] = {0, 5, -5};
  for (std::size_t i = 0; i < 3; ++i) {
    const OccupiedPatch& p = e.patches[i];
    EXPECT_EQ(p.range_bins * p.azimuth_bins, 1U) << i;
    EXPECT_NEAR(e.patch_values[p.values_offset], expected[i], 1e-5) << i;
    EXPECT_NEAR(p.peak_range_m, ranges[i], 1e-4) << i;
    EXPECT_NEAR(p.range0_m, ranges[i] - 0.125, 1e-4) << i;
    EXPECT_NEAR(p.range_step_m, 0.25, 1e-6) << i;
    EXPECT_NEAR(p.azimuth0_rad, (azimuths_deg[i] - 0.45) * M_PI / 180, 1e-5) << i;
    EXPECT_NEAR(p.azimuth_step_rad, 0.9 * M_PI / 180, 1e-6) << i;
    EXPECT_FALSE(p.dynamic);
  }
}

TEST(PowerRow, FreeAlongLineOfSightToTheFirstStrongBin) {
  const auto model = CreateModel(LoadPluginByName("power_row"), ModelParams("params"));
  const PolarGrid g = model->Grid();
  EXPECT_NEAR(g.azimuth_max_rad(), 11.25 * M_PI / 180, g.azimuth_step_rad);
  // At 0 deg: a 90-count bin at 10 m (under power_surface 110: evidence, but the wave goes on),
  // then 115 counts at 25 m (a surface) and 200 at 35 m. At -5 deg: 80 counts at 12 and 30 m, no
  // surface. At 5 deg: nothing at all.
  const PolarEvidence e =
      Evaluate1(*model, {Bin(10, 0, 90), Bin(35, 0, 200), Bin(25, 0, 115), Bin(12, -5, 80), Bin(30, -5, 80)});
  const std::uint32_t k0 = AzimuthBin(g, 0.0), k5 = AzimuthBin(g, 5.0), km5 = AzimuthBin(g, -5.0);
  EXPECT_NEAR(e.los_reach_m[k0], 25 - 0.125, 1e-4);  // half a bin before the first surface
  EXPECT_EQ(e.free_reach_m[k0], e.los_reach_m[k0]);
  EXPECT_NEAR(e.los_reach_m[km5], 30 - 0.125, 1e-4);  // no surface: free to its farthest bin
  EXPECT_EQ(e.los_reach_m[k5], 0.0F);                 // no bin: nothing known
  EXPECT_EQ(e.free_reach_m[k5], 0.0F);
  // The surface covers its 0.9 deg: the free-area bins within ±0.45 deg of it stop too.
  EXPECT_NEAR(e.los_reach_m[AzimuthBin(g, 0.3)], 25 - 0.125, 1e-4);
  EXPECT_NEAR(e.los_reach_m[AzimuthBin(g, 1.0)], 0.0, 1e-6);
  // open_azimuth: max_range: the azimuth with bins but no surface is free to the raster's end;
  // the one without any bin still says nothing, and a surface still ends the free area.
  ModelParams open("params");
  open.SetString("open_azimuth", "max_range");
  const PolarEvidence o = Evaluate1(*CreateModel(LoadPluginByName("power_row"), open),
                                    {Bin(10, 0, 90), Bin(25, 0, 115), Bin(12, -5, 80), Bin(30, -5, 80)});
  EXPECT_NEAR(o.los_reach_m[k0], 25 - 0.125, 1e-4);
  EXPECT_NEAR(o.los_reach_m[km5], g.max_range_m(), 1e-3);
  EXPECT_EQ(o.los_reach_m[k5], 0.0F);
  // Free log-odds logit(0.45) at every range, nothing past line of sight.
  for (const float l : e.free_los_log_odds) EXPECT_NEAR(l, std::log(0.45 / 0.55), 1e-6);
  for (const float l : e.free_nlos_log_odds) EXPECT_EQ(l, 0.0F);
}

TEST(PowerRow, BadParamsNameTheKey) {
  const LoadedPlugin& plugin = LoadPluginByName("power_row");
  auto with = [](const char* key, double v) {
    ModelParams p("params");
    p.SetNumbers(key, {v});
    return p;
  };
  for (const auto& [key, value, needle] : std::vector<std::tuple<const char*, double, const char*>>{
           {"power_full", 50.0, "power_full: must lie in (power_floor, 255] counts"},
           {"power_floor", -1.0, "power_floor: must lie in [0, 255) counts"},
           {"p_max", 0.4, "p_max"},
           {"range_width_m", 0.0, "range_width_m"},
           {"half_fov_deg", 95.0, "half_fov_deg"}}) {
    try {
      (void)CreateModel(plugin, with(key, value));
      ADD_FAILURE() << key << " accepted";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << key << ": " << e.what();
    }
  }
  ModelParams open("params");
  open.SetString("open_azimuth", "everywhere");
  try {
    (void)CreateModel(plugin, open);
    ADD_FAILURE() << "open_azimuth: everywhere accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("open_azimuth: must be farthest_bin or max_range"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace parmg
