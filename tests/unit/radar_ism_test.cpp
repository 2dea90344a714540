// SPDX-License-Identifier: BSD-3-Clause
// The reference radar ISM through the plugin ABI and the core's rasteriser, on hand-computable
// cases: one target, and the thesis's figure 4.3 scene.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include <gtest/gtest.h>

#include "engine_support.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/model/model_helpers.hpp"

namespace parmg::test {
namespace {

namespace fs = std::filesystem;

constexpr double kSigmaR = 0.5;
constexpr double kSigmaADeg = 1.0;
constexpr double kRange = 20.0;

// One sensor "R" at the ego origin looking along +x; the ego at the world origin.
Mapper OneSensorMapper(std::shared_ptr<const SensorModel> model, double resolution_m = 0.05, double edge_m = 50.0) {
  return Mapper(TestConfig(resolution_m, edge_m), {SensorSetup{"R", Eigen::Isometry3d::Identity(), std::move(model)}});
}

float PeakLogOdds(double rcs_weight) {
  return static_cast<float>(Logit(0.5 + 0.2 * rcs_weight));
}

// Expected occupied log-odds at a radial offset of 'sigmas' (bins are 5σ/21 wide: allow ±0.15σ).
std::pair<float, float> RadialBounds(double sigmas) {
  const double lo = std::abs(sigmas) + 0.15, hi = std::max(0.0, std::abs(sigmas) - 0.15);
  return {static_cast<float>(Logit(0.5 + 0.2 * std::exp(-lo * lo / 2))),
          static_cast<float>(Logit(0.5 + 0.2 * std::exp(-hi * hi / 2)))};
}

// Every value of every patch against the model's formula in double: p = 0.5 + (p_hit - 0.5)·w·g,
// g the Gaussian at the bin centre in σ, log-odds clamped to [p_min, p_max], 0 beyond 2.5σ
// (Mahalanobis). The plugin computes the odds in double and their logarithm in float through a
// vectorised log: at the defaults and where most bins hit a clamp just below 1.
TEST(RadarIsm, EveryPatchValueIsTheFormulasLogOdds) {
  struct Case {
    double p_hit, p_max;
  };
  for (const Case c : {Case{0.7, 0.9991}, Case{0.99, 1.0 - 1e-12}}) {
    const auto model = RadarIsm({{"sigma_range_near_m", {kSigmaR}},
                                 {"sigma_azimuth_near_at_deg", {0.0}},
                                 {"sigma_azimuth_near_deg", {kSigmaADeg}},
                                 {"near_half_fov_deg", {80.0}},
                                 {"near_range_at_deg", {0.0}},
                                 {"near_range_m", {100.0}},
                                 {"far_half_fov_deg", {1.0}},
                                 {"p_hit", {c.p_hit}},
                                 {"p_max", {c.p_max}}});
    std::vector<RadarDetection> detections;
    for (int i = 0; i < 24; ++i) {  // RCS from -30 to 39 dBsm: weights from 0.5 to 1.5
      detections.push_back(Polar(5.0 + 3.0 * i, -0.6 + 0.05 * i, static_cast<float>(-30 + 3 * i)));
    }
    const RadarScan scan = Scan("R", 0, detections);
    PolarEvidence e;
    e.Reset(model->Grid());
    model->Evaluate(scan, std::vector<std::uint8_t>(detections.size(), 0), e);
    ASSERT_EQ(e.patches.size(), detections.size());
    double worst = 0.0;
    std::size_t zeros = 0, clamped = 0;
    for (std::size_t t = 0; t < e.patches.size(); ++t) {
      const OccupiedPatch& p = e.patches[t];
      ASSERT_EQ(p.range_bins, 21U);
      const double weight = 0.5 + 1.0 / (1.0 + std::exp(-static_cast<double>(detections[t].rcs_dbsm) / 5.0));
      for (std::uint32_t i = 0; i < p.range_bins; ++i) {
        for (std::uint32_t j = 0; j < p.azimuth_bins; ++j) {
          const double di = (i + 0.5) * 5.0 / 21.0 - 2.5, dj = (j + 0.5) * 5.0 / 21.0 - 2.5;  // in σ
          const double g = std::exp(-di * di / 2.0) * std::exp(-dj * dj / 2.0);
          const bool inside = g >= std::exp(-2.5 * 2.5 / 2.0) * (1.0 - 1e-9);
          const double q = 0.5 + (c.p_hit - 0.5) * weight * g;
          clamped += inside && q >= c.p_max ? 1 : 0;
          const double expected = inside ? Logit(std::clamp(q, 9e-4, c.p_max)) : 0.0;
          const float got = e.patch_values[p.values_offset + i * p.azimuth_bins + j];
          ASSERT_TRUE(std::isfinite(got)) << t << " " << i << " " << j;
          if (!inside) {
            ASSERT_EQ(got, 0.0F) << t << " " << i << " " << j;
            ++zeros;
            continue;
          }
          worst = std::max(worst, std::abs(static_cast<double>(got) - expected) / std::max(1.0, std::abs(expected)));
        }
      }
    }
    SCOPED_TRACE("p_hit " + std::to_string(c.p_hit));
    EXPECT_LT(worst, 1e-6);       // relative: the float rounding of the odds and of the logarithm
    EXPECT_EQ(zeros, 24U * 92U);  // per patch, the 92 bins of the 21 x 21 box beyond 2.5σ
    if (c.p_hit > 0.9) {
      EXPECT_GT(clamped, 24U);  // the clamp near 1 is reached and stays finite
    }
    std::printf("patch log-odds (p_hit %.2f): worst relative error %.2g over %zu values, %zu clamped\n", c.p_hit, worst,
                e.patches.size() * 441, clamped);
  }
}

TEST(RadarIsm, OneTargetPeakFootprintAndTruncation) {
  Mapper mapper = OneSensorMapper(SimpleIsm(kSigmaR, kSigmaADeg));
  mapper.Integrate(Scan("R", 0, {Polar(kRange, 0.0)}), Eigen::Isometry3d::Identity());

  // The detection's own cell holds the peak: p = 0.5 + (p_hit - 0.5)·w, w = 1 at rcs = rcs_0.
  EXPECT_NEAR(LogOddsAt(mapper, kRange, 0.0), PeakLogOdds(1.0), 1e-5);
  float peak = -1e9F;
  for (double x = kRange - 2.0; x < kRange + 2.0; x += 0.05) {
    for (double y = -1.5; y < 1.5; y += 0.05) peak = std::max(peak, LogOddsAt(mapper, x, y));
  }
  EXPECT_NEAR(peak, PeakLogOdds(1.0), 1e-5);

  // Along the range axis the Gaussian falls off as exp(-d²/2σ²); sample cell centres.
  for (const double sigmas : {1.0, 2.0, -1.0, -2.0}) {
    const double x = kRange + sigmas * kSigmaR;
    const double centre = (std::floor(x / 0.05) + 0.5) * 0.05;
    const auto [lo, hi] = RadialBounds((centre - kRange) / kSigmaR);
    const float value = LogOddsAt(mapper, x, 0.0);
    EXPECT_GE(value, lo - 1e-4F) << sigmas;
    EXPECT_LE(value, hi + 1e-4F) << sigmas;
  }
  // Truncation at 2.5σ: just inside is occupied, just outside behind is unknown, in front is free.
  EXPECT_GT(LogOddsAt(mapper, kRange + 2.35 * kSigmaR, 0.0), 0.0F);
  EXPECT_EQ(LogOddsAt(mapper, kRange + 2.65 * kSigmaR, 0.0), 0.0F);
  EXPECT_GT(LogOddsAt(mapper, kRange - 2.35 * kSigmaR, 0.0), 0.0F);
  EXPECT_LT(LogOddsAt(mapper, kRange - 2.7 * kSigmaR, 0.0), 0.0F);
  // Across: the azimuth cut at 2.5° (20 m · tan 2.5° = 0.873 m); outside it nothing at all.
  EXPECT_GT(LogOddsAt(mapper, kRange, 0.80), 0.0F);
  EXPECT_EQ(LogOddsAt(mapper, kRange, 0.95), 0.0F);
  EXPECT_EQ(LogOddsAt(mapper, kRange, -0.95), 0.0F);
  // Behind the target and outside the beam: unknown.
  EXPECT_EQ(LogOddsAt(mapper, kRange + 5.0, 0.0), 0.0F);
  EXPECT_EQ(LogOddsAt(mapper, 10.0, 3.0), 0.0F);
}

TEST(RadarIsm, RcsWeightAtBothEnds) {
  for (const auto& [rcs, weight] : {std::pair<float, double>{-200.0F, 0.5}, {200.0F, 1.5}, {0.0F, 1.0}}) {
    Mapper mapper = OneSensorMapper(SimpleIsm(kSigmaR, kSigmaADeg));
    mapper.Integrate(Scan("R", 0, {Polar(kRange, 0.0, rcs)}), Eigen::Isometry3d::Identity());
    EXPECT_NEAR(LogOddsAt(mapper, kRange, 0.0), PeakLogOdds(weight), 1e-5) << rcs;
  }
  // rcs_0 + rcs_scale: w = 0.5 + sigmoid(1).
  Mapper mapper = OneSensorMapper(SimpleIsm(kSigmaR, kSigmaADeg));
  mapper.Integrate(Scan("R", 0, {Polar(kRange, 0.0, 5.0F)}), Eigen::Isometry3d::Identity());
  EXPECT_NEAR(LogOddsAt(mapper, kRange, 0.0), PeakLogOdds(0.5 + 1.0 / (1.0 + std::exp(-1.0))), 1e-5);
}

TEST(RadarIsm, FreeBeamInFrontFollowsTheRangeLaw) {
  Mapper mapper = OneSensorMapper(SimpleIsm(kSigmaR, kSigmaADeg));
  mapper.Integrate(Scan("R", 0, {Polar(kRange, 0.0)}), Eigen::Isometry3d::Identity());
  // p_free(r) = 0.5 - 0.15 exp(-r / 25); the free table has 5 cm bins.
  for (const double x : {2.0, 10.0, 18.0}) {
    const double r = (std::floor(x / 0.05) + 0.5) * 0.05;
    const double expected = Logit(0.5 - 0.15 * std::exp(-r / 25.0));
    EXPECT_NEAR(LogOddsAt(mapper, x, 0.0), expected, 0.003) << x;
  }
}

// Thesis figure 4.3: targets at (r, θ) = (4, π/3), (9, π/3.4), (9, π/6).

TEST(RadarIsmFigure43, PenetrationFreesBehindTheNearTargetAndKeepsItOccupied) {
  const std::vector<RadarDetection> scene = {Polar(4, M_PI / 3), Polar(9, M_PI / 3.4), Polar(9, M_PI / 6)};
  // The sensor sits off the cell grid so that no target lies on a cell edge (4·cos(π/3) = 2).
  const Eigen::Isometry3d ego = Pose2D(0.013, 0.021, 0.0);
  auto at = [](const Mapper& m, double r, double a) {
    return LogOddsAt(m, 0.013 + r * std::cos(a), 0.021 + r * std::sin(a));
  };
  Mapper radar = OneSensorMapper(SimpleIsm(0.1, 0.5, 1.0));
  Mapper lidar_like = OneSensorMapper(SimpleIsm(0.1, 0.5, 0.0));
  radar.Integrate(Scan("R", 0, scene), ego);
  lidar_like.Integrate(Scan("R", 0, scene), ego);

  // The cone between the two r = 9 targets is free, in line of sight, in both models.
  const double mid_far = (M_PI / 6 + M_PI / 3.4) / 2;
  for (const double r : {3.0, 6.0, 8.5}) {
    EXPECT_LT(at(radar, r, mid_far), 0.0F) << r;
    EXPECT_FLOAT_EQ(at(radar, r, mid_far), at(lidar_like, r, mid_far)) << r;
  }
  // Behind the near target, up to r ≈ 9: free with penetration, unknown without.
  const double behind = M_PI / 3 - 0.01;  // inside its beam and inside the cone to (9, π/3.4)
  const double between = (M_PI / 3.4 + M_PI / 3) / 2;
  for (const double r : {5.0, 6.5, 8.5}) {
    EXPECT_LT(at(radar, r, behind), 0.0F) << r;
    EXPECT_EQ(at(lidar_like, r, behind), 0.0F) << r;
    EXPECT_LT(at(radar, r, between), 0.0F) << r;
    EXPECT_EQ(at(lidar_like, r, between), 0.0F) << r;
  }
  // Both models free the line of sight in front of the near target alike.
  EXPECT_LT(at(radar, 2.0, behind), 0.0F);
  EXPECT_FLOAT_EQ(at(radar, 2.0, behind), at(lidar_like, 2.0, behind));
  // The near target keeps its occupancy although the far cone's free area runs through it.
  EXPECT_NEAR(at(radar, 4.0, M_PI / 3), PeakLogOdds(1.0), 1e-5);
  EXPECT_NEAR(at(lidar_like, 4.0, M_PI / 3), PeakLogOdds(1.0), 1e-5);
  EXPECT_NEAR(at(radar, 9.0, M_PI / 6), PeakLogOdds(1.0), 1e-5);
  EXPECT_NEAR(at(radar, 9.0, M_PI / 3.4), PeakLogOdds(1.0), 1e-5);
  // Past the farthest targets nothing is known.
  EXPECT_EQ(at(radar, 10.0, mid_far), 0.0F);
  EXPECT_EQ(at(radar, 6.0, M_PI / 3 + 0.1), 0.0F);  // outside every beam and cone
}

TEST(RadarIsm, ConesNeedNeighboursWithinTheMaximumGap) {
  // 40° apart: wider than the 30° default, so the space between them stays unknown.
  Mapper mapper = OneSensorMapper(SimpleIsm(0.1, 0.5));
  mapper.Integrate(Scan("R", 0, {Polar(9, -20 * M_PI / 180), Polar(9, 20 * M_PI / 180)}),
                   Eigen::Isometry3d::Identity());
  EXPECT_EQ(LogOddsAt(mapper, 6.0, 0.0), 0.0F);
  EXPECT_LT(LogOddsAt(mapper, 6.0 * std::cos(20 * M_PI / 180), 6.0 * std::sin(20 * M_PI / 180)), 0.0F);
}

TEST(RadarIsm, EvidenceOnlyInsideTheFieldOfView) {
  // ARS 408 defaults: ±60° near, and 20 m at ±60°; a detection at 70° gives no evidence at all.
  Mapper mapper = OneSensorMapper(RadarIsm(), 0.1, 60.0);
  const ScanStats stats = mapper.Integrate(Scan("R", 0, {Polar(10, 70 * M_PI / 180)}), Eigen::Isometry3d::Identity());
  EXPECT_EQ(stats.free_cells, 0U);
  EXPECT_EQ(stats.occupied_cells, 0U);
  const ScanStats inside = mapper.Integrate(Scan("R", 1, {Polar(10, 10 * M_PI / 180)}), Eigen::Isometry3d::Identity());
  EXPECT_GT(inside.free_cells, 0U);
  EXPECT_GT(inside.occupied_cells, 0U);
}

TEST(RadarIsm, BadParamsNameTheKey) {
  for (const auto& [key, value] : std::vector<std::pair<const char*, double>>{{"sigma_range_near_m", 0.0},
                                                                              {"sigma_range_far_m", -1.0},
                                                                              {"sigma_azimuth_far_deg", 0.0},
                                                                              {"p_hit", 0.4},
                                                                              {"penetration", 1.5},
                                                                              {"k_sigma", -2.0},
                                                                              {"free_beam_k_sigma", 0.0},
                                                                              {"occupied_k_sigma", 3.0},
                                                                              {"spread_sigma_azimuth_deg", 0.0},
                                                                              {"block_rcs_dbsm", std::nan("")},
                                                                              {"beam_min_rcs_dbsm", std::nan("")}}) {
    try {
      RadarIsm({{key, {value}}});
      ADD_FAILURE() << key << " = " << value << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("params.") + key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("libparmg_radar_ism.so"), std::string::npos) << e.what();
    }
  }
  try {
    RadarIsm({{"sigma_rnage_near_m", {0.1}}});
    ADD_FAILURE() << "a misspelt key was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sigma_rnage_near_m: is not a parameter"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RadarIsm({}, {{"empty_area", "sideways"}}), InputError);
  EXPECT_THROW(RadarIsm({}, {{"accuracy", "guess"}}), InputError);
}

// The model options of docs/radar-ism.md ("Map quality"), each on a hand-computable scan: the
// SimpleIsm accuracy (σ_r 0.1 m, σ_θ 0.5°, a 0.1° azimuth raster) plus the option.
std::shared_ptr<const SensorModel> OptionIsm(std::vector<std::pair<std::string, double>> numbers,
                                             std::vector<std::pair<std::string, std::string>> strings = {}) {
  ModelParams params("params");
  for (const auto& [k, v] :
       std::vector<std::pair<std::string, std::vector<double>>>{{"sigma_range_near_m", {0.1}},
                                                                {"sigma_azimuth_near_at_deg", {0.0}},
                                                                {"sigma_azimuth_near_deg", {0.5}},
                                                                {"near_half_fov_deg", {80.0}},
                                                                {"near_range_at_deg", {0.0}},
                                                                {"near_range_m", {100.0}},
                                                                {"far_half_fov_deg", {1.0}},
                                                                {"far_range_m", {100.0}}})
    params.SetNumbers(k, v);
  for (const auto& [k, v] : numbers) params.SetNumbers(k, {v});
  for (const auto& [k, v] : strings) params.SetString(k, v);
  return CreateModel(LoadPluginByName("radar_ism"), params);
}

PolarEvidence EvaluateScan(const SensorModel& model, const std::vector<RadarDetection>& detections) {
  PolarEvidence e;
  e.Reset(model.Grid());
  model.Evaluate(Scan("R", 0, detections), std::vector<std::uint8_t>(detections.size(), 0), e);
  return e;
}

std::uint32_t BinAt(const PolarGrid& g, double azimuth_rad) {
  return static_cast<std::uint32_t>(std::floor((azimuth_rad - g.azimuth_min_rad) / g.azimuth_step_rad));
}

TEST(RadarIsmOptions, StrongTargetsBlockTheWaveAndWeakOnesLetItThrough) {
  // Penetrating: a target at 10 m in front of one at 20 m on the same bearing. Past the near one
  // the far one's beam frees up to 20 - 2.5·0.1 m, unless the near one blocks (RCS >= 5 dBsm).
  for (const float near_rcs : {0.0F, 10.0F}) {
    const auto thesis = OptionIsm({});
    const auto blocking = OptionIsm({{"block_rcs_dbsm", 5.0}});
    const std::vector<RadarDetection> scan = {Polar(10.0, 0.0, near_rcs), Polar(20.0, 0.0, 0.0F)};
    const PolarEvidence a = EvaluateScan(*thesis, scan), b = EvaluateScan(*blocking, scan);
    const std::uint32_t k = BinAt(a.grid, 0.001);
    EXPECT_FLOAT_EQ(a.los_reach_m[k], 9.75F);
    EXPECT_FLOAT_EQ(a.free_reach_m[k], 19.75F);
    EXPECT_FLOAT_EQ(b.los_reach_m[k], 9.75F);
    EXPECT_FLOAT_EQ(b.free_reach_m[k], near_rcs >= 5.0F ? 9.75F : 19.75F) << near_rcs;
  }
}

TEST(RadarIsmOptions, TargetsWeakerThanTheBeamMinimumFreeNothingButStayOccupied) {
  const auto model = OptionIsm({{"beam_min_rcs_dbsm", 0.0}});
  const PolarEvidence weak = EvaluateScan(*model, {Polar(10.0, 0.0, -5.0F)});
  EXPECT_EQ(*std::max_element(weak.free_reach_m.begin(), weak.free_reach_m.end()), 0.0F);
  EXPECT_EQ(weak.patches.size(), 1U);
  const PolarEvidence strong = EvaluateScan(*model, {Polar(10.0, 0.0, 5.0F)});
  EXPECT_FLOAT_EQ(strong.free_reach_m[BinAt(strong.grid, 0.001)], 9.75F);
}

TEST(RadarIsmOptions, FreeBeamWidthInSigmas) {
  // The beam covers the bins whose centre lies within k·σ_θ of the target: ±1.25° at the
  // default 2.5σ (about 24 bins of 0.1°), ±0.25° at 0.5σ (about 4).
  std::vector<long> counts;
  for (const double k : {2.5, 0.5}) {
    const PolarEvidence e = EvaluateScan(*OptionIsm({{"free_beam_k_sigma", k}}), {Polar(10.0, 0.0)});
    long expected = 0;
    for (std::uint32_t b = 0; b < e.grid.azimuth_bins; ++b) {
      const double centre = e.grid.azimuth_min_rad + (b + 0.5) * static_cast<double>(e.grid.azimuth_step_rad);
      expected += std::abs(centre) <= k * 0.5 * M_PI / 180.0 ? 1 : 0;
    }
    counts.push_back(std::count_if(e.free_reach_m.begin(), e.free_reach_m.end(), [](float r) { return r > 0.0F; }));
    EXPECT_EQ(counts.back(), expected) << k;
  }
  EXPECT_NEAR(counts[0], 24, 1);
  EXPECT_NEAR(counts[1], 4, 1);
}

TEST(RadarIsmOptions, WideFootprintsHoldLessEvidencePerCell) {
  // σ_θ = 0.5°: a spread reference of 0.25° halves the excess over 0.5 (RCS 0 dBsm: weight 1).
  const PolarEvidence full = EvaluateScan(*OptionIsm({{"spread_sigma_azimuth_deg", 1.0}}), {Polar(10.0, 0.0)});
  const PolarEvidence half = EvaluateScan(*OptionIsm({{"spread_sigma_azimuth_deg", 0.25}}), {Polar(10.0, 0.0)});
  EXPECT_NEAR(*std::max_element(full.patch_values.begin(), full.patch_values.end()), Logit(0.7), 1e-5);
  EXPECT_NEAR(*std::max_element(half.patch_values.begin(), half.patch_values.end()), Logit(0.6), 1e-5);
}

TEST(RadarIsmOptions, OccupiedTruncationKeepsTheCoreOnly) {
  const PolarEvidence wide = EvaluateScan(*OptionIsm({}), {Polar(10.0, 0.0)});
  const PolarEvidence core = EvaluateScan(*OptionIsm({{"occupied_k_sigma", 1.0}}), {Polar(10.0, 0.0)});
  auto smallest = [](const PolarEvidence& e) {
    float m = 1e9F;
    for (const float v : e.patch_values)
      if (v != 0.0F) m = std::min(m, v);
    return m;
  };
  // Bins are 5σ/21 wide, so the outermost kept bin centre lies within 1σ, never at it exactly.
  const auto edge = static_cast<float>(Logit(0.5 + 0.2 * std::exp(-0.5)));
  EXPECT_GE(smallest(core), edge - 1e-5F);
  EXPECT_LT(smallest(wide), edge);
  EXPECT_EQ(core.patch_values.size(), wide.patch_values.size());  // the same patch, fewer non-zero bins
}

TEST(RadarIsmOptions, AccuracyFromTheRmsCodes) {
  // Code 19 is 0.616 m, code 10 0.063 m (ARS 408 table). Straight ahead, x_rms is along the range.
  const auto model = OptionIsm({}, {{"accuracy", "rms_codes"}});
  RadarDetection d = Polar(20.0, 0.0);
  d.x_rms = 19;
  d.y_rms = 10;
  const OccupiedPatch p = EvaluateScan(*model, {d}).patches.at(0);
  EXPECT_NEAR(p.range_step_m * static_cast<float>(p.range_bins), 2 * 2.5 * 0.616, 1e-4);
  EXPECT_NEAR(p.azimuth_step_rad * static_cast<float>(p.azimuth_bins), 2 * 2.5 * 0.063 / 20.0, 1e-6);
  // No codes (all zero) or an invalid one (31): the datasheet's σ_r = 0.1 m.
  for (const std::int8_t code : {std::int8_t{0}, std::int8_t{31}}) {
    d.x_rms = d.y_rms = code;
    const OccupiedPatch q = EvaluateScan(*model, {d}).patches.at(0);
    EXPECT_NEAR(q.range_step_m * static_cast<float>(q.range_bins), 0.5, 1e-5) << int(code);
  }
}

// Negative information (docs/radar-ism.md): one target at 20 m straight ahead, P_d 0.5. Its beam
// (2.5 sigma_theta = 1.25 deg) frees in line of sight up to 20 - 2.5 * 0.1 m and no further; a
// direction within the window (max(2 deg, 1 m / 20 m = 2.86 deg)) but outside the beam gets the
// evidence of no detection up to 1 m short of the target; every other direction up to the field
// of view (100 m here).
TEST(RadarIsmOptions, NegativeInformationFreesWhereNothingWasDetected) {
  const auto model =
      OptionIsm({{"detection_probability", 0.5}, {"penetration", 0.0}}, {{"empty_area", "line_of_sight"}});
  const PolarEvidence e = EvaluateScan(*model, {Polar(20.0, 0.0)});
  const auto at = [&](double deg) { return BinAt(e.grid, ism::Radians(deg)); };
  EXPECT_FLOAT_EQ(e.free_reach_m[at(0.05)], 19.75F);
  EXPECT_FLOAT_EQ(e.los_reach_m[at(0.05)], 19.75F);
  EXPECT_FLOAT_EQ(e.free_reach_m[at(1.75)], 19.0F);
  EXPECT_EQ(e.los_reach_m[at(1.75)], 0.0F);
  EXPECT_FLOAT_EQ(e.free_reach_m[at(-1.75)], 19.0F);
  EXPECT_FLOAT_EQ(e.free_reach_m[at(2.8)], 19.0F);
  EXPECT_FLOAT_EQ(e.free_reach_m[at(2.95)], 100.0F);
  EXPECT_EQ(e.los_reach_m[at(2.95)], 0.0F);
  EXPECT_FLOAT_EQ(e.free_reach_m[at(-60.0)], 100.0F);
  // The table past line of sight: log(1 - P_d(r)), P_d(r) = 0.5 logistic(40 log10(70 / r) / 3),
  // at bin centres r = (k + 0.5) 0.05 m. By hand: near the sensor, log(1 - 0.5) = -0.69315; at
  // r = 69.975 m, 40 log10(70 / 69.975) / 3 = 0.00207, P_d = 0.25026, log(1 - P_d) = -0.28803.
  for (const std::size_t k :
       {std::size_t{0}, std::size_t{199}, std::size_t{999}, std::size_t{1399}, std::size_t{1999}}) {
    const double r = (static_cast<double>(k) + 0.5) * 0.05;
    const double pd = 0.5 / (1.0 + std::exp(-40.0 * std::log10(70.0 / r) / 3.0));
    EXPECT_NEAR(e.free_nlos_log_odds[k], std::log1p(-pd), 1e-6) << k;
  }
  EXPECT_NEAR(e.free_nlos_log_odds[0], -0.69315, 1e-5);
  EXPECT_NEAR(e.free_nlos_log_odds[1399], -0.28803, 1e-5);
  // No detection at all: every direction of the field of view, out to it.
  const PolarEvidence none = EvaluateScan(*model, {});
  EXPECT_FLOAT_EQ(none.free_reach_m[at(0.05)], 100.0F);
  EXPECT_EQ(*std::max_element(none.los_reach_m.begin(), none.los_reach_m.end()), 0.0F);
}

TEST(RadarIsmOptions, NegativeInformationRefusesBadParams) {
  EXPECT_THROW(OptionIsm({{"detection_probability", 1.0}, {"penetration", 0.0}}), InputError);
  EXPECT_THROW(OptionIsm({{"detection_probability", -0.1}}), InputError);
  EXPECT_THROW(OptionIsm({{"detection_probability", 0.3}}), InputError);  // penetrating: no line of sight
  EXPECT_THROW(OptionIsm({{"detection_probability", 0.3}, {"penetration", 0.0}, {"detection_range_m", 0.0}}),
               InputError);
  EXPECT_THROW(OptionIsm({{"negative_window_deg", -1.0}}), InputError);
  EXPECT_THROW(OptionIsm({{"negative_margin_m", std::numeric_limits<double>::infinity()}}), InputError);
}

// The mapper stops negative information at a wall the map is sure of: a target at 20 m straight
// ahead, hit by ten scans, then a scan that sees only a target at 30 deg. Straight ahead, that scan
// has no detection: with the stop, its free evidence ends 0.5 m before the wall's first sure cell,
// and behind the wall the evidential map stays unknown; without it, it frees behind the wall.
TEST(RadarIsmOptions, TheMapperStopsNegativeInformationAtASureWall) {
  const auto model = OptionIsm({{"detection_probability", 0.5}, {"penetration", 0.0}, {"p_hit", 0.9}},
                               {{"empty_area", "line_of_sight"}});
  for (const float stop : {0.0F, 1.0F}) {
    MapperConfig c = TestConfig(0.1, 80.0);
    c.evidential = true;
    c.negative_stop_above = stop;
    Mapper mapper(c, {SensorSetup{"R", Eigen::Isometry3d::Identity(), model}});
    for (int i = 0; i < 10; ++i)
      mapper.Integrate(Scan("R", i * 100000, {Polar(20.0, 0.0)}), Eigen::Isometry3d::Identity());
    EXPECT_GT(StaticAt(mapper, 20.0, 0.0), 1.0F);
    EXPECT_EQ(StaticAt(mapper, 25.0, 0.0), 0.0F);  // line of sight: nothing behind the target yet
    mapper.Integrate(Scan("R", 1000000, {Polar(20.0, ism::Radians(30.0))}), Eigen::Isometry3d::Identity());
    EXPECT_LT(StaticAt(mapper, 10.0, 0.0), 0.0F) << stop;  // before the wall: free either way
    EXPECT_GT(StaticAt(mapper, 20.0, 0.0), 1.0F) << stop;  // the wall stays
    if (stop > 0.0F) {
      EXPECT_EQ(StaticAt(mapper, 25.0, 0.0), 0.0F);
    } else {
      EXPECT_LT(StaticAt(mapper, 25.0, 0.0), 0.0F);
    }
  }
}

// Nothing past the range gate is evidence: the detections there were dropped.
TEST(RadarIsmOptions, NoEvidencePastTheRangeGate) {
  const auto model =
      OptionIsm({{"detection_probability", 0.5}, {"penetration", 0.0}}, {{"empty_area", "line_of_sight"}});
  MapperConfig c = TestConfig(0.1, 120.0);
  c.filter.max_range_m = 30.0;
  Mapper mapper(c, {SensorSetup{"R", Eigen::Isometry3d::Identity(), model}});
  mapper.Integrate(Scan("R", 0, {}), Eigen::Isometry3d::Identity());
  EXPECT_LT(StaticAt(mapper, 29.0, 0.0), 0.0F);
  EXPECT_EQ(StaticAt(mapper, 31.0, 0.0), 0.0F);
  EXPECT_EQ(StaticAt(mapper, 50.0, 0.0), 0.0F);
}

TEST(RadarIsmOptions, TheThesisPresetIsTheBuiltInModel) {
  // config/thesis.yaml spells out the thesis's model; it must be exactly what no params give.
  const ConfigFile thesis = LoadConfigFile(fs::path(PARMG_FIXTURES_DIR) / "../../config/thesis.yaml");
  const auto preset = MakeSensorModel(thesis.model);
  const auto builtin = RadarIsm();
  std::vector<RadarDetection> scan;
  for (int i = 0; i < 40; ++i) scan.push_back(Polar(3.0 + 1.1 * i, -1.0 + 0.05 * i, static_cast<float>(-10 + i)));
  const PolarEvidence a = EvaluateScan(*preset, scan), b = EvaluateScan(*builtin, scan);
  EXPECT_EQ(a.free_reach_m, b.free_reach_m);
  EXPECT_EQ(a.los_reach_m, b.los_reach_m);
  EXPECT_EQ(a.free_los_log_odds, b.free_los_log_odds);
  EXPECT_EQ(a.free_nlos_log_odds, b.free_nlos_log_odds);
  EXPECT_EQ(a.patch_values, b.patch_values);
  const MapperConfig defaults;
  EXPECT_EQ(thesis.mapper.occlusion_above, defaults.occlusion_above);
  EXPECT_EQ(thesis.mapper.hit_priority_s, defaults.hit_priority_s);
  EXPECT_EQ(thesis.mapper.shield_above, defaults.shield_above);
}

}  // namespace
}  // namespace parmg::test
