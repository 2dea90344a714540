// SPDX-License-Identifier: BSD-3-Clause
// The simulated ARS 408-21 on worlds of one or two objects, where every figure is known.
#include "parmg/sim/radar_sim.hpp"

#include <cmath>
#include <numeric>

#include <gtest/gtest.h>

#include "parmg/sim/world.hpp"

namespace parmg::sim {
namespace {

Box Pole(double x, double y, double rcs = 10.0) {
  Box b;
  b.center = {x, y};
  b.half_length_m = b.half_width_m = 0.15;
  b.z_max_m = 6.0;
  b.cls = ObjectClass::kPole;
  b.rcs_dbsm = rcs;
  return b;
}

Box Car(double x, double y, double yaw = 0.0) {
  Box b;
  b.center = {x, y};
  b.yaw_rad = yaw;
  b.half_length_m = 2.2;
  b.half_width_m = 0.9;
  b.z_max_m = 1.5;
  b.cls = ObjectClass::kCar;
  b.rcs_dbsm = 10.0;
  return b;
}

Box Wall(double x, double y, double half_length, double half_width) {
  Box b;
  b.center = {x, y};
  b.half_length_m = half_length;
  b.half_width_m = half_width;
  b.z_max_m = 10.0;
  b.cls = ObjectClass::kBuilding;
  b.rcs_dbsm = 14.0;
  return b;
}

// A config without clutter, ghosts or flags unless a test asks: only the physics under test.
RadarSimConfig Quiet() {
  RadarSimConfig c;
  c.clutter_per_cycle = 0.0;
  c.ghost_probability = 0.0;
  return c;
}

struct Cycles {
  std::vector<RadarDetection> all;
  std::vector<ClusterTruth> truth;
  int cycles = 0;
};

Cycles Simulate(const RadarSimConfig& cfg, const std::vector<Box>& boxes, int cycles, RadarPose pose = {},
                std::vector<Eigen::Vector2d> velocities = {}, std::uint64_t seed = 7) {
  if (velocities.empty()) velocities.assign(boxes.size(), Eigen::Vector2d::Zero());
  std::mt19937_64 rng(seed);
  Cycles run;
  std::vector<RadarDetection> out;
  std::vector<ClusterTruth> truth;
  for (int k = 0; k < cycles; ++k) {
    SimulateRadarCycle(cfg, boxes, velocities, pose, rng, out, &truth);
    run.all.insert(run.all.end(), out.begin(), out.end());
    run.truth.insert(run.truth.end(), truth.begin(), truth.end());
    ++run.cycles;
  }
  return run;
}

double Mean(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}
double Sd(const std::vector<double>& v) {
  const double m = Mean(v);
  double s = 0.0;
  for (const double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

TEST(RadarSim, NearRangeNoiseIsTheDatasheetsPlusQuantisation) {
  // A strong pole 30 m ahead: x scatters with sqrt(0.10² + 0.2²/12) = 0.115 m (range accuracy,
  // then the files' 0.2 m steps); y with 30 m · 0.3° = 0.157 m and the same steps: 0.167 m.
  const Cycles run = Simulate(Quiet(), {Pole(30.15, 0.0, 20.0)}, 3000);
  ASSERT_GT(run.all.size(), 2900U);
  std::vector<double> x, y;
  for (const RadarDetection& d : run.all) x.push_back(d.x_m), y.push_back(d.y_m);
  EXPECT_NEAR(Mean(x), 30.0, 0.02);
  EXPECT_NEAR(Sd(x), 0.115, 0.012);
  EXPECT_NEAR(Sd(y), 0.167, 0.02);
}

TEST(RadarSim, FarScanBeyondTheNearRangeHasItsOwnAccuracy) {
  // 120 m ahead only the far scan (±9°, 250 m) sees: range accuracy 0.40 m.
  const Cycles run = Simulate(Quiet(), {Pole(120.15, 0.0, 25.0)}, 2000);
  ASSERT_GT(run.all.size(), 1500U);
  std::vector<double> x;
  for (const RadarDetection& d : run.all) x.push_back(d.x_m);
  EXPECT_NEAR(Sd(x), std::sqrt(0.4 * 0.4 + 0.04 / 12), 0.04);
}

TEST(RadarSim, FieldOfViewOfBothScans) {
  const RadarSimConfig cfg = Quiet();
  // Outside: 65° off axis; 45 m at 55° (beyond the near range there: 70 m at 45° falling to 20 m
  // at 60°, 36.7 m at 55°); 100 m at 20° (neither scan); 260 m ahead.
  const double d = M_PI / 180.0;
  for (const auto& [r, az] : std::vector<std::pair<double, double>>{{10, 65}, {45, 55}, {100, 20}, {260, 0}}) {
    const Cycles run = Simulate(cfg, {Pole(r * std::cos(az * d), r * std::sin(az * d), 30.0)}, 200);
    EXPECT_TRUE(run.all.empty()) << r << " m at " << az << "°";
  }
  // Inside: 10 m at 58°, 30 m at 55°, 60 m at 40°, 200 m at 5°.
  for (const auto& [r, az] : std::vector<std::pair<double, double>>{{10, 58}, {30, 55}, {60, 40}, {200, 5}}) {
    const Cycles run = Simulate(cfg, {Pole(r * std::cos(az * d), r * std::sin(az * d), 30.0)}, 200);
    EXPECT_GT(run.all.size(), 100U) << r << " m at " << az << "°";
  }
}

TEST(RadarSim, DetectionFallsWithRangeAndRisesWithRcs) {
  const RadarSimConfig cfg = Quiet();
  auto rate = [&](double x, double rcs) {
    return static_cast<double>(Simulate(cfg, {Pole(x, 0.0, rcs)}, 1000).all.size()) / 1000.0;
  };
  // SNR = RCS + 40 log10(100 m / r) (+ 14 dB in the far scan), P_d = logistic((SNR + 5 dB) / 2 dB),
  // averaged over the RCS fluctuation (Gaussian, 4 dB).
  auto pd = [](double snr) {
    double sum = 0.0, weight = 0.0;
    for (double z = -6.0; z <= 6.0; z += 0.01) {
      const double w = std::exp(-z * z / 2);
      sum += w / (1.0 + std::exp(-(snr + 4.0 * z + 5.0) / 2.0));
      weight += w;
    }
    return sum / weight;
  };
  EXPECT_NEAR(rate(30, -20), pd(-20 + 40 * std::log10(100.0 / 30)), 0.03);         // 0.95
  EXPECT_NEAR(rate(60, -20), pd(-20 + 40 * std::log10(100.0 / 60)), 0.03);         // 0.05
  EXPECT_NEAR(rate(150, -10), pd(-10 + 40 * std::log10(100.0 / 150) + 14), 0.05);  // 0.73
  EXPECT_NEAR(rate(230, -10), pd(-10 + 40 * std::log10(100.0 / 230) + 14), 0.03);  // 0.06
  EXPECT_GT(rate(150, -10), rate(150, -20) + 0.5);
}

TEST(RadarSim, ValuesAreQuantisedLikeTheRealFiles) {
  RadarSimConfig cfg;  // with clutter and flags
  const Cycles run = Simulate(cfg, {Wall(25, 0, 1, 10), Car(12, 4), Pole(30, -10)}, 200);
  ASSERT_GT(run.all.size(), 500U);
  auto on_grid = [](double v, double step) { return std::abs(v / step - std::round(v / step)) < 1e-3; };
  for (const RadarDetection& d : run.all) {
    ASSERT_TRUE(on_grid(d.x_m, 0.2) && on_grid(d.y_m, 0.2)) << d.x_m << " " << d.y_m;
    ASSERT_TRUE(on_grid(d.rcs_dbsm, 0.5)) << d.rcs_dbsm;
    ASSERT_TRUE(on_grid(d.vx_mps, 0.25) && on_grid(d.vy_mps, 0.25));
    ASSERT_EQ(d.z_m, 0.0F);
    ASSERT_EQ(d.is_quality_valid, 1);
  }
}

TEST(RadarSim, AtMost125StrongestClustersNumberedInOrder) {
  // A long facade 8 m away along the whole field of view has far more than 125 centres.
  RadarSimConfig cfg = Quiet();
  cfg.scatter_spacing_deg = 0.3;
  cfg.scatter_min_spacing_m = 0.1;
  std::mt19937_64 rng(3);
  std::vector<RadarDetection> out;
  SimulateRadarCycle(cfg, {Wall(9, 0, 0.5, 40)}, {Eigen::Vector2d::Zero()}, RadarPose{}, rng, out);
  ASSERT_EQ(out.size(), 125U);
  for (std::size_t i = 0; i < out.size(); ++i) EXPECT_EQ(out[i].id, static_cast<std::int16_t>(i));
}

TEST(RadarSim, DopplerOfAnOncomingCarAndOfTheMovingSensor) {
  // A car 40 m ahead driving towards the radar at 10 m/s: compensated radial speed -10 m/s,
  // dyn_prop 2 (oncoming).
  const Cycles oncoming = Simulate(Quiet(), {Car(40, 0, M_PI)}, 300, RadarPose{}, {Eigen::Vector2d(-10, 0)});
  ASSERT_GT(oncoming.all.size(), 300U);
  std::vector<double> vc;
  int two = 0;
  for (const RadarDetection& d : oncoming.all) vc.push_back(d.vx_comp_mps), two += d.dyn_prop == 2;
  EXPECT_NEAR(Mean(vc), -10.0, 0.15);
  EXPECT_GT(two, static_cast<int>(0.9 * oncoming.all.size()));
  // The radar moves forward at 5 m/s past a static pole: relative speed -5 m/s, compensated ~0,
  // dyn_prop stationary (1) or stationary candidate (3).
  RadarPose moving;
  moving.velocity = {5.0, 0.0};
  const Cycles pole = Simulate(Quiet(), {Pole(30.15, 0.0, 20.0)}, 500, moving);
  std::vector<double> vx, vxc;
  int stationary = 0;
  for (const RadarDetection& d : pole.all) {
    vx.push_back(d.vx_mps), vxc.push_back(d.vx_comp_mps);
    stationary += d.dyn_prop == 1 || d.dyn_prop == 3;
  }
  EXPECT_NEAR(Mean(vx), -5.0, 0.05);
  EXPECT_NEAR(Mean(vxc), 0.0, 0.03);
  EXPECT_NEAR(Sd(vxc), 0.12, 0.02);
  EXPECT_GT(stationary, static_cast<int>(0.9 * pole.all.size()));
}

TEST(RadarSim, BuildingsHideWhatIsBehindThemCarsOnlyPartly) {
  const RadarSimConfig cfg = Quiet();
  // A pedestrian-height target 30 m ahead behind a wall at 15 m: never seen.
  Box low = Pole(30, 0, 20.0);
  low.z_max_m = 1.0;
  const Cycles behind_wall = Simulate(cfg, {Wall(15, 0, 0.3, 3), low}, 500);
  EXPECT_GT(behind_wall.all.size(), 400U);  // the wall itself
  for (const ClusterTruth& t : behind_wall.truth) EXPECT_EQ(t.box, 0);
  // Behind a car at 15 m: seen under the car in some cycles (probability 0.3), marked as such.
  const Cycles behind_car = Simulate(cfg, {Car(15, 0), low}, 2000);
  std::size_t under = 0;
  for (const ClusterTruth& t : behind_car.truth) under += t.source == ClusterSource::kUnderVehicle && t.box == 1;
  EXPECT_GT(under, 400U);
  EXPECT_LT(under, 800U);
  RadarSimConfig no_under = cfg;
  no_under.under_vehicle_probability = 0.0;
  for (const ClusterTruth& t : Simulate(no_under, {Car(15, 0), low}, 500).truth) EXPECT_NE(t.box, 1);
  // A tall pole behind the car is seen over it, every time it is detected.
  const Cycles tall = Simulate(no_under, {Car(15, 0), Pole(30, 0, 20.0)}, 500);
  std::size_t seen = 0;
  for (const ClusterTruth& t : tall.truth) seen += t.box == 1;
  EXPECT_GT(seen, 450U);
}

TEST(RadarSim, MultipathGhostIsTheCarMirroredInTheFacade) {
  // Facade along y = 6 (its face at y = 5), a car at (20, 2): the ghost appears near (20, 8) behind it.
  RadarSimConfig cfg = Quiet();
  cfg.ghost_probability = 1.0;
  const Cycles run = Simulate(cfg, {Wall(20, 8, 30, 3), Car(20, 2)}, 300);
  std::size_t ghosts = 0;
  for (std::size_t i = 0; i < run.all.size(); ++i) {
    if (run.truth[i].source != ClusterSource::kGhost) continue;
    ++ghosts;
    EXPECT_GT(run.all[i].y_m, 5.0F);
  }
  EXPECT_GT(ghosts, 100U);
}

TEST(RadarSim, ClutterIsPoissonAndMostlyFlagged) {
  RadarSimConfig cfg;
  cfg.ghost_probability = 0.0;
  const Cycles run = Simulate(cfg, {}, 2000);
  EXPECT_NEAR(static_cast<double>(run.all.size()) / 2000.0, cfg.clutter_per_cycle, 0.5);
  std::size_t valid = 0;
  for (const RadarDetection& d : run.all) valid += d.invalid_state == 0 && d.ambig_state == 3;
  EXPECT_LT(static_cast<double>(valid) / static_cast<double>(run.all.size()), 0.4);
}

TEST(RadarSim, SameSeedSameClusters) {
  RadarSimConfig cfg;
  const std::vector<Box> world = {Wall(25, 0, 1, 10), Car(12, 4), Pole(30, -10)};
  const Cycles a = Simulate(cfg, world, 50, RadarPose{}, {}, 11), b = Simulate(cfg, world, 50, RadarPose{}, {}, 11);
  const Cycles c = Simulate(cfg, world, 50, RadarPose{}, {}, 12);
  ASSERT_EQ(a.all.size(), b.all.size());
  for (std::size_t i = 0; i < a.all.size(); ++i) {
    EXPECT_EQ(a.all[i].x_m, b.all[i].x_m);
    EXPECT_EQ(a.all[i].rcs_dbsm, b.all[i].rcs_dbsm);
    EXPECT_EQ(a.all[i].invalid_state, b.all[i].invalid_state);
  }
  EXPECT_FALSE(a.all.size() == c.all.size() && a.all.front().x_m == c.all.front().x_m &&
               a.all.back().y_m == c.all.back().y_m);
}

TEST(SimWorld, RayFootprintByHand) {
  Box b;  // 2 × 1 m box at (5, 0)
  b.center = {5, 0};
  b.half_length_m = 1.0;
  b.half_width_m = 0.5;
  double t0 = 0, t1 = 0;
  ASSERT_TRUE(RayFootprint({0, 0}, {1, 0}, b, t0, t1));
  EXPECT_DOUBLE_EQ(t0, 4.0);
  EXPECT_DOUBLE_EQ(t1, 6.0);
  EXPECT_FALSE(RayFootprint({0, 0}, {-1, 0}, b, t0, t1));
  EXPECT_FALSE(RayFootprint({0, 0.6}, {1, 0}, b, t0, t1));
  b.yaw_rad = M_PI / 2;  // now 1 m along x, 2 m along y
  ASSERT_TRUE(RayFootprint({0, 0}, {1, 0}, b, t0, t1));
  EXPECT_NEAR(t0, 4.5, 1e-12);
  EXPECT_NEAR(t1, 5.5, 1e-12);
  ASSERT_TRUE(RayFootprint({5, 0}, {0, 1}, b, t0, t1));  // from inside
  EXPECT_DOUBLE_EQ(t0, 0.0);
  EXPECT_NEAR(t1, 1.0, 1e-12);
}

}  // namespace
}  // namespace parmg::sim
