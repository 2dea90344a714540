// SPDX-License-Identifier: BSD-3-Clause
// The mapping pipeline: Bayesian layers, forgetting, fusion, lossless motion compensation, bad input.
#include "parmg/mapping/mapper.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "engine_support.hpp"
#include "parmg/core/error.hpp"

namespace parmg::test {
namespace {

constexpr std::int64_t kCycleUs = 1'000'000 / 13;  // one 13 Hz radar cycle

Mapper OneSensor(const MapperConfig& config, std::shared_ptr<const SensorModel> model) {
  return Mapper(config, {SensorSetup{"R", Eigen::Isometry3d::Identity(), std::move(model)}});
}

TEST(Layers, ClampIsReachedAfterNIdenticalUpdatesAndNeverExceeded) {
  Mapper mapper = OneSensor(TestConfig(0.05, 40.0), SimpleIsm(0.5, 1.0));
  const float hit = static_cast<float>(Logit(0.7));
  const double r_free = 10.0;
  const double free_centre = (std::floor(r_free / 0.05) + 0.5) * 0.05;
  const auto miss = static_cast<float>(Logit(0.5 - 0.15 * std::exp(-free_centre / 25.0)));
  const int n_hit = static_cast<int>(std::ceil(7.0F / hit));     // 9
  const int n_miss = static_cast<int>(std::ceil(-7.0F / miss));  // 18
  for (int n = 1; n <= 30; ++n) {
    mapper.Integrate(Scan("R", n * kCycleUs, {Polar(20.0, 0.0)}), Eigen::Isometry3d::Identity());
    const float occupied = LogOddsAt(mapper, 20.0, 0.0);
    const float empty = LogOddsAt(mapper, r_free, 0.0);
    EXPECT_NEAR(occupied, std::min(n * hit, 7.0F), 1e-4) << n;
    EXPECT_LE(occupied, 7.0F);
    EXPECT_NEAR(empty, std::max(n * miss, -7.0F), 0.01) << n;
    EXPECT_GE(empty, -7.0F);
    if (n == n_hit) {
      EXPECT_EQ(occupied, 7.0F);
    }
    if (n == n_hit - 1) {
      EXPECT_LT(occupied, 7.0F);
    }
    if (n >= n_miss) {
      EXPECT_EQ(empty, -7.0F) << n;
    }
  }
}

TEST(Layers, DynamicMarkFadesToTenPercentInThreeCyclesThenReturnsToUnknown) {
  MapperConfig config = TestConfig(0.05, 40.0);
  config.dynamic_tau_s = 3.0 / (13.0 * std::log(10.0));  // the thesis: exp(-3Δt/τ) = 0.1 at 13 Hz
  Mapper mapper = OneSensor(config, SimpleIsm(0.5, 1.0));
  RadarDetection moving = Polar(20.0, 0.0);
  moving.vx_comp_mps = 5.0F;
  ScanStats stats = mapper.Integrate(Scan("R", 0, {moving}), Eigen::Isometry3d::Identity());
  EXPECT_EQ(stats.dynamic_detections, 1U);
  const float start = DynamicAt(mapper, 20.0, 0.0);
  EXPECT_NEAR(start, Logit(0.7), 1e-5);
  EXPECT_EQ(StaticAt(mapper, 20.0, 0.0), 0.0F);  // dynamic evidence never enters the static layer
  EXPECT_LT(StaticAt(mapper, 10.0, 0.0), 0.0F);  // its beam frees the static layer

  for (int cycle = 1; cycle <= 3; ++cycle)
    mapper.Integrate(Scan("R", cycle * kCycleUs, {}), Eigen::Isometry3d::Identity());
  const float after3 = DynamicAt(mapper, 20.0, 0.0);
  EXPECT_GT(after3, 0.0F);
  EXPECT_LE(after3, 0.1F * start * (1.0F + 1e-5F));
  EXPECT_GE(after3, 0.099F * start);

  for (int cycle = 4; cycle <= 12; ++cycle)
    mapper.Integrate(Scan("R", cycle * kCycleUs, {}), Eigen::Isometry3d::Identity());
  EXPECT_EQ(DynamicAt(mapper, 20.0, 0.0), 0.0F);
  EXPECT_EQ(mapper.layers().active_dynamic_slots().size(), 0U);
  EgoGrid view;
  mapper.RenderEgoView(view);
  const std::int64_t c = view.size_cells / 2;
  EXPECT_EQ(view.at(c - 400, c), 0.5F);  // 20 m ahead of the reference view: unknown again
}

TEST(Layers, DynPropSplitUsesTheMovingClasses) {
  MapperConfig config = TestConfig(0.05, 40.0);
  config.split = DynamicSplit::kDynProp;
  Mapper mapper = OneSensor(config, SimpleIsm(0.5, 1.0));
  RadarDetection oncoming = Polar(20.0, 0.0);
  oncoming.dyn_prop = 2;
  RadarDetection stationary = Polar(20.0, 0.3);
  stationary.dyn_prop = 1;
  stationary.vx_comp_mps = 9.0F;  // ignored by this split
  EXPECT_EQ(mapper.Integrate(Scan("R", 0, {oncoming, stationary}), Eigen::Isometry3d::Identity()).dynamic_detections,
            1U);
}

// The options of docs/radar-ism.md ("Map quality") that act on the layers. A wall target at
// (10.05, 0.05) m, seen by a radar at the origin looking along +x, then detections behind it.
constexpr double kWallX = 10.05, kWallY = 0.05;

TEST(MapQualityOptions, DetectionsBehindASurelyOccupiedCellAreDropped) {
  for (const bool occlusion : {false, true}) {
    MapperConfig config = TestConfig(0.1, 60.0);
    config.occlusion_above = occlusion ? 1.0F : 0.0F;
    Mapper mapper = OneSensor(config, SimpleIsm(0.1, 0.5));  // penetrating: beams pass the wall
    std::int64_t t = 0;
    for (int i = 0; i < 5; ++i)
      mapper.Integrate(Scan("R", t += kCycleUs, {Polar(kWallX, 0.005)}), Eigen::Isometry3d::Identity());
    const float wall = StaticAt(mapper, kWallX, kWallY);
    ASSERT_NEAR(wall, 5 * Logit(0.7), 1e-4);  // five hits at the peak: surely occupied
    // A ghost 10 m behind the wall on its bearing, one 1 m behind it (within the 1.5 m margin: its
    // own surface), and one well off the bearing.
    const ScanStats stats =
        mapper.Integrate(Scan("R", t += kCycleUs, {Polar(20.05, 0.005), Polar(11.05, 0.005), Polar(20.0, 0.5)}),
                         Eigen::Isometry3d::Identity());
    EXPECT_EQ(stats.occluded_detections, occlusion ? 1U : 0U);
    EXPECT_EQ(stats.detections_kept, occlusion ? 2U : 3U);
    EXPECT_GT(StaticAt(mapper, 20.0 * std::cos(0.5), 20.0 * std::sin(0.5)), 0.0F);
    if (occlusion) {
      EXPECT_EQ(StaticAt(mapper, 20.05, 0.05), 0.0F);  // the ghost left no mark
      EXPECT_EQ(StaticAt(mapper, 15.05, 0.05), 0.0F);  // nor freed what lies behind the wall
    } else {
      EXPECT_GT(StaticAt(mapper, 20.05, 0.05), 0.0F);
      EXPECT_LT(StaticAt(mapper, 15.05, 0.05), 0.0F);
    }
  }
}

TEST(MapQualityOptions, AHitOfThisFrameGetsNoFreeUpdateFromAnotherRadar) {
  // Two radars on one mount: A sees the wall, B 10 ms later sees a target behind it in line of
  // sight... of B only (no detection of the wall in B's scan), so B's beam runs through the wall.
  for (const std::int64_t gap_us : {10'000, 100'000}) {
    for (const bool priority : {false, true}) {
      MapperConfig config = TestConfig(0.1, 60.0);
      config.hit_priority_s = priority ? 0.05 : 0.0;
      const auto model = SimpleIsm(0.1, 0.5);
      Mapper mapper(config, {SensorSetup{"A", Eigen::Isometry3d::Identity(), model},
                             SensorSetup{"B", Eigen::Isometry3d::Identity(), model}});
      mapper.Integrate(Scan("A", 0, {Polar(kWallX, 0.005)}), Eigen::Isometry3d::Identity());
      const float hit = StaticAt(mapper, kWallX, kWallY);
      mapper.Integrate(Scan("B", gap_us, {Polar(20.05, 0.005)}), Eigen::Isometry3d::Identity());
      const float after = StaticAt(mapper, kWallX, kWallY);
      if (priority && gap_us < 50'000) {
        EXPECT_EQ(after, hit);
      } else {
        EXPECT_LT(after, hit) << gap_us << " " << priority;
      }
    }
  }
}

TEST(MapQualityOptions, HitPriorityCountsFromTheLatestHit) {
  // A hits the wall at 0 and 40 ms, B's beam crosses it at 70 ms: 30 ms after the latest hit,
  // inside a 50 ms window (70 ms after the first would be outside).
  MapperConfig config = TestConfig(0.1, 60.0);
  config.hit_priority_s = 0.05;
  const auto model = SimpleIsm(0.1, 0.5);
  Mapper mapper(config, {SensorSetup{"A", Eigen::Isometry3d::Identity(), model},
                         SensorSetup{"B", Eigen::Isometry3d::Identity(), model}});
  mapper.Integrate(Scan("A", 0, {Polar(kWallX, 0.005)}), Eigen::Isometry3d::Identity());
  mapper.Integrate(Scan("A", 40'000, {Polar(kWallX, 0.005)}), Eigen::Isometry3d::Identity());
  const float hit = StaticAt(mapper, kWallX, kWallY);
  mapper.Integrate(Scan("B", 70'000, {Polar(20.05, 0.005)}), Eigen::Isometry3d::Identity());
  EXPECT_EQ(StaticAt(mapper, kWallX, kWallY), hit);
  mapper.Integrate(Scan("B", 150'000, {Polar(20.05, 0.005)}), Eigen::Isometry3d::Identity());
  EXPECT_LT(StaticAt(mapper, kWallX, kWallY), hit);  // 110 ms after the latest hit
}

TEST(MapQualityOptions, TheShieldLimitsWhatOneScanOfFreeEvidenceTakesFromASureCell) {
  for (const bool shield : {false, true}) {
    MapperConfig config = TestConfig(0.1, 60.0);
    config.shield_above = shield ? 2.0F : 0.0F;
    config.shield_max_drop = 0.3F;
    Mapper mapper = OneSensor(config, SimpleIsm(0.1, 0.5));
    std::int64_t t = 0;
    for (int i = 0; i < 5; ++i)
      mapper.Integrate(Scan("R", t += kCycleUs, {Polar(kWallX, 0.005)}), Eigen::Isometry3d::Identity());
    const float before = StaticAt(mapper, kWallX, kWallY);
    mapper.Integrate(Scan("R", t += kCycleUs, {Polar(20.05, 0.005)}), Eigen::Isometry3d::Identity());
    const float after = StaticAt(mapper, kWallX, kWallY);
    // The free evidence at 10 m: logit(0.5 - 0.15 exp(-r / 25)) ≈ -0.41, in the wall's range bin.
    const double r = (std::floor(std::hypot(kWallX, kWallY) / 0.05) + 0.5) * 0.05;
    const double free_lo = Logit(0.5 - 0.15 * std::exp(-r / 25.0));
    if (shield) {
      EXPECT_NEAR(after, before - 0.3F, 1e-5);
    } else {
      EXPECT_NEAR(after, before + free_lo, 2e-3);
    }
  }
}

TEST(Fusion, TwoRadarsSeeingTheSameWorldPointPutItInTheSameCell) {
  const Eigen::Isometry3d ego = Pose2D(10.0, 5.0, 20.0 * M_PI / 180.0);
  const Eigen::Isometry3d mount_a = Pose2D(1.0, 0.5, 30.0 * M_PI / 180.0, 0.5);
  const Eigen::Isometry3d mount_b = Pose2D(-0.5, -1.0, -45.0 * M_PI / 180.0, 0.7);
  const Eigen::Vector3d world_point(24.3, 21.7, 0.5);
  MapperConfig config = TestConfig(0.125, 60.0);
  const auto model = SimpleIsm(0.1, 0.3);
  for (const double res : {0.125, 0.25, 1.0}) {
    config.resolution_m = res;
    std::array<std::pair<std::int64_t, std::int64_t>, 2> peaks{};
    for (int which = 0; which < 2; ++which) {
      const Eigen::Isometry3d mount = which == 0 ? mount_a : mount_b;
      Mapper mapper(config, {SensorSetup{"S", mount, model}});
      const Eigen::Vector3d in_sensor = (ego * mount).inverse() * world_point;
      RadarDetection d = Polar(std::hypot(in_sensor.x(), in_sensor.y()), std::atan2(in_sensor.y(), in_sensor.x()));
      mapper.Integrate(Scan("S", 0, {d}), ego);
      float best = -1.0F;
      const ScrollingLayers& l = mapper.layers();
      for (std::int64_t gy = l.origin_y(); gy < l.origin_y() + l.side_cells(); ++gy) {
        for (std::int64_t gx = l.origin_x(); gx < l.origin_x() + l.side_cells(); ++gx) {
          const float v = l.static_layer()[l.Slot(gx, gy)];
          if (v > best) {
            best = v;
            peaks[which] = {gx, gy};
          }
        }
      }
    }
    EXPECT_EQ(peaks[0], peaks[1]) << res;
    EXPECT_EQ(peaks[0].first, static_cast<std::int64_t>(std::floor(world_point.x() / res))) << res;
    EXPECT_EQ(peaks[0].second, static_cast<std::int64_t>(std::floor(world_point.y() / res))) << res;
  }
}

TEST(Fusion, EachScanUsesItsOwnPose) {
  // Two radars 40 ms apart while driving 15 m/s: each detection lands where it was seen.
  const auto model = SimpleIsm(0.1, 0.3);
  Mapper mapper(TestConfig(0.125, 60.0), {SensorSetup{"F", Eigen::Isometry3d::Identity(), model},
                                          SensorSetup{"L", Pose2D(0, 0, M_PI / 2), model}});
  mapper.Integrate(Scan("F", 0, {Polar(10.0, 0.0)}), Pose2D(0.0, 0.0, 0.0));
  mapper.Integrate(Scan("L", 40'000, {Polar(10.0, 0.0)}), Pose2D(0.6, 0.0, 0.0));
  EXPECT_NEAR(LogOddsAt(mapper, 10.0, 0.0), Logit(0.7), 1e-5);
  EXPECT_NEAR(LogOddsAt(mapper, 0.6, 10.0), Logit(0.7), 1e-5);
}

// ---- Lossless motion compensation --------------------------------------------------------------

constexpr double kArcRadius = 100.0 / (M_PI / 2.0);  // 100 m of arc turning 90°
const Eigen::Vector2d kTarget(0.0, kArcRadius);      // the centre of the arc

// Ego pose at step i of n along the arc (heading φ), or fixed at the start.
Eigen::Isometry3d ArcPose(int i, int n, bool moving) {
  const double phi = moving ? (M_PI / 2.0) * i / (n - 1) : 0.0;
  return Pose2D(kTarget.x() + kArcRadius * std::sin(phi), kTarget.y() - kArcRadius * std::cos(phi), phi);
}

// The left radar sees the target at azimuth 0, range R, every scan; σ_r = R·σ_θ makes the
// footprint round, so any growth comes from the map, not from viewing angles.
std::shared_ptr<const SensorModel> ArcModel() {
  return SimpleIsm(0.33, 0.33 / kArcRadius * 180.0 / M_PI);
}
const Eigen::Isometry3d kLeftMount = Pose2D(0.0, 0.0, M_PI / 2.0);
constexpr double kArcResolution = 0.25;
const float kOccupied = static_cast<float>(Logit(0.55));

struct Footprint {
  int occupied_cells = 0;
  Eigen::Vector2d peak;
};

// Occupied cells within 3 m of the target, and their log-odds-weighted centroid (several cells
// reach the clamp, so an arg-max would be arbitrary).
template <typename LogOdds>
Footprint Measure(LogOdds&& log_odds_at) {
  Footprint f;
  Eigen::Vector2d weighted = Eigen::Vector2d::Zero();
  double total = 0.0;
  for (double x = kTarget.x() - 3.0; x < kTarget.x() + 3.0; x += kArcResolution) {
    for (double y = kTarget.y() - 3.0; y < kTarget.y() + 3.0; y += kArcResolution) {
      const Eigen::Vector2d centre((std::floor(x / kArcResolution) + 0.5) * kArcResolution,
                                   (std::floor(y / kArcResolution) + 0.5) * kArcResolution);
      const float v = log_odds_at(centre);
      if (v > kOccupied) {
        ++f.occupied_cells;
        weighted += v * centre;
        total += v;
      }
    }
  }
  f.peak = total > 0.0 ? Eigen::Vector2d(weighted / total) : Eigen::Vector2d(1e9, 1e9);
  return f;
}

Footprint RunArc(bool moving, int scans) {
  Mapper mapper(TestConfig(kArcResolution, 150.0), {SensorSetup{"L", kLeftMount, ArcModel()}});
  for (int i = 0; i < scans; ++i) {
    mapper.Integrate(Scan("L", i * kCycleUs, {Polar(kArcRadius, 0.0)}), ArcPose(i, scans, moving));
  }
  return Measure([&](const Eigen::Vector2d& p) { return LogOddsAt(mapper, p.x(), p.y()); });
}

// The thesis's way (eq. 4.18-4.20): an ego-centred grid re-sampled (bilinearly) into each new
// pose before the scan is added. Same model, same rasteriser; only the bookkeeping differs.
Footprint RunArcResampling(int scans) {
  const auto model = ArcModel();
  const std::int64_t side = 600;
  ScrollingLayers grid(kArcResolution, side);  // never scrolled: the ego frame itself
  std::vector<float> previous(static_cast<std::size_t>(side * side));
  PolarRasterizer rasterizer(model->Grid());
  PolarEvidence evidence;
  RadarScan scan = Scan("L", 0, {Polar(kArcRadius, 0.0)});
  const std::vector<std::uint8_t> is_dynamic(1, 0);
  Eigen::Isometry3d last = ArcPose(0, scans, true);
  auto cell_value = [&](const std::vector<float>& layer, std::int64_t gx, std::int64_t gy) {
    return grid.Contains(gx, gy) ? layer[grid.Slot(gx, gy)] : 0.0F;
  };
  for (int i = 0; i < scans; ++i) {
    const Eigen::Isometry3d pose = ArcPose(i, scans, true);
    const Eigen::Isometry3d old_from_new = last.inverse() * pose;
    std::copy(grid.static_layer(), grid.static_layer() + side * side, previous.begin());
    for (std::int64_t gy = grid.origin_y(); gy < grid.origin_y() + side; ++gy) {
      for (std::int64_t gx = grid.origin_x(); gx < grid.origin_x() + side; ++gx) {
        const Eigen::Vector3d p =
            old_from_new * Eigen::Vector3d((gx + 0.5) * kArcResolution, (gy + 0.5) * kArcResolution, 0);
        const double fx = p.x() / kArcResolution - 0.5, fy = p.y() / kArcResolution - 0.5;
        const auto x0 = static_cast<std::int64_t>(std::floor(fx)), y0 = static_cast<std::int64_t>(std::floor(fy));
        const auto ax = static_cast<float>(fx - x0), ay = static_cast<float>(fy - y0);
        grid.static_layer()[grid.Slot(gx, gy)] =
            (1 - ay) * ((1 - ax) * cell_value(previous, x0, y0) + ax * cell_value(previous, x0 + 1, y0)) +
            ay * ((1 - ax) * cell_value(previous, x0, y0 + 1) + ax * cell_value(previous, x0 + 1, y0 + 1));
      }
    }
    evidence.Reset(model->Grid());
    model->Evaluate(scan, is_dynamic, evidence);
    rasterizer.Apply(evidence, SensorPose2D{0.0, 0.0, M_PI / 2.0}, grid, 7.0F);
    last = pose;
  }
  // Read it back in the world frame through the last ego pose.
  const Eigen::Isometry3d ego_from_world = last.inverse();
  return Measure([&](const Eigen::Vector2d& world) {
    const Eigen::Vector3d e = ego_from_world * Eigen::Vector3d(world.x(), world.y(), 0.0);
    return cell_value(std::vector<float>(grid.static_layer(), grid.static_layer() + side * side),
                      static_cast<std::int64_t>(std::floor(e.x() / kArcResolution)),
                      static_cast<std::int64_t>(std::floor(e.y() / kArcResolution)));
  });
}

TEST(MotionCompensation, StaticTargetKeepsItsFootprintOver100mAnd90Degrees) {
  const int scans = 200;
  const Footprint still = RunArc(false, scans);
  const Footprint moving = RunArc(true, scans);
  ASSERT_GT(still.occupied_cells, 4);
  const double ratio = static_cast<double>(moving.occupied_cells) / still.occupied_cells;
  RecordProperty("occupied_cells_stationary", still.occupied_cells);
  RecordProperty("occupied_cells_moving", moving.occupied_cells);
  EXPECT_LE(ratio, 1.2) << still.occupied_cells << " -> " << moving.occupied_cells;
  EXPECT_GE(ratio, 1.0 / 1.2) << still.occupied_cells << " -> " << moving.occupied_cells;
  const double cell_error = (moving.peak - kTarget).cwiseAbs().maxCoeff() / kArcResolution;
  EXPECT_LE(cell_error, 1.0) << moving.peak.transpose();
}

TEST(MotionCompensation, ResamplingEveryFrameAsInTheThesisFailsTheSameCheck) {
  const int scans = 200;
  const Footprint still = RunArc(false, scans);
  const Footprint resampled = RunArcResampling(scans);
  const double ratio = static_cast<double>(resampled.occupied_cells) / still.occupied_cells;
  const double cell_error = (resampled.peak - kTarget).cwiseAbs().maxCoeff() / kArcResolution;
  std::printf("re-sampling every frame: %d occupied cells vs %d stationary (ratio %.2f), peak %.1f cells off\n",
              resampled.occupied_cells, still.occupied_cells, ratio, cell_error);
  EXPECT_TRUE(ratio > 1.2 || ratio < 1.0 / 1.2 || cell_error > 1.0)
      << "re-sampling kept the footprint: ratio " << ratio << ", peak " << cell_error << " cells off";
}

// ---- Bad input ------------------------------------------------------------------------------------

TEST(MapperBadInput, TimestampsGoingBackwardsAreRefused) {
  Mapper mapper = OneSensor(TestConfig(0.25, 40.0), SimpleIsm(0.5, 1.0));
  mapper.Integrate(Scan("R", 1000, {Polar(10, 0)}), Eigen::Isometry3d::Identity());
  mapper.Integrate(Scan("R", 1000, {Polar(10, 0)}), Eigen::Isometry3d::Identity());  // equal is fine
  try {
    mapper.Integrate(Scan("R", 999, {Polar(10, 0)}), Eigen::Isometry3d::Identity());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scan at 999 us is older than the last integrated scan at 1000 us"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(mapper.Integrate(Scan("X", 2000, {}), Eigen::Isometry3d::Identity()), InputError);
}

TEST(MapperBadInput, NonFiniteDetectionsAreDroppedAndEmptyScansChangeNothing) {
  Mapper mapper = OneSensor(TestConfig(0.25, 40.0), SimpleIsm(0.5, 1.0));
  RadarDetection nan = Polar(10, 0);
  nan.x_m = std::numeric_limits<float>::quiet_NaN();
  RadarDetection inf = Polar(10, 0);
  inf.rcs_dbsm = std::numeric_limits<float>::infinity();
  const ScanStats stats = mapper.Integrate(Scan("R", 0, {nan, inf}), Eigen::Isometry3d::Identity());
  EXPECT_EQ(stats.filter.non_finite, 2U);
  EXPECT_EQ(stats.free_cells + stats.occupied_cells, 0U);
  mapper.Integrate(Scan("R", 1, {}), Eigen::Isometry3d::Identity());
  const ScrollingLayers& l = mapper.layers();
  double sum = 0.0;
  for (std::int64_t i = 0; i < l.side_cells() * l.side_cells(); ++i) sum += std::abs(l.static_layer()[i]);
  EXPECT_EQ(sum, 0.0);
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(mapper.Integrate(Scan("R", 2, {}), bad), InputError);
}

TEST(MotionCompensation, TheWindowScrollsInStepsAndKeepsTheViewInside) {
  // 0.25 m cells, 16-cell steps: driving 3.9 m (15.6 cells) scrolls nothing, 4 m scrolls 16
  // columns at once; the window is 2 x 16 cells larger than the rotated ego view needs.
  MapperConfig config = TestConfig(0.25, 40.0);
  ASSERT_EQ(config.scroll_step_cells, 16);
  Mapper mapper = OneSensor(config, SimpleIsm(0.5, 1.0));
  const std::int64_t side = mapper.layers().side_cells();
  EXPECT_EQ(side, static_cast<std::int64_t>(std::ceil(161 * std::sqrt(2.0))) + 2 * 2 + 2 * 16);
  mapper.Integrate(Scan("R", 0, {Polar(10.0, 0)}), Pose2D(0.1, 0.1, 0.0));
  const std::int64_t x0 = mapper.layers().origin_x();
  std::size_t scrolled = 0;
  for (int i = 1; i <= 38; ++i) {  // 0.1 m per scan up to 3.9 m (cell 15)
    scrolled +=
        mapper.Integrate(Scan("R", i, {Polar(10.0 - 0.1 * i, 0)}), Pose2D(0.1 + 0.1 * i, 0.1, 0.0)).cells_scrolled;
  }
  EXPECT_EQ(scrolled, 0U);
  EXPECT_EQ(mapper.layers().origin_x(), x0);
  const ScanStats step = mapper.Integrate(Scan("R", 39, {Polar(6.0, 0)}), Pose2D(4.1, 0.1, 0.0));  // cell 16
  EXPECT_EQ(step.cells_scrolled, static_cast<std::size_t>(16 * side));
  EXPECT_EQ(mapper.layers().origin_x(), x0 + 16);
  // The target, seen from all 40 poses at x = 10.1 m, keeps its place across the step.
  EXPECT_GT(LogOddsAt(mapper, 10.1, 0.1), 1.0F);
  EXPECT_EQ(LogOddsAt(mapper, 12.1, 0.1), 0.0F);
}

TEST(MapperBadInput, APoseJumpLargerThanTheGridRestartsTheMap) {
  Mapper mapper = OneSensor(TestConfig(0.25, 40.0), SimpleIsm(0.5, 1.0));
  mapper.Integrate(Scan("R", 0, {Polar(10, 0)}), Eigen::Isometry3d::Identity());
  EXPECT_GT(LogOddsAt(mapper, 10, 0), 0.0F);
  const ScanStats jump = mapper.Integrate(Scan("R", 1, {}), Pose2D(5000, 0, 0));
  EXPECT_EQ(jump.cells_scrolled, static_cast<std::size_t>(mapper.layers().side_cells() * mapper.layers().side_cells()));
  mapper.Integrate(Scan("R", 2, {}), Eigen::Isometry3d::Identity());  // back: nothing survived
  EXPECT_EQ(LogOddsAt(mapper, 10, 0), 0.0F);
}

TEST(MapperBadInput, BadConfigNamesTheKey) {
  const auto model = SimpleIsm(0.5, 1.0);
  auto expect_key = [&](MapperConfig config, const std::string& key) {
    try {
      OneSensor(config, model);
      ADD_FAILURE() << key << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(key + ":", 0), 0U) << e.what();
    }
  };
  {  // the evidential layer's keys
    MapperConfig c = TestConfig(0.25, 40.0);
    c.evidential = true;
    c.shield_above = 2.0F;
    expect_key(c, "layers.evidence");
    c.shield_above = 0.0F;
    c.hit_priority_s = 0.1;
    expect_key(c, "layers.evidence");
    c = TestConfig(0.25, 40.0);
    c.free_discount_log_odds = 0.0F;
    expect_key(c, "layers.free_discount_log_odds");
    c = TestConfig(0.25, 40.0);
    c.negative_stop_above = 7.5F;  // above the limit, 7
    expect_key(c, "layers.negative_stop_above_log_odds");
    c = TestConfig(0.25, 40.0);
    c.negative_stop_margin_m = -1.0;
    expect_key(c, "layers.negative_stop_margin_m");
  }
  for (const double bad : {0.0, -0.25, std::numeric_limits<double>::quiet_NaN()}) {
    MapperConfig c = TestConfig(0.25, 40.0);
    c.resolution_m = bad;
    expect_key(c, "grid.resolution_m");
    c = TestConfig(0.25, 40.0);
    c.dynamic_tau_s = bad;
    expect_key(c, "layers.dynamic_tau_s");
    c = TestConfig(0.25, 40.0);
    c.edge_m = bad;
    expect_key(c, "grid.edge_m");
  }
  MapperConfig step = TestConfig(0.25, 40.0);
  step.scroll_step_cells = -1;
  expect_key(step, "grid.scroll_step_cells");
  step.scroll_step_cells = 0;  // 0: re-centre at every scan, as before stepped scrolling
  EXPECT_NO_THROW(OneSensor(step, model));
  MapperConfig huge = TestConfig(0.01, 100.0);  // 10001² cells, a 14 k window: gigabytes
  expect_key(huge, "grid.memory_limit_mb");
  huge.memory_limit_mb = 1e6;
  huge.resolution_m = 0.5;
  EXPECT_NO_THROW(OneSensor(huge, model));
}

// A model that returns non-finite evidence must not reach the map.
class NanModel final : public SensorModel {
 public:
  PolarGrid Grid() const override { return grid_; }
  void Evaluate(const RadarScan&, const std::vector<std::uint8_t>&, PolarEvidence& out) const override {
    out.free_los_log_odds[0] = std::numeric_limits<float>::quiet_NaN();
  }
  PolarGrid grid_{-0.5F, 0.01F, 100, 0.1F, 100};
};

TEST(MapperBadInput, NonFiniteModelEvidenceIsAnError) {
  Mapper mapper(TestConfig(0.25, 40.0), {SensorSetup{"R", Eigen::Isometry3d::Identity(), std::make_shared<NanModel>(),
                                                     "model 'nan' from /x/libparmg_nan.so"}});
  try {
    mapper.Integrate(Scan("R", 0, {Polar(5, 0)}), Eigen::Isometry3d::Identity());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sensor R (model 'nan' from /x/libparmg_nan.so): model evidence has a "
                                         "non-finite free log-odds at range bin 0"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace parmg::test
