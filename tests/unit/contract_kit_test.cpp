// SPDX-License-Identifier: BSD-3-Clause
// The SDK's contract test kit: both in-tree plugins pass it, and models that break each rule fail
// it with that rule named.
#include "parmg/model/contract_kit.hpp"

#include <atomic>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "parmg/model/plugin_loader.hpp"

namespace parmg {
namespace {

TEST(ContractKit, TheInTreePluginsPass) {
  for (const char* name : {"radar_ism", "umrr_ism", "power_row"}) {
    const auto model = CreateModel(LoadPluginByName(name), ModelParams{});
    const contract::Report report = contract::CheckSensorModel(*model);
    EXPECT_TRUE(report.passed) << name << ": " << report.Text();
    EXPECT_GT(report.scans, 200U);
    EXPECT_GT(report.mean_us_per_scan, 0.0);
    std::cout << name << ": " << report.Text() << "\n";
  }
  ModelParams los;
  los.SetString("empty_area", "line_of_sight");
  const auto model = CreateModel(LoadPluginByName("radar_ism"), los);
  EXPECT_TRUE(contract::CheckSensorModel(*model).passed);
}

// A well-behaved toy model: one bin-wide beam and a 1 × 1 patch per detection in its ±30° view.
class Toy : public SensorModel {
 public:
  PolarGrid Grid() const override {
    PolarGrid g;
    g.azimuth_min_rad = static_cast<float>(-M_PI / 6);
    g.azimuth_step_rad = static_cast<float>(M_PI / 180);
    g.azimuth_bins = 60;
    g.range_step_m = 0.5F;
    g.range_bins = 100;
    return g;
  }
  void Evaluate(const RadarScan& scan, const std::vector<std::uint8_t>&, PolarEvidence& out) const override {
    std::fill(out.free_los_log_odds.begin(), out.free_los_log_odds.end(), -0.4F);
    for (const RadarDetection& d : scan.detections) {
      const float r = std::hypot(d.x_m, d.y_m), a = std::atan2(d.y_m, d.x_m);
      if (!Inside(r, a)) continue;
      const auto k = static_cast<std::size_t>(
          std::clamp((a - Grid().azimuth_min_rad) / Grid().azimuth_step_rad, 0.0F, Grid().azimuth_bins - 1.0F));
      out.los_reach_m[k] = out.free_reach_m[k] = std::min(50.0F, std::max(out.free_reach_m[k], r * 0.9F));
      OccupiedPatch p;
      p.range0_m = r - 0.25F;
      p.azimuth0_rad = a - 0.01F;
      p.range_step_m = 0.5F;
      p.azimuth_step_rad = 0.02F;
      p.range_bins = p.azimuth_bins = 1;
      p.peak_range_m = r;
      p.peak_azimuth_rad = a;
      p.values_offset = out.patch_values.size();
      out.patch_values.push_back(Value());
      out.patches.push_back(p);
    }
  }

 protected:
  virtual bool Inside(float r, float a) const { return r < 50.0F && std::abs(a) < M_PI / 6; }
  virtual float Value() const { return 1.0F; }
};

bool Fails(const SensorModel& m, const std::string& rule) {
  const contract::Report r = contract::CheckSensorModel(m);
  if (r.passed) return false;
  for (const std::string& f : r.failures)
    if (f.rfind(rule + ":", 0) == 0) return true;
  ADD_FAILURE() << "failed, but not for '" << rule << "': " << r.Text();
  return false;
}

TEST(ContractKit, EachBrokenRuleIsNamed) {
  EXPECT_TRUE(contract::CheckSensorModel(Toy{}).passed) << contract::CheckSensorModel(Toy{}).Text();
  struct Nan : Toy {
    float Value() const override { return std::numeric_limits<float>::quiet_NaN(); }
  };
  EXPECT_TRUE(Fails(Nan{}, "finite"));
  struct Everywhere : Toy {  // evidence for detections it cannot see
    bool Inside(float, float) const override { return true; }
  };
  EXPECT_TRUE(Fails(Everywhere{}, "field of view"));
  struct Stateful : Toy {  // remembers how many scans it saw
    float Value() const override { return 1.0F + 0.001F * static_cast<float>(++calls_ % 7); }
    mutable std::atomic<int> calls_{0};
  };
  EXPECT_TRUE(Fails(Stateful{}, "deterministic"));
  struct PositiveFree : Toy {
    void Evaluate(const RadarScan& s, const std::vector<std::uint8_t>& d, PolarEvidence& out) const override {
      Toy::Evaluate(s, d, out);
      out.free_los_log_odds[3] = 0.5F;
    }
  };
  EXPECT_TRUE(Fails(PositiveFree{}, "free evidence"));
  struct Resizes : Toy {
    void Evaluate(const RadarScan& s, const std::vector<std::uint8_t>& d, PolarEvidence& out) const override {
      Toy::Evaluate(s, d, out);
      out.los_reach_m.push_back(0.0F);
    }
  };
  EXPECT_TRUE(Fails(Resizes{}, "sizes"));
  struct Throws : Toy {
    void Evaluate(const RadarScan&, const std::vector<std::uint8_t>&, PolarEvidence&) const override {
      throw std::runtime_error("boom");
    }
  };
  EXPECT_TRUE(Fails(Throws{}, "throws"));
  struct WideView : Toy {
    PolarGrid Grid() const override {
      PolarGrid g = Toy::Grid();
      g.azimuth_min_rad = -2.0F;
      g.azimuth_bins = 229;
      return g;
    }
  };
  EXPECT_TRUE(Fails(WideView{}, "grid"));
}

}  // namespace
}  // namespace parmg
