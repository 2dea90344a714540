// SPDX-License-Identifier: BSD-3-Clause
// The fog model (parmg/lidar/fog.hpp) against its formulas, computed by hand, and on the
// simulator's and a real nuScenes sweep.
#include "parmg/lidar/fog.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "parmg/core/error.hpp"
#include "parmg/io/lidar_pcd_bin.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/lidar/fog_root.hpp"
#include "parmg/sim/simulate.hpp"
#include "temp_dir.hpp"

namespace parmg::lidar {
namespace {

namespace fs = std::filesystem;

const fs::path kRealSweep = fs::path(PARMG_FIXTURES_DIR) / "nuscenes_lidar" /
                            "n015-2018-07-24-11-22-45+0800__LIDAR_TOP__1532402927647951.pcd.bin";

// Values worked out by hand (and with a pocket calculator) from the formulas of docs/fog.md,
// n = 0.04, g = 0.45:
//   r_max(I = 12, beta = 0.05)      = ln(12.45 / 0.04) / 0.1          = 57.40596 m
//   r_max(I = 12 / 255, beta = 0.05) = ln(0.4970588 / 0.04) / 0.1     = 25.19829 m (unit)
//   r_max(I = 255, beta = 0.1)      = ln(255.45 / 0.04) / 0.2         = 43.80951 m
//   r_max(I = 0, beta = 0.05)       = ln(0.45 / 0.04) / 0.1           = 24.20368 m
//   12 exp(-0.05 * 10)              = 7.278368
//   p_lost(I = 12)                  = 1 - sqrt(0.04 / 12.45)          = 0.9433180
//   ln 2 / 0.05                     = 13.862944 m
constexpr double kRMax12 = 57.40596;
constexpr double kRMax12Unit = 25.19829;

FogOptions Fixed(double beta, FogIntensity intensity = FogIntensity::kRaw) {
  FogOptions o;
  o.beta = beta;
  o.randomize_beta = false;
  o.intensity = intensity;
  return o;
}

LidarPoint At(double range, double azimuth_rad, double elevation_rad, float intensity, float ring = 3.0F) {
  LidarPoint p;
  p.x = static_cast<float>(range * std::cos(elevation_rad) * std::cos(azimuth_rad));
  p.y = static_cast<float>(range * std::cos(elevation_rad) * std::sin(azimuth_rad));
  p.z = static_cast<float>(range * std::sin(elevation_rad));
  p.intensity = intensity;
  p.ring = ring;
  return p;
}

double Range(const LidarPoint& p) {
  return std::sqrt(static_cast<double>(p.x) * p.x + static_cast<double>(p.y) * p.y + static_cast<double>(p.z) * p.z);
}

TEST(Fog, MaxRangeAndLossProbabilityAreTheFormulaByHand) {
  EXPECT_NEAR(FogMaxRange(12.0, 0.05), kRMax12, 1e-4);
  EXPECT_NEAR(FogMaxRange(FormulaIntensity(12.0, FogIntensity::kUnit), 0.05), kRMax12Unit, 1e-4);
  EXPECT_NEAR(FogMaxRange(255.0, 0.1), 43.80951, 1e-4);
  EXPECT_NEAR(FogMaxRange(0.0, 0.05), 24.20368, 1e-4);
  EXPECT_NEAR(FogMaxRange(-3.0, 0.05), 24.20368, 1e-4);  // a negative intensity counts as 0
  EXPECT_NEAR(FogLossProbability(12.0), 0.9433180, 1e-6);
  // The thesis's visibilities are 2.5 / beta: r_max at a raw intensity of n e^5 - g = 5.4865.
  const double thesis[][2] = {{0.05, 50.0}, {0.067, 37.3}, {0.084, 29.7}, {0.1, 25.0}};
  for (const auto& [beta, visibility] : thesis) {
    EXPECT_NEAR(FogMaxRange(5.4865264, beta), visibility, 0.08) << beta;
    EXPECT_NEAR(ThesisVisibility(beta), visibility, 0.08) << beta;
  }
  // On the unit scale no intensity reaches 50 m at 0.05: r_max(1.0) = ln(1.45 / 0.04) / 0.1 = 35.9 m.
  EXPECT_NEAR(FogMaxRange(FormulaIntensity(255.0, FogIntensity::kUnit), 0.05), 35.90, 0.01);
}

// Chosen points with the nominal beta: inside r_max attenuated one way, just beyond it gone from
// its place (lost or moved to ln 2 / beta with half its intensity).
TEST(Fog, KeepsAndAttenuatesThePointsWithinMaxRange) {
  Fogger fogger(Fixed(0.05));
  const std::vector<LidarPoint> in = {At(10.0, 0.3, 0.0, 12.0F),
                                      At(kRMax12 - 0.01, 1.0, 0.0, 12.0F),
                                      At(kRMax12 + 0.01, 2.0, 0.0, 12.0F),
                                      At(30.0, 0.5, -0.1, 0.0F),
                                      At(24.0, 0.7, 0.0, 0.0F),
                                      At(40.0, -2.0, 0.05, 255.0F)};
  std::vector<LidarPoint> out;
  FogStats stats;
  fogger.Apply(in, "chosen.pcd.bin", out, stats);
  EXPECT_EQ(stats.points_in, 6U);
  EXPECT_EQ(stats.dropped_near, 0U);
  // Kept: 10 m (I 12), 57.39 m (I 12), 24 m (I 0, r_max 24.20), 40 m (I 255, r_max 87.6).
  EXPECT_EQ(stats.kept, 4U);
  EXPECT_EQ(stats.lost + stats.cloud_scatter, 2U);  // 57.42 m (I 12) and 30 m (I 0)
  ASSERT_GE(out.size(), 4U);
  EXPECT_NEAR(out[0].intensity, 7.278368, 1e-5);  // 12 exp(-0.05 * 10)
  EXPECT_EQ(out[0].x, in[0].x);
  EXPECT_EQ(out[0].ring, in[0].ring);
  EXPECT_NEAR(out[1].intensity, 12.0 * std::exp(-0.05 * (kRMax12 - 0.01)), 1e-5);
  // Whatever else is out: each far point either gone or at 13.8629 m with half its intensity.
  std::size_t at_scatter_range = 0;
  for (const LidarPoint& p : out) {
    if (std::abs(Range(p) - 13.862944) < 1e-3) {
      ++at_scatter_range;
      EXPECT_TRUE(p.intensity == 6.0F || p.intensity == 0.0F) << p.intensity;
    }
  }
  EXPECT_EQ(at_scatter_range, stats.cloud_scatter);

  // The unit convention: r_max(12 / 255) = 25.2 m, so the 30 m and 40 m points (I 12 and 255) differ.
  Fogger unit(Fixed(0.05, FogIntensity::kUnit));
  FogStats unit_stats;
  unit.Apply(
      {At(25.0, 0.0, 0.0, 12.0F), At(25.4, 0.0, 0.0, 12.0F), At(35.8, 1.0, 0.0, 255.0F), At(36.0, 1.0, 0.0, 255.0F)},
      "unit.pcd.bin", out, unit_stats);
  EXPECT_EQ(unit_stats.kept, 2U);
  // Written back on the file's own scale: the same I exp(-beta d) as raw.
  std::map<int, float> kept;  // by range in cm
  for (const LidarPoint& p : out) kept[static_cast<int>(std::lround(Range(p) * 100))] = p.intensity;
  EXPECT_NEAR(kept.at(2500), 12.0 * std::exp(-0.05 * 25.0), 1e-5);
  EXPECT_NEAR(kept.at(3580), 255.0 * std::exp(-0.05 * 35.8), 1e-4);
  EXPECT_EQ(kept.count(2540), 0U);
  EXPECT_EQ(kept.count(3600), 0U);
}

TEST(Fog, DropsThePointsWithinTwoMetresAndPassesRadarOn) {
  Fogger fogger(Fixed(0.1));
  LidarPoint radar = At(1.0, 0.0, 0.0, 40.0F, kRadarRing);
  LidarPoint far_radar = At(200.0, 0.5, 0.0, 7.0F, kRadarRing);
  const std::vector<LidarPoint> in = {At(1.99, 0.0, 0.0, 50.0F), At(2.0, 1.0, 0.0, 50.0F), At(2.01, 2.0, 0.0, 50.0F),
                                      radar, far_radar};
  std::vector<LidarPoint> out;
  FogStats stats;
  fogger.Apply(in, "near.pcd.bin", out, stats);
  EXPECT_EQ(stats.dropped_near, 2U);
  EXPECT_EQ(stats.kept, 1U);
  EXPECT_EQ(stats.passed_radar, 2U);
  // 2.01 m could be a scatter candidate (U * 2.01 > 2 m), but 5 % of one candidate is none.
  ASSERT_EQ(out.size(), 3U);
  EXPECT_NEAR(Range(out[0]), 2.01, 1e-5);
  EXPECT_EQ(std::memcmp(&out[1], &radar, sizeof radar), 0);
  EXPECT_EQ(std::memcmp(&out[2], &far_radar, sizeof far_radar), 0);
}

// Many identical far points: the share lost is Binomial(N, 1 - sqrt(n / (I + g))); the others are
// moved along their own beams to ln 2 / beta with I / 2.
TEST(Fog, FarPointsAreLostWithTheFormulasProbabilityOrBecomeCloudScatter) {
  Fogger fogger(Fixed(0.05));
  const int n = 20000;
  std::vector<LidarPoint> in;
  const double step = 6.0 / n;  // azimuths -3 ... 3 rad
  for (int i = 0; i < n; ++i)
    in.push_back(At(80.0, -3.0 + step * i, 0.02 * std::sin(i), 12.0F, static_cast<float>(i % 32)));
  std::vector<LidarPoint> out;
  FogStats stats;
  fogger.Apply(in, "far.pcd.bin", out, stats);
  EXPECT_EQ(stats.kept, 0U);
  EXPECT_EQ(stats.random_scatter, 0U);  // 80 m is beyond ln 2 / beta: no candidate
  EXPECT_EQ(stats.lost + stats.cloud_scatter, static_cast<std::uint64_t>(n));
  const double p = 0.9433180;
  const double sd = std::sqrt(n * p * (1 - p));  // 32.7
  EXPECT_NEAR(static_cast<double>(stats.lost), n * p, 5 * sd);
  ASSERT_EQ(out.size(), stats.cloud_scatter);
  for (const LidarPoint& q : out) {
    EXPECT_NEAR(Range(q), 13.862944, 1e-4);
    EXPECT_EQ(q.intensity, 6.0F);
    // On the beam of the point it was (its azimuth tells which): the same direction and ring.
    const auto i = static_cast<std::size_t>(std::lround((std::atan2(q.y, q.x) + 3.0) / step));
    ASSERT_LT(i, in.size());
    const double dot =
        (static_cast<double>(q.x) * in[i].x + static_cast<double>(q.y) * in[i].y + static_cast<double>(q.z) * in[i].z) /
        (Range(q) * Range(in[i]));
    EXPECT_GT(dot, 1.0 - 1e-9);
    EXPECT_EQ(q.ring, in[i].ring);
  }

  // A smaller share at a higher intensity: p_lost(I = 100) = 1 - sqrt(0.04 / 100.45) = 0.98004.
  std::vector<LidarPoint> bright(n, At(150.0, 0.2, 0.0, 100.0F));
  FogStats bright_stats;
  fogger.Apply(bright, "bright.pcd.bin", out, bright_stats);
  const double pb = 1.0 - std::sqrt(0.04 / 100.45);
  EXPECT_NEAR(static_cast<double>(bright_stats.lost), n * pb, 5 * std::sqrt(n * pb * (1 - pb)));
}

// Points within ln 2 / beta that pass the loss draw are the random-scatter candidates; a copy sits
// at U * d on the same beam when beyond 2 m, and 5 % of those candidates are kept.
TEST(Fog, RandomScatterCopiesAShareOfTheCandidatesOntoTheirBeams) {
  Fogger fogger(Fixed(0.05));
  const int n = 100000;
  std::vector<LidarPoint> in;
  const double step = 6.0 / n;  // azimuths -3 ... 3 rad
  for (int i = 0; i < n; ++i) in.push_back(At(8.0, -3.0 + step * i, 0.0, 12.0F));
  std::vector<LidarPoint> out;
  FogStats stats;
  fogger.Apply(in, "scatter.pcd.bin", out, stats);
  EXPECT_EQ(stats.kept, static_cast<std::uint64_t>(n));
  ASSERT_EQ(out.size(), n + stats.random_scatter);
  // Candidates ~ Binomial(n, sqrt(0.04 / 12.45) * 0.75) = 4251 +- 63; 5 % of them: 212.6 +- 3.2.
  const double expected = 0.05 * n * std::sqrt(0.04 / 12.45) * 0.75;
  EXPECT_NEAR(static_cast<double>(stats.random_scatter), expected, 5 * 0.05 * 63.0 + 1);
  double previous_azimuth = -4.0;
  for (std::size_t i = n; i < out.size(); ++i) {
    const LidarPoint& q = out[i];
    const double r = Range(q);
    EXPECT_GT(r, 2.0);
    EXPECT_LT(r, 8.0);
    EXPECT_NEAR(q.intensity, 12.0 * std::exp(-0.05 * r), 1e-4);
    const double azimuth = std::atan2(q.y, q.x);
    EXPECT_GT(azimuth, previous_azimuth);  // in the order of the points they copy
    previous_azimuth = azimuth;
    // On the beam of an input point: its azimuth is a multiple of the step.
    EXPECT_NEAR(std::remainder((azimuth + 3.0) / step, 1.0), 0.0, 0.01);
  }
}

TEST(Fog, TheSameSeedGivesTheSameBytesAndAnotherSeedOtherOnes) {
  const std::vector<LidarPoint> in = ReadLidarPcdBin(kRealSweep);
  FogOptions o;
  o.beta = 0.067;
  o.seed = 7;
  std::vector<LidarPoint> a, b, c, d, e;
  FogStats s;
  Fogger(o).Apply(in, kRealSweep.filename().string(), a, s);
  Fogger again(o);
  again.Apply(in, "another.pcd.bin", e, s);  // another file first: no state carried over
  again.Apply(in, kRealSweep.filename().string(), b, s);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(LidarPoint)), 0);
  const auto differs = [&](const std::vector<LidarPoint>& x) {
    return x.size() != a.size() || std::memcmp(x.data(), a.data(), a.size() * sizeof(LidarPoint)) != 0;
  };
  EXPECT_TRUE(differs(e));  // another name, another stream
  o.seed = 8;
  Fogger(o).Apply(in, kRealSweep.filename().string(), c, s);
  EXPECT_TRUE(differs(c));
  o.seed = 7;
  o.beta = 0.0670001;
  Fogger(o).Apply(in, kRealSweep.filename().string(), d, s);
  EXPECT_TRUE(differs(d));
}

// The documented algorithm (docs/fog.md, "Determinism"), worked out independently in Python:
// splitmix64(1 ^ splitmix64(fnv1a64(name) ^ splitmix64(bits of 0.05))).
TEST(Fog, TheFileSeedIsTheDocumentedHashAndTheStreamIsTheStandardsEngine) {
  EXPECT_EQ(FogFileSeed(1, "n015-2018-07-24-11-22-45+0800__LIDAR_TOP__1532402927647951.pcd.bin", 0.05),
            13926586481878105815ULL);
  // std::mt19937_64 seeded with its default 5489 first gives 14514284786278117030 (its
  // 10000th, 9981545732273789042, is the standard's own check).
  FogRandom r(5489);
  EXPECT_EQ(r.Uniform(), static_cast<double>(14514284786278117030ULL >> 11U) * 0x1.0p-53);
  std::mt19937_64 engine(5489);
  engine.discard(9999);
  EXPECT_EQ(engine(), 9981545732273789042ULL);
  // Below(n) covers [0, n) evenly: 60 000 draws into 6 bins, each 10 000 +- 5 sd (~91).
  FogRandom dice(3);
  std::vector<int> bins(6, 0);
  for (int i = 0; i < 60000; ++i) ++bins[static_cast<std::size_t>(dice.Below(6))];
  for (const int b : bins) EXPECT_NEAR(b, 10000, 5 * 91.3);
  for (int i = 0; i < 1000; ++i) {
    const double u = dice.Uniform();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
    EXPECT_EQ(dice.Below(1), 0U);
  }
}

// The field of the reference: in [0, 0.1), about +0.023 on average over directions and fields,
// smooth in azimuth and height.
TEST(Fog, TheRandomBetaFieldAveragesAbout0023AndIsSmooth) {
  double sum = 0.0;
  int count = 0;
  for (std::uint64_t seed = 1; seed <= 400; ++seed) {
    FogRandom r(seed);
    const BetaField field = BetaField::Draw(r);
    EXPECT_GE(field.components(), 6);
    EXPECT_LE(field.components(), 9);
    EXPECT_LT(field.Bound(), 0.1);
    for (int i = 0; i < 100; ++i) {
      const double a = -3.1 + 0.062 * i, h = -2.0 + 0.03 * i;
      const double v = field.At(20.0 * std::cos(a), 20.0 * std::sin(a), h);
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, field.Bound() + 1e-12);
      sum += v;
      ++count;
      // Smooth: 0.01 rad or 1 cm away it changes by at most the bound times 0.01 (|d/da| and
      // |d/dh| of each term are at most its amplitude times 1 and times f <= 4).
      const double va = field.At(20.0 * std::cos(a + 0.01), 20.0 * std::sin(a + 0.01), h);
      const double vh = field.At(20.0 * std::cos(a), 20.0 * std::sin(a), h + 0.01);
      EXPECT_LE(std::abs(va - v), field.Bound() * 0.01 + 1e-12);
      EXPECT_LE(std::abs(vh - v), field.Bound() * 0.04 + 1e-12);
    }
  }
  EXPECT_NEAR(sum / count, 0.023, 0.002);
  EXPECT_EQ(BetaField().At(1.0, 2.0, 3.0), 0.0);
  FogRandom r(1);
  const BetaField field = BetaField::Draw(r);
  EXPECT_TRUE(std::isfinite(field.At(0.0, 0.0, 0.0)));  // straight up: azimuth 0
}

TEST(Fog, ReusesItsBuffers) {
  const std::vector<LidarPoint> in = ReadLidarPcdBin(kRealSweep);
  Fogger fogger(FogOptions{});
  std::vector<LidarPoint> out;
  FogStats s;
  fogger.Apply(in, "a.pcd.bin", out, s);
  const LidarPoint* data = out.data();
  const std::size_t capacity = out.capacity();
  for (int i = 0; i < 5; ++i) fogger.Apply(in, "b" + std::to_string(i) + ".pcd.bin", out, s);
  EXPECT_EQ(out.data(), data);
  EXPECT_EQ(out.capacity(), capacity);
}

TEST(Fog, RefusesOptionsItCannotRunWith) {
  for (const double beta : {0.0, -0.05, std::nan(""), HUGE_VAL}) {
    FogOptions o;
    o.beta = beta;
    EXPECT_THROW(Fogger{o}, InputError) << beta;
  }
  FogOptions o;
  o.random_scatter_share = 1.5;
  try {
    CheckFogOptions(o, "--share");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--share: random scatter share 1.5"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ParseFogIntensity("unit", "--intensity"), FogIntensity::kUnit);
  EXPECT_THROW(ParseFogIntensity("Raw", "--intensity"), InputError);
}

TEST(Fog, ParsesBetaListsAndNamesTheBadValue) {
  EXPECT_EQ(ParseBetaList("0.05,0.067,0.084,0.1"), kThesisBetas);
  EXPECT_EQ(ParseBetaList(" 0.2 , 1e-2"), (std::vector<double>{0.2, 0.01}));
  for (const auto& [text, needle] :
       std::vector<std::pair<std::string, std::string>>{{"", "an empty list"},
                                                        {"0.05,", "an empty item"},
                                                        {"0.05,abc", "'abc' is not a number"},
                                                        {"0.05,0x10", "'0x10' is not a number"},
                                                        {"nan", "'nan' is not a number"},
                                                        {"inf", "'inf' is not a number"},
                                                        {"1e999", "'1e999' is not a number"},
                                                        {"0", "0: a fog density must be > 0"},
                                                        {"-0.05", "-0.05: a fog density must be > 0"},
                                                        {"0.05,0.050", "0.050 is given twice"}}) {
    try {
      (void)ParseBetaList(text);
      ADD_FAILURE() << text;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind("--beta " + text + ": ", 0), 0U) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos);
    }
  }
  EXPECT_EQ(BetaFolder(0.067), "beta_0.067");
  EXPECT_EQ(BetaFolder(0.1), "beta_0.1");
}

// What a cloud keeps at its place: between the nominal beta's count (the field is >= 0) and the
// count at beta + the field's bound (its largest value), and exactly the nominal count without the
// field. Both counts come from the formula on the input, point by point.
struct Bracket {
  std::uint64_t beyond = 0, kept = 0, at_nominal = 0, at_bound = 0, fixed = 0;
};

void AddBracket(const std::vector<LidarPoint>& in, const std::string& name, double beta, Bracket& b) {
  FogOptions o;
  o.beta = beta;
  Fogger fogger(o);
  std::vector<LidarPoint> out;
  FogStats s;
  fogger.Apply(in, name, out, s);
  const double bound = fogger.last_field().Bound();
  FogStats fixed;
  Fogger(Fixed(beta)).Apply(in, name, out, fixed);
  b.kept += s.kept;
  b.fixed += fixed.kept;
  for (const LidarPoint& p : in) {
    const double d = Range(p);
    if (d <= 2.0) continue;
    ++b.beyond;
    if (d < FogMaxRange(p.intensity, beta)) ++b.at_nominal;
    if (d < FogMaxRange(p.intensity, beta + bound)) ++b.at_bound;
  }
}

// The survival share on the simulator's LiDAR at each of the thesis's betas.
TEST(Fog, SurvivalOnTheSimulatorsLidarFollowsTheFormulaAndFallsWithBeta) {
  const test::TempDir tmp("fog_sim", test::TempDir::Create::kNo);
  sim::SimulateOptions so;
  so.out = tmp.path();
  so.duration_s = 2.0;
  so.seed = 3;
  (void)sim::SimulateDataset(so);
  const NuScenesDataset dataset(tmp.path());
  const NuScenesScene scene = dataset.Scene(dataset.SceneNames().front(), "LIDAR_TOP");
  ASSERT_EQ(scene.sweeps.size(), 40U);
  std::vector<std::vector<LidarPoint>> clouds;
  std::uint64_t points = 0;
  for (const NuScenesSweep& s : scene.sweeps) {
    clouds.push_back(ReadLidarPcdBin(s.file));
    points += clouds.back().size();
  }
  double previous = 1.0;
  for (const double beta : kThesisBetas) {
    Bracket b;
    for (std::size_t i = 0; i < clouds.size(); ++i) AddBracket(clouds[i], scene.sweeps[i].file.filename(), beta, b);
    const double share = static_cast<double>(b.kept) / static_cast<double>(b.beyond);
    std::printf("beta %.3f: kept %.4f of the points beyond 2 m (formula at beta %.4f, at beta + bound %.4f)\n", beta,
                share, static_cast<double>(b.at_nominal) / b.beyond, static_cast<double>(b.at_bound) / b.beyond);
    EXPECT_EQ(b.fixed, b.at_nominal) << beta;
    EXPECT_LE(b.kept, b.at_nominal) << beta;
    EXPECT_GE(b.kept, b.at_bound) << beta;
    EXPECT_LT(share, previous) << beta;
    previous = share;
  }
  // The scenario: the simulator leaves the ego's own returns out, so almost nothing is within
  // 2 m, and its LiDAR reaches 70 m; at beta = 0.1 nothing is kept beyond r_max(255) = 43.8 m.
  Bracket near;
  for (std::size_t i = 0; i < clouds.size(); ++i) AddBracket(clouds[i], "x", 0.1, near);
  EXPECT_GT(static_cast<double>(near.beyond), 0.99 * static_cast<double>(points));
  FogOptions o;
  o.beta = 0.1;
  Fogger fogger(o);
  std::vector<LidarPoint> out;
  FogStats s;
  for (std::size_t i = 0; i < clouds.size(); ++i) {
    fogger.Apply(clouds[i], scene.sweeps[i].file.filename(), out, s);
    for (const LidarPoint& p : out) EXPECT_LT(Range(p), 43.81);
  }
}

// The same on the real nuScenes sweep, whose ego returns (24 % within 2 m) the near drop removes.
TEST(Fog, SurvivalOnTheRealSweepFollowsTheFormula) {
  const std::vector<LidarPoint> in = ReadLidarPcdBin(kRealSweep);
  double previous = 1.0;
  for (const FogIntensity convention : {FogIntensity::kRaw, FogIntensity::kUnit}) {
    for (const double beta : kThesisBetas) {
      FogOptions o;
      o.beta = beta;
      o.intensity = convention;
      Fogger fogger(o);
      std::vector<LidarPoint> out;
      FogStats s;
      fogger.Apply(in, kRealSweep.filename().string(), out, s);
      EXPECT_EQ(s.dropped_near, 8506U);  // the fixture's README: 8 506 points within 2 m
      const double bound = fogger.last_field().Bound();
      std::uint64_t at_nominal = 0, at_bound = 0;
      for (const LidarPoint& p : in) {
        const double d = Range(p);
        const double i = FormulaIntensity(p.intensity, convention);
        if (d > 2.0 && d < FogMaxRange(i, beta)) ++at_nominal;
        if (d > 2.0 && d < FogMaxRange(i, beta + bound)) ++at_bound;
      }
      const double share = static_cast<double>(s.kept) / static_cast<double>(in.size() - s.dropped_near);
      std::printf("%s beta %.3f: kept %.4f of the points beyond 2 m, mean intensity out %.2f\n",
                  FogIntensityName(convention), beta, share,
                  s.intensity_out_sum / static_cast<double>(s.kept + s.cloud_scatter + s.random_scatter));
      EXPECT_LE(s.kept, at_nominal);
      EXPECT_GE(s.kept, at_bound);
      if (convention == FogIntensity::kRaw) {
        EXPECT_LT(share, previous);
        previous = share;
      }
    }
  }
}

}  // namespace
}  // namespace parmg::lidar
