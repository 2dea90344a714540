// SPDX-License-Identifier: BSD-3-Clause
// One simulated scene: the sweeps' time line and key frames, every radar and LiDAR sweep simulated
// and written, the devkit-filter statistics, and the scene's log, calibration, sample, scene,
// sample_data and ego_pose rows (its annotations and ground truth: scene_truth.cpp).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>

#include <fmt/format.h>

#include "parmg/core/radar_filter.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/io/radar_pcd.hpp"
#include "simulate_tables.hpp"

namespace parmg::sim::detail {
namespace {

namespace fs = std::filesystem;

constexpr std::int64_t kEpochUs = 1700000000000000;  // 2023-11-14, the first scene's start
constexpr std::int64_t kSceneSpacingUs = 1000000000;

Eigen::Isometry3d EgoPose(const PlanarState& s) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(s.x_m, s.y_m, 0.0);
  pose.linear() = Eigen::AngleAxisd(s.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

void WriteLidarBin(const fs::path& path, const std::vector<float>& points) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(points.data()),
              static_cast<std::streamsize>(points.size() * sizeof(float)));
  });
}

double Mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}
double Sd(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = Mean(v);
  double s = 0.0;
  for (const double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

// The scene's log row and its map row (the ground-truth raster); returns the log's token.
std::string AddLogAndMap(const std::string& scene_name, const std::string& log_name, const SceneTokens& token,
                         Tables& tables) {
  const std::string log_token = token("log");
  tables.log.push_back({{"token", log_token},
                        {"logfile", log_name},
                        {"vehicle", "parmg-sim"},
                        {"date_captured", "2023-11-14"},
                        {"location", "parmg-sim-street"}});
  const std::string map_token = token("map");
  tables.map.push_back({{"token", map_token},
                        {"log_tokens", Json::array({log_token})},
                        {"category", "semantic_prior"},
                        {"filename", "parmg_ground_truth/" + scene_name + "/static.pgm"}});
  return log_token;
}

// Calibration of this log: a calibrated_sensor row per radar (and the LiDAR); returns their tokens by channel.
std::map<std::string, std::string> AddCalibrations(const std::vector<SimRadar>& radars, bool lidar,
                                                   const Eigen::Isometry3d& ego_from_lidar, const SceneTokens& token,
                                                   Tables& tables) {
  std::map<std::string, std::string> calib;
  auto add_calib = [&](const std::string& channel, const Eigen::Isometry3d& m) {
    calib[channel] = token("calibrated_sensor/" + channel);
    tables.calibrated_sensor.push_back({{"token", calib[channel]},
                                        {"sensor_token", tables.sensor_token.at(channel)},
                                        {"translation", Vec3(m.translation())},
                                        {"rotation", Quaternion(Eigen::Quaterniond(m.linear()))},
                                        {"camera_intrinsic", Json::array()}});
  };
  for (const SimRadar& r : radars) add_calib(r.channel, r.ego_from_sensor);
  if (lidar) add_calib("LIDAR_TOP", ego_from_lidar);
  return calib;
}

// Timestamps of all sweeps: every radar at its own random phase with jitter, the LiDAR at its
// period; sorted by time, then channel.
std::vector<SweepRecord> SweepTimeline(const SimulateOptions& opt, const std::vector<SimRadar>& radars, std::int64_t t0,
                                       std::int64_t duration_us, std::int64_t lidar_period, std::mt19937_64& rng) {
  std::vector<SweepRecord> sweeps;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double radar_period_us = 1e6 / opt.radar.cycle_hz;
  for (const SimRadar& r : radars) {
    const double phase = u01(rng) * radar_period_us;
    for (double t = phase; t < static_cast<double>(duration_us); t += radar_period_us) {
      const auto jitter = static_cast<std::int64_t>(std::llround((u01(rng) - 0.5) * 600.0));
      sweeps.push_back(
          SweepRecord{r.channel, t0 + static_cast<std::int64_t>(t) + jitter, "", "", false, 0, {}, {}, {}, {}, {}, {}});
    }
  }
  if (opt.lidar) {
    for (std::int64_t t = 0; t < duration_us; t += lidar_period)
      sweeps.push_back(SweepRecord{"LIDAR_TOP", t0 + t, "", "", false, 0, {}, {}, {}, {}, {}, {}});
  }
  std::stable_sort(sweeps.begin(), sweeps.end(), [](const SweepRecord& a, const SweepRecord& b) {
    return a.stamp_us != b.stamp_us ? a.stamp_us < b.stamp_us : a.channel < b.channel;
  });
  return sweeps;
}

// Key frames: per channel, the sweep nearest to each sample (LiDAR: exactly at it); every sweep's
// nearest sample. Returns the sweeps' indices by channel.
std::map<std::string, std::vector<std::size_t>> MarkKeyFrames(std::vector<SweepRecord>& sweeps,
                                                              const std::vector<std::int64_t>& sample_stamps) {
  std::map<std::string, std::vector<std::size_t>> by_channel;
  for (std::size_t i = 0; i < sweeps.size(); ++i) by_channel[sweeps[i].channel].push_back(i);
  for (auto& s : sweeps) {
    const auto it = std::lower_bound(sample_stamps.begin(), sample_stamps.end(), s.stamp_us);
    std::size_t best =
        it == sample_stamps.end() ? sample_stamps.size() - 1 : static_cast<std::size_t>(it - sample_stamps.begin());
    if (best > 0 && (best == sample_stamps.size() ||
                     std::abs(sample_stamps[best - 1] - s.stamp_us) <= std::abs(sample_stamps[best] - s.stamp_us)))
      --best;
    s.sample = best;
  }
  for (auto& [channel, indices] : by_channel) {
    for (std::size_t j = 0; j < sample_stamps.size(); ++j) {
      std::size_t best = indices.front();
      for (const std::size_t i : indices)
        if (std::abs(sweeps[i].stamp_us - sample_stamps[j]) < std::abs(sweeps[best].stamp_us - sample_stamps[j]))
          best = i;
      if (std::abs(sweeps[best].stamp_us - sample_stamps[j]) <= 50000) {
        sweeps[best].key_frame = true;
        sweeps[best].sample = j;
      }
    }
  }
  return by_channel;
}

// The devkit-filter statistics of the radar sweeps: points kept per sweep and per fused frame
// (every radar's latest sweep, at each front one), all and within 50 m.
class RadarStats {
 public:
  explicit RadarStats(std::size_t n_radars)
      : n_radars_(n_radars), devkit_filter_([] {
          RadarFilterConfig c;
          c.max_range_m = 1e9;
          return c;
        }()) {}

  // Adds one sweep of a channel.
  void Add(const std::string& channel, const std::vector<RadarDetection>& radar) {
    devkit_filter_.Apply(radar, kept_);
    radar_points_ += radar.size();
    radar_kept_ += kept_.size();
    last_kept_[channel] = kept_.size();
    last_kept_50_[channel] = static_cast<std::size_t>(std::count_if(
        kept_.begin(), kept_.end(), [](const RadarDetection& d) { return std::hypot(d.x_m, d.y_m) <= 50.0F; }));
    if (channel == "RADAR_FRONT" && last_kept_.size() == n_radars_) {
      double a = 0, b = 0;
      for (const auto& [c, n] : last_kept_) a += static_cast<double>(n);
      for (const auto& [c, n] : last_kept_50_) b += static_cast<double>(n);
      fused_.push_back(a);
      fused_50_.push_back(b);
    }
  }

  // The statistics into the scene's result (its radar_sweeps already counted).
  void Fill(SimulatedScene& result) const {
    result.fused_frames = fused_.size();
    result.fused_kept_mean = Mean(fused_);
    result.fused_kept_sd = Sd(fused_);
    result.fused_kept_50m_mean = Mean(fused_50_);
    result.fused_kept_50m_sd = Sd(fused_50_);
    result.sweep_points_mean =
        result.radar_sweeps ? static_cast<double>(radar_points_) / static_cast<double>(result.radar_sweeps) : 0.0;
    result.kept_fraction = radar_points_ ? static_cast<double>(radar_kept_) / static_cast<double>(radar_points_) : 0.0;
  }

 private:
  std::size_t n_radars_;
  const RadarFilter devkit_filter_;
  std::map<std::string, std::size_t> last_kept_, last_kept_50_;
  std::vector<double> fused_, fused_50_;
  std::size_t radar_points_ = 0, radar_kept_ = 0;
  std::vector<RadarDetection> kept_;
};

// Simulates and writes the sweeps of one scene, in time order, with the world at each sweep's time.
class SweepSimulator {
 public:
  SweepSimulator(const SimulateOptions& opt, const World& world, const RadarSimConfig& radar,
                 const std::vector<SimRadar>& radars, const Eigen::Isometry3d& ego_from_lidar, std::int64_t t0,
                 const std::string& log_name, const SceneTokens& token, std::mt19937_64& rng)
      : opt_(opt),
        world_(world),
        radar_(radar),
        radars_(radars),
        ego_from_lidar_(ego_from_lidar),
        t0_(t0),
        log_name_(log_name),
        token_(token),
        rng_(rng),
        stats_(radars.size()) {}

  // One sweep: its ego pose, token and file; key frames keep the world's boxes and their points.
  void Simulate(SweepRecord& s, SimulatedScene& result) {
    const double t = static_cast<double>(s.stamp_us - t0_) * 1e-6;
    const PlanarState ego = world_.ego.At(t);
    s.world_from_ego = EgoPose(ego);
    s.token = token_(fmt::format("sample_data/{}/{}", s.channel, index_in_channel_[s.channel]++));
    world_.BoxesAt(t, boxes_);
    const std::string folder = s.key_frame ? "samples" : "sweeps";
    if (s.channel == "LIDAR_TOP") {
      SimulateLidar(s, ego, folder);
    } else {
      SimulateRadar(s, ego, t, folder);
      ++result.radar_sweeps;
      if (!s.key_frame) {
        s.radar.clear();
        s.truth.clear();
      }
    }
    if (s.key_frame) s.boxes = boxes_;
    if (s.channel == "LIDAR_TOP") ++result.lidar_sweeps;
  }

  [[nodiscard]] const RadarStats& stats() const { return stats_; }

 private:
  // A LiDAR sweep (the ego's own box masked out), written; only key frames keep their hits.
  void SimulateLidar(SweepRecord& s, const PlanarState& ego, const std::string& folder) {
    Box ego_box;
    const Eigen::Vector2d heading(std::cos(ego.yaw_rad), std::sin(ego.yaw_rad));
    ego_box.center =
        Eigen::Vector2d(ego.x_m, ego.y_m) + heading * (world_.ego_length_m / 2 - world_.ego_rear_overhang_m);
    ego_box.yaw_rad = ego.yaw_rad;
    ego_box.half_length_m = world_.ego_length_m / 2 + 0.1;
    ego_box.half_width_m = world_.ego_width_m / 2 + 0.1;
    SimulateLidarSweep(opt_.lidar_config, boxes_, s.world_from_ego * ego_from_lidar_, ego_box, rng_, s.lidar,
                       s.lidar_hits);
    s.filename = fmt::format("{}/LIDAR_TOP/{}__LIDAR_TOP__{}.pcd.bin", folder, log_name_, s.stamp_us);
    WriteLidarBin(opt_.out / s.filename, s.lidar);
    s.lidar.clear();
    s.lidar.shrink_to_fit();
    if (!s.key_frame) s.lidar_hits.clear();
  }

  // A radar cycle at the sensor's pose and velocity, written as PCD and added to the statistics.
  void SimulateRadar(SweepRecord& s, const PlanarState& ego, double t, const std::string& folder) {
    const auto mount =
        std::find_if(radars_.begin(), radars_.end(), [&](const SimRadar& r) { return r.channel == s.channel; });
    const Eigen::Isometry3d world_from_sensor = s.world_from_ego * mount->ego_from_sensor;
    RadarPose pose;
    pose.position = world_from_sensor.translation().head<2>();
    pose.yaw_rad = std::atan2(world_from_sensor.linear()(1, 0), world_from_sensor.linear()(0, 0));
    const Eigen::Vector2d lever = pose.position - Eigen::Vector2d(ego.x_m, ego.y_m);
    pose.velocity = ego.speed_mps * Eigen::Vector2d(std::cos(ego.yaw_rad), std::sin(ego.yaw_rad)) +
                    ego.yaw_rate_rps * Eigen::Vector2d(-lever.y(), lever.x());
    velocities_.assign(boxes_.size(), Eigen::Vector2d::Zero());
    for (std::size_t i = 0; i < boxes_.size(); ++i) {
      const Box& b = boxes_[i];
      if (b.instance >= 0 && world_.instances[static_cast<std::size_t>(b.instance)].moving)
        velocities_[i] = world_.instances[static_cast<std::size_t>(b.instance)].VelocityAt(t);
    }
    SimulateRadarCycle(radar_, boxes_, velocities_, pose, rng_, s.radar, &s.truth);
    s.filename = fmt::format("{}/{}/{}__{}__{}.pcd", folder, s.channel, log_name_, s.channel, s.stamp_us);
    WriteRadarPcd(opt_.out / s.filename, s.radar);
    stats_.Add(s.channel, s.radar);
  }

  const SimulateOptions& opt_;
  const World& world_;
  const RadarSimConfig& radar_;
  const std::vector<SimRadar>& radars_;
  const Eigen::Isometry3d& ego_from_lidar_;
  const std::int64_t t0_;
  const std::string& log_name_;
  const SceneTokens& token_;
  std::mt19937_64& rng_;
  RadarStats stats_;
  std::vector<Box> boxes_;
  std::vector<Eigen::Vector2d> velocities_;
  std::map<std::string, int> index_in_channel_;
};

// The sample rows (linked in time) and the scene row; returns the samples' tokens.
std::vector<std::string> AddSamplesAndScene(const SimulateOptions& opt, const std::vector<std::int64_t>& sample_stamps,
                                            const std::string& log_token, const std::string& scene_name,
                                            const SceneTokens& token, SimulatedScene& result, Tables& tables) {
  std::vector<std::string> sample_tokens;
  for (std::size_t j = 0; j < sample_stamps.size(); ++j) sample_tokens.push_back(token(fmt::format("sample/{}", j)));
  for (std::size_t j = 0; j < sample_stamps.size(); ++j) {
    tables.sample.push_back({{"token", sample_tokens[j]},
                             {"timestamp", sample_stamps[j]},
                             {"prev", j > 0 ? sample_tokens[j - 1] : ""},
                             {"next", j + 1 < sample_tokens.size() ? sample_tokens[j + 1] : ""},
                             {"scene_token", result.token}});
  }
  result.samples = sample_tokens.size();
  tables.scene.push_back(
      {{"token", result.token},
       {"log_token", log_token},
       {"nbr_samples", sample_tokens.size()},
       {"first_sample_token", sample_tokens.front()},
       {"last_sample_token", sample_tokens.back()},
       {"name", scene_name},
       {"description", fmt::format("PARMG simulated street, seed {}, {:.1f} s", opt.seed, opt.duration_s)}});
  return sample_tokens;
}

// sample_data and ego_pose rows (nuScenes: one ego pose per sample_data, same token), per channel in time order.
void AddSampleData(const std::map<std::string, std::vector<std::size_t>>& by_channel,
                   const std::vector<SweepRecord>& sweeps, const std::vector<std::string>& sample_tokens,
                   const std::map<std::string, std::string>& calib, Tables& tables) {
  for (const auto& [channel, indices] : by_channel) {
    for (std::size_t n = 0; n < indices.size(); ++n) {
      const SweepRecord& s = sweeps[indices[n]];
      const Eigen::Isometry3d& p = s.world_from_ego;
      tables.ego_pose.push_back({{"token", s.token},
                                 {"timestamp", s.stamp_us},
                                 {"rotation", Quaternion(Eigen::Quaterniond(p.linear()))},
                                 {"translation", Vec3(p.translation())}});
      tables.sample_data.push_back({{"token", s.token},
                                    {"sample_token", sample_tokens[s.sample]},
                                    {"ego_pose_token", s.token},
                                    {"calibrated_sensor_token", calib.at(channel)},
                                    {"timestamp", s.stamp_us},
                                    {"fileformat", "pcd"},
                                    {"is_key_frame", s.key_frame},
                                    {"height", 0},
                                    {"width", 0},
                                    {"filename", s.filename},
                                    {"prev", n > 0 ? sweeps[indices[n - 1]].token : ""},
                                    {"next", n + 1 < indices.size() ? sweeps[indices[n + 1]].token : ""}});
    }
  }
}

}  // namespace

SimulatedScene SimulateScene(const SimulateOptions& opt, int k, Tables& tables) {
  const std::uint64_t seed = SplitMix(opt.seed * 1000003ULL + static_cast<std::uint64_t>(k));
  std::mt19937_64 rng(seed);
  StreetConfig street = opt.street;
  street.duration_s = opt.duration_s;
  const World world = MakeStreetWorld(seed, street);
  RadarSimConfig radar = opt.radar;
  radar.scatter_spacing_deg /= world.radar_richness;
  radar.scatter_min_spacing_m /= world.radar_richness;
  radar.clutter_per_cycle *= world.radar_richness;
  const std::int64_t t0 = kEpochUs + k * kSceneSpacingUs;
  const auto duration_us = static_cast<std::int64_t>(std::llround(opt.duration_s * 1e6));
  const std::string scene_name = fmt::format("scene-{:04d}", k + 1);
  const std::string log_name = fmt::format("parmgsim-seed{}-{:04d}", opt.seed, k + 1);
  const SceneTokens token{opt.seed, scene_name};

  SimulatedScene result;
  result.name = scene_name;
  result.token = token("scene");
  const std::string log_token = AddLogAndMap(scene_name, log_name, token, tables);

  const std::vector<SimRadar> radars = opt.radars.empty() ? NuScenesRadars() : opt.radars;
  const Eigen::Isometry3d ego_from_lidar = Mount(0.943713, 0.0, 1.84023, -90.0);
  const std::map<std::string, std::string> calib = AddCalibrations(radars, opt.lidar, ego_from_lidar, token, tables);

  // Samples every 0.5 s (every 10th LiDAR sweep), timestamps of all sweeps.
  const auto lidar_period = static_cast<std::int64_t>(std::llround(1e6 / opt.lidar_config.rate_hz));
  std::vector<std::int64_t> sample_stamps;
  // The first sample one LiDAR period in, so that every radar has a sweep within half a cycle of it.
  for (std::int64_t t = lidar_period; t < duration_us; t += 10 * lidar_period) sample_stamps.push_back(t0 + t);
  std::vector<SweepRecord> sweeps = SweepTimeline(opt, radars, t0, duration_us, lidar_period, rng);
  const std::map<std::string, std::vector<std::size_t>> by_channel = MarkKeyFrames(sweeps, sample_stamps);

  // Simulate and write every sweep.
  SweepSimulator simulator(opt, world, radar, radars, ego_from_lidar, t0, log_name, token, rng);
  for (SweepRecord& s : sweeps) simulator.Simulate(s, result);
  simulator.stats().Fill(result);

  const std::vector<std::string> sample_tokens =
      AddSamplesAndScene(opt, sample_stamps, log_token, scene_name, token, result, tables);
  AddSampleData(by_channel, sweeps, sample_tokens, calib, tables);

  result.annotations += AddAnnotations(opt, world, t0, sample_stamps, sample_tokens, sweeps, token, tables);
  WriteSceneGroundTruth(opt, world, t0, duration_us, token, scene_name);
  return result;
}

}  // namespace parmg::sim::detail
