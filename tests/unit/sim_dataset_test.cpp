// SPDX-License-Identifier: BSD-3-Clause
// The simulated dataset: nuScenes layout, determinism, ground truth consistent with what the
// sensors saw, and the calibration against the thesis and the three real sweeps.
#include "parmg/sim/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "files.hpp"
#include "parmg/core/error.hpp"
#include "parmg/core/radar_filter.hpp"
#include "parmg/io/ground_truth.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/io/radar_pcd.hpp"
#include "parmg/sim/street_scene.hpp"
#include "temp_dir.hpp"

namespace parmg::sim {
namespace {

namespace fs = std::filesystem;

using test::Slurp;

nlohmann::json Table(const fs::path& root, const std::string& name) {
  std::ifstream in(root / "v1.0-mini" / (name + ".json"));
  return nlohmann::json::parse(in);
}

class SimDataset : public ::testing::Test {
 protected:
  SimulateOptions Options(const std::string& sub, double duration, bool lidar) const {
    SimulateOptions o;
    o.out = dir_ / sub;
    o.duration_s = duration;
    o.lidar = lidar;
    return o;
  }
  const test::TempDir tmp_{"sim", test::TempDir::Create::kNo};  // the simulator makes its folders
  const fs::path dir_ = tmp_.path();
};

TEST_F(SimDataset, NuScenesLayoutTablesAndFiles) {
  const SimulateOptions opt = Options("a", 4.0, true);
  const auto scenes = SimulateDataset(opt);
  ASSERT_EQ(scenes.size(), 1U);
  const SimulatedScene& s = scenes[0];
  // 13 Hz radars and a 20 Hz LiDAR for 4 s; samples at 2 Hz.
  EXPECT_NEAR(static_cast<double>(s.radar_sweeps), 5 * 13 * 4, 5);
  EXPECT_EQ(s.lidar_sweeps, 80U);
  EXPECT_EQ(s.samples, 8U);
  const auto sample_data = Table(opt.out, "sample_data");
  const auto calibrated = Table(opt.out, "calibrated_sensor");
  const auto sensors = Table(opt.out, "sensor");
  std::map<std::string, std::string> channel_of_calib, channel_of_sensor;
  for (const auto& r : sensors) channel_of_sensor[r["token"]] = r["channel"];
  for (const auto& r : calibrated) channel_of_calib[r["token"]] = channel_of_sensor.at(r["sensor_token"]);
  std::map<std::string, int> key_frames, files;
  for (const auto& r : sample_data) {
    const std::string channel = channel_of_calib.at(r["calibrated_sensor_token"]);
    const fs::path file = opt.out / r["filename"].get<std::string>();
    ASSERT_TRUE(fs::is_regular_file(file)) << file;
    EXPECT_EQ(r["filename"].get<std::string>().rfind(r["is_key_frame"].get<bool>() ? "samples/" : "sweeps/", 0), 0U);
    key_frames[channel] += r["is_key_frame"].get<bool>();
    ++files[channel];
    if (channel == "LIDAR_TOP") {
      const auto bytes = fs::file_size(file);
      EXPECT_EQ(bytes % 20, 0U);
      EXPECT_GT(bytes / 20, 10000U);  // HDL-32E-like: tens of thousands of returns
      EXPECT_LT(bytes / 20, 36000U);
    } else {
      const RadarPcd pcd = ReadRadarPcd(file);
      const std::size_t n = pcd.empty_by_nan_marker ? 1 : pcd.detections.size();
      EXPECT_LE(pcd.detections.size(), 125U);
      EXPECT_EQ(pcd.file_bytes, 4096 + 43 * n) << file;  // the real files' padding
      EXPECT_TRUE(pcd.trailing_bytes_all_zero);
      const auto name = ParseNuScenesFileName(file.filename().string());
      ASSERT_TRUE(name);
      EXPECT_EQ(name->channel, channel);
      EXPECT_EQ(name->stamp_us, r["timestamp"].get<std::int64_t>());
    }
  }
  EXPECT_EQ(files.size(), 6U);
  for (const auto& [channel, n] : key_frames) EXPECT_EQ(n, 8) << channel;  // one per sample
  // Our own reader walks it as a nuScenes dataroot.
  const NuScenesDataset data(opt.out);
  ASSERT_EQ(data.SceneNames(), std::vector<std::string>{"scene-0001"});
  const NuScenesScene scene = data.Scene("scene-0001");
  EXPECT_EQ(scene.sweeps.size(), s.radar_sweeps);
  // Annotations chain per instance and carry counts of the points that hit them.
  const auto anns = Table(opt.out, "sample_annotation");
  EXPECT_EQ(anns.size(), s.annotations);
  std::size_t with_lidar = 0;
  for (const auto& a : anns) with_lidar += a["num_lidar_pts"].get<int>() > 0;
  EXPECT_GT(with_lidar, anns.size() / 3);
}

TEST_F(SimDataset, DeterministicForASeed) {
  auto digest = [](const fs::path& root) {
    std::map<std::string, std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(root))
      if (e.is_regular_file()) out[fs::relative(e.path(), root).string()] = Slurp(e.path());
    return out;
  };
  SimulateOptions a = Options("a", 2.0, true), b = Options("b", 2.0, true), c = Options("c", 2.0, true);
  c.seed = 2;
  SimulateDataset(a);
  SimulateDataset(b);
  SimulateDataset(c);
  const auto da = digest(a.out), db = digest(b.out), dc = digest(c.out);
  EXPECT_GT(da.size(), 150U);
  EXPECT_TRUE(da == db);
  EXPECT_FALSE(da == dc);
}

TEST_F(SimDataset, RefusesToOverwriteADatasetUnlessForced) {
  SimulateOptions opt = Options("a", 1.0, false);
  SimulateDataset(opt);
  try {
    SimulateDataset(opt);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scene.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos) << e.what();
  }
  opt.force = true;
  EXPECT_NO_THROW(SimulateDataset(opt));
  SimulateOptions bad = Options("b", 0.0, false);
  EXPECT_THROW(SimulateDataset(bad), InputError);
  bad.duration_s = std::nan("");
  EXPECT_THROW(SimulateDataset(bad), InputError);
  bad.duration_s = 1.0;
  bad.scenes = 0;
  EXPECT_THROW(SimulateDataset(bad), InputError);
}

TEST_F(SimDataset, GroundTruthAgreesWithWhatTheSensorsSaw) {
  const SimulateOptions opt = Options("a", 3.0, true);
  SimulateDataset(opt);
  const GroundTruth gt(opt.out / "parmg_ground_truth" / "scene-0001");
  EXPECT_GT(gt.tracks(), 5U);
  // The ego's path is free; LiDAR points above the ground lie on something the truth knows.
  const auto poses = Table(opt.out, "ego_pose");
  std::map<std::string, Eigen::Isometry3d> pose_of;
  for (const auto& p : poses) {
    const Eigen::Isometry3d pose = NuScenesPose(p["translation"], p["rotation"]);
    EXPECT_FALSE(gt.raster().OccupiedAt(pose.translation().x(), pose.translation().y()));
    pose_of[p["token"]] = pose;
  }
  const auto calibrated = Table(opt.out, "calibrated_sensor");
  Eigen::Isometry3d ego_from_lidar;
  for (const auto& c : calibrated)
    if (std::abs(c["translation"][2].get<double>() - 1.84023) < 1e-6)
      ego_from_lidar = NuScenesPose(c["translation"], c["rotation"]);
  std::size_t above = 0, on_static = 0;
  for (const auto& r : Table(opt.out, "sample_data")) {
    const std::string file = r["filename"];
    if (file.find("LIDAR_TOP") == std::string::npos || !r["is_key_frame"].get<bool>()) continue;
    const std::string bytes = Slurp(opt.out / file);
    const auto* f = reinterpret_cast<const float*>(bytes.data());
    const Eigen::Isometry3d world_from_lidar = pose_of.at(r["ego_pose_token"]) * ego_from_lidar;
    for (std::size_t i = 0; i < bytes.size() / 20; i += 7) {
      const Eigen::Vector3d w = world_from_lidar * Eigen::Vector3d(f[5 * i], f[5 * i + 1], f[5 * i + 2]);
      EXPECT_GE(f[5 * i + 4], 0.0F);
      EXPECT_LE(f[5 * i + 4], 31.0F);
      if (w.z() < 0.3) continue;  // ground
      ++above;
      bool hit = false;
      for (double dx = -0.15; dx <= 0.15 && !hit; dx += 0.15)
        for (double dy = -0.15; dy <= 0.15 && !hit; dy += 0.15) hit = gt.raster().OccupiedAt(w.x() + dx, w.y() + dy);
      on_static += hit;
    }
  }
  ASSERT_GT(above, 2000U);
  // The rest hit moving cars and pedestrians (not in the static raster).
  EXPECT_GT(static_cast<double>(on_static) / static_cast<double>(above), 0.85);
}

TEST_F(SimDataset, CalibratedAgainstTheThesisAndTheRealSweeps) {
  // Thesis 5.1: 191.6 ± 47.7 kept points per fused five-radar frame up to 250 m, 122.6 ± 39.9
  // within 50 m. Three default scenes of 20 s land within 10 % of both means.
  SimulateOptions opt = Options("a", 20.0, false);
  opt.scenes = 3;
  const auto scenes = SimulateDataset(opt);
  double all = 0, near = 0, frames = 0;
  for (const SimulatedScene& s : scenes) {
    all += s.fused_kept_mean * s.fused_frames, near += s.fused_kept_50m_mean * s.fused_frames;
    frames += s.fused_frames;
  }
  EXPECT_NEAR(all / frames, 191.6, 19.2);
  EXPECT_NEAR(near / frames, 122.6, 12.3);

  // Per sweep, each real sweep's count, kept fraction, kept range median and 90th percentile,
  // and RCS median and 10-90 % spread lie within the 1st-99th percentiles of simulated sweeps.
  struct Stats {
    std::vector<double> count, kept_fraction, range_p50, range_p90, rcs_p50, rcs_spread;
  };
  const RadarFilter devkit([] {
    RadarFilterConfig c;
    c.max_range_m = 1e9;
    return c;
  }());
  auto add = [&](const RadarPcd& pcd, Stats& s) {
    std::vector<double> r, rcs;
    for (const RadarDetection& d : pcd.detections)
      if (devkit.Classify(d) == RadarRejectReason::kKept)
        r.push_back(std::hypot(d.x_m, d.y_m)), rcs.push_back(d.rcs_dbsm);
    if (r.size() < 5) return;
    auto pct = [](std::vector<double> v, double q) {
      std::sort(v.begin(), v.end());
      return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
    };
    s.count.push_back(static_cast<double>(pcd.detections.size()));
    s.kept_fraction.push_back(static_cast<double>(r.size()) / static_cast<double>(pcd.detections.size()));
    s.range_p50.push_back(pct(r, 0.5));
    s.range_p90.push_back(pct(r, 0.9));
    s.rcs_p50.push_back(pct(rcs, 0.5));
    s.rcs_spread.push_back(pct(rcs, 0.9) - pct(rcs, 0.1));
  };
  Stats sim, real;
  for (const auto& e : fs::recursive_directory_iterator(opt.out))
    if (e.path().extension() == ".pcd") add(ReadRadarPcd(e.path()), sim);
  for (const auto& e : fs::recursive_directory_iterator(fs::path(PARMG_FIXTURES_DIR) / "nuscenes_radar"))
    if (e.path().extension() == ".pcd") add(ReadRadarPcd(e.path()), real);
  ASSERT_EQ(real.count.size(), 3U);
  ASSERT_GT(sim.count.size(), 3000U);
  auto check = [](const char* what, std::vector<double> s, const std::vector<double>& r) {
    std::sort(s.begin(), s.end());
    const double lo = s[s.size() / 100], hi = s[s.size() - 1 - s.size() / 100];
    for (const double v : r)
      EXPECT_TRUE(v >= lo && v <= hi) << what << ": real " << v << " outside [" << lo << ", " << hi << "]";
  };
  check("count", sim.count, real.count);
  check("kept fraction", sim.kept_fraction, real.kept_fraction);
  check("kept range median", sim.range_p50, real.range_p50);
  check("kept range p90", sim.range_p90, real.range_p90);
  check("kept RCS median", sim.rcs_p50, real.rcs_p50);
  check("kept RCS 10-90 % spread", sim.rcs_spread, real.rcs_spread);
  EXPECT_LE(*std::max_element(sim.count.begin(), sim.count.end()), 125.0);
}

TEST(StreetWorld, TheEgoDrivesTurnsAndNeverTouchesAnObject) {
  for (std::uint64_t seed : {1, 2, 3, 4}) {
    const World w = MakeStreetWorld(seed);
    ASSERT_GT(w.statics.size(), 50U);
    double min_speed = 1e9, max_speed = 0, yaw_change = 0;
    for (std::size_t k = 1; k < w.ego.states.size(); ++k) {
      const PlanarState& s = w.ego.states[k];
      min_speed = std::min(min_speed, s.speed_mps), max_speed = std::max(max_speed, s.speed_mps);
      yaw_change = std::max(yaw_change, std::abs(std::remainder(s.yaw_rad - w.ego.states[0].yaw_rad, 2 * M_PI)));
      const double accel = (s.speed_mps - w.ego.states[k - 1].speed_mps) / w.ego.step_s;
      ASSERT_LE(accel, 1.5 + 1e-9);
      ASSERT_GE(accel, -2.0 - 1e-9);
      for (const Box& b : w.statics) ASSERT_FALSE(b.Contains({s.x_m, s.y_m})) << "seed " << seed << " t " << s.t_s;
    }
    EXPECT_NEAR(w.ego.duration_s(), 20.0, 0.011);
    EXPECT_GT(max_speed, 6.0) << seed;
    // Every scene reaches its first turn within 20 s (45-80 m ahead), so the heading changes.
    EXPECT_GT(yaw_change, M_PI / 4) << seed;
    if (min_speed < 0.05) SUCCEED() << "seed " << seed << " stops";
  }
}

}  // namespace
}  // namespace parmg::sim
