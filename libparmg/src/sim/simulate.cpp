// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/sim/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "parmg/core/error.hpp"
#include "parmg/core/radar_filter.hpp"
#include "parmg/io/ground_truth.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/io/radar_pcd.hpp"

namespace parmg::sim {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr std::int64_t kEpochUs = 1700000000000000;  // 2023-11-14, the first scene's start
constexpr std::int64_t kSceneSpacingUs = 1000000000;

std::uint64_t SplitMix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// A nuScenes-style 32-hex-digit token, a pure function of its parts.
std::string Token(std::uint64_t seed, const std::string& parts) {
  std::uint64_t h = 1469598103934665603ULL ^ seed;
  for (const char c : parts) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
  return fmt::format("{:016x}{:016x}", SplitMix(h), SplitMix(h ^ 0x5bd1e995ULL));
}

Json Quaternion(const Eigen::Quaterniond& q) {
  return Json::array({q.w(), q.x(), q.y(), q.z()});
}
Json Vec3(const Eigen::Vector3d& v) {
  return Json::array({v.x(), v.y(), v.z()});
}

Eigen::Isometry3d EgoPose(const PlanarState& s) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(s.x_m, s.y_m, 0.0);
  pose.linear() = Eigen::AngleAxisd(s.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

Eigen::Isometry3d Mount(double x, double y, double z, double yaw_deg) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.translation() = Eigen::Vector3d(x, y, z);
  m.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return m;
}

void WriteJsonTable(const fs::path& path, const Json& rows) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << rows.dump(1) << "\n"; });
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

// The tables shared by every scene, and those that grow per scene.
struct Tables {
  Json category = Json::array(), attribute = Json::array(), visibility = Json::array(), instance = Json::array();
  Json sensor = Json::array(), calibrated_sensor = Json::array(), ego_pose = Json::array(), log = Json::array();
  Json scene = Json::array(), sample = Json::array(), sample_data = Json::array(), sample_annotation = Json::array();
  Json map = Json::array();
  std::map<std::string, std::string> category_token, attribute_token, sensor_token;
};

struct SweepRecord {
  std::string channel;
  std::int64_t stamp_us;
  std::string token;
  std::string filename;  // relative to the dataroot, set once key frames are known
  bool key_frame = false;
  std::size_t sample = 0;  // index of the nearest sample
  Eigen::Isometry3d world_from_ego;
  std::vector<RadarDetection> radar;  // kept until written
  std::vector<ClusterTruth> truth;
  std::vector<float> lidar;
  std::vector<std::int32_t> lidar_hits;
  std::vector<Box> boxes;  // the world at this time (key-frame candidates only)
};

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
  auto token = [&](const std::string& what) { return Token(opt.seed, scene_name + "/" + what); };

  SimulatedScene result;
  result.name = scene_name;
  result.token = token("scene");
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

  // Calibration of this log.
  std::vector<SimRadar> radars = opt.radars.empty() ? NuScenesRadars() : opt.radars;
  const Eigen::Isometry3d ego_from_lidar = Mount(0.943713, 0.0, 1.84023, -90.0);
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
  if (opt.lidar) add_calib("LIDAR_TOP", ego_from_lidar);

  // Samples every 0.5 s (every 10th LiDAR sweep), timestamps of all sweeps.
  const auto lidar_period = static_cast<std::int64_t>(std::llround(1e6 / opt.lidar_config.rate_hz));
  std::vector<std::int64_t> sample_stamps;
  // The first sample one LiDAR period in, so that every radar has a sweep within half a cycle of it.
  for (std::int64_t t = lidar_period; t < duration_us; t += 10 * lidar_period) sample_stamps.push_back(t0 + t);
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
  // Key frames: per channel, the sweep nearest to each sample (LiDAR: exactly at it).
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

  // Simulate and write every sweep.
  const RadarFilter devkit_filter([] {
    RadarFilterConfig c;
    c.max_range_m = 1e9;
    return c;
  }());
  std::map<std::string, std::size_t> last_kept, last_kept_50;
  std::vector<double> fused, fused_50;
  std::size_t radar_points = 0, radar_kept = 0;
  std::vector<Box> boxes;
  std::vector<Eigen::Vector2d> velocities;
  std::vector<RadarDetection> kept;
  std::map<std::string, int> index_in_channel;
  for (SweepRecord& s : sweeps) {
    const double t = static_cast<double>(s.stamp_us - t0) * 1e-6;
    const PlanarState ego = world.ego.At(t);
    s.world_from_ego = EgoPose(ego);
    s.token = token(fmt::format("sample_data/{}/{}", s.channel, index_in_channel[s.channel]++));
    world.BoxesAt(t, boxes);
    const std::string folder = s.key_frame ? "samples" : "sweeps";
    if (s.channel == "LIDAR_TOP") {
      Box ego_box;
      const Eigen::Vector2d heading(std::cos(ego.yaw_rad), std::sin(ego.yaw_rad));
      ego_box.center =
          Eigen::Vector2d(ego.x_m, ego.y_m) + heading * (world.ego_length_m / 2 - world.ego_rear_overhang_m);
      ego_box.yaw_rad = ego.yaw_rad;
      ego_box.half_length_m = world.ego_length_m / 2 + 0.1;
      ego_box.half_width_m = world.ego_width_m / 2 + 0.1;
      SimulateLidarSweep(opt.lidar_config, boxes, s.world_from_ego * ego_from_lidar, ego_box, rng, s.lidar,
                         s.lidar_hits);
      s.filename = fmt::format("{}/LIDAR_TOP/{}__LIDAR_TOP__{}.pcd.bin", folder, log_name, s.stamp_us);
      WriteLidarBin(opt.out / s.filename, s.lidar);
      s.lidar.clear();
      s.lidar.shrink_to_fit();
      if (!s.key_frame) s.lidar_hits.clear();
    } else {
      const auto mount =
          std::find_if(radars.begin(), radars.end(), [&](const SimRadar& r) { return r.channel == s.channel; });
      const Eigen::Isometry3d world_from_sensor = s.world_from_ego * mount->ego_from_sensor;
      RadarPose pose;
      pose.position = world_from_sensor.translation().head<2>();
      pose.yaw_rad = std::atan2(world_from_sensor.linear()(1, 0), world_from_sensor.linear()(0, 0));
      const Eigen::Vector2d lever = pose.position - Eigen::Vector2d(ego.x_m, ego.y_m);
      pose.velocity = ego.speed_mps * Eigen::Vector2d(std::cos(ego.yaw_rad), std::sin(ego.yaw_rad)) +
                      ego.yaw_rate_rps * Eigen::Vector2d(-lever.y(), lever.x());
      velocities.assign(boxes.size(), Eigen::Vector2d::Zero());
      for (std::size_t i = 0; i < boxes.size(); ++i) {
        const Box& b = boxes[i];
        if (b.instance >= 0 && world.instances[static_cast<std::size_t>(b.instance)].moving)
          velocities[i] = world.instances[static_cast<std::size_t>(b.instance)].VelocityAt(t);
      }
      SimulateRadarCycle(radar, boxes, velocities, pose, rng, s.radar, &s.truth);
      s.filename = fmt::format("{}/{}/{}__{}__{}.pcd", folder, s.channel, log_name, s.channel, s.stamp_us);
      WriteRadarPcd(opt.out / s.filename, s.radar);
      // Statistics.
      devkit_filter.Apply(s.radar, kept);
      radar_points += s.radar.size();
      radar_kept += kept.size();
      last_kept[s.channel] = kept.size();
      last_kept_50[s.channel] = static_cast<std::size_t>(std::count_if(
          kept.begin(), kept.end(), [](const RadarDetection& d) { return std::hypot(d.x_m, d.y_m) <= 50.0F; }));
      if (s.channel == "RADAR_FRONT" && last_kept.size() == radars.size()) {
        double a = 0, b = 0;
        for (const auto& [c, n] : last_kept) a += static_cast<double>(n);
        for (const auto& [c, n] : last_kept_50) b += static_cast<double>(n);
        fused.push_back(a);
        fused_50.push_back(b);
      }
      ++result.radar_sweeps;
      if (!s.key_frame) {
        s.radar.clear();
        s.truth.clear();
      }
    }
    if (s.key_frame) s.boxes = boxes;
    if (s.channel == "LIDAR_TOP") ++result.lidar_sweeps;
  }
  result.fused_frames = fused.size();
  result.fused_kept_mean = Mean(fused);
  result.fused_kept_sd = Sd(fused);
  result.fused_kept_50m_mean = Mean(fused_50);
  result.fused_kept_50m_sd = Sd(fused_50);
  result.sweep_points_mean =
      result.radar_sweeps ? static_cast<double>(radar_points) / static_cast<double>(result.radar_sweeps) : 0.0;
  result.kept_fraction = radar_points ? static_cast<double>(radar_kept) / static_cast<double>(radar_points) : 0.0;

  // sample, scene.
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
  // sample_data and ego_pose (nuScenes: one ego pose per sample_data, same token).
  for (auto& [channel, indices] : by_channel) {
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

  // Annotations at the samples: every car and pedestrian within range of the ego.
  std::vector<std::vector<std::size_t>> key_frames_of(sample_stamps.size());
  for (std::size_t i = 0; i < sweeps.size(); ++i)
    if (sweeps[i].key_frame) key_frames_of[sweeps[i].sample].push_back(i);
  std::vector<std::vector<Json>> per_instance(world.instances.size());
  for (std::size_t j = 0; j < sample_stamps.size(); ++j) {
    const double t = static_cast<double>(sample_stamps[j] - t0) * 1e-6;
    const PlanarState ego = world.ego.At(t);
    std::vector<std::size_t> lidar_pts(world.instances.size(), 0), radar_pts(world.instances.size(), 0);
    for (const std::size_t i_sweep : key_frames_of[j]) {
      const SweepRecord& s = sweeps[i_sweep];
      for (const std::int32_t h : s.lidar_hits)
        if (h >= 0 && s.boxes[static_cast<std::size_t>(h)].instance >= 0)
          ++lidar_pts[static_cast<std::size_t>(s.boxes[static_cast<std::size_t>(h)].instance)];
      for (const ClusterTruth& c : s.truth)
        if (c.box >= 0 && s.boxes[static_cast<std::size_t>(c.box)].instance >= 0)
          ++radar_pts[static_cast<std::size_t>(s.boxes[static_cast<std::size_t>(c.box)].instance)];
    }
    for (std::size_t i = 0; i < world.instances.size(); ++i) {
      const Instance& inst = world.instances[i];
      const Box b = inst.BoxAt(t);
      if (std::hypot(b.center.x() - ego.x_m, b.center.y() - ego.y_m) > opt.annotation_range_m) continue;
      const double speed = inst.VelocityAt(t).norm();
      std::string attribute;
      if (inst.cls == ObjectClass::kPedestrian) {
        attribute = speed > 0.2 ? "pedestrian.moving" : "pedestrian.standing";
      } else {
        attribute = !inst.moving ? "vehicle.parked" : speed > 0.3 ? "vehicle.moving" : "vehicle.stopped";
      }
      per_instance[i].push_back(
          {{"token", token(fmt::format("sample_annotation/{}/{}", i, j))},
           {"sample_token", sample_tokens[j]},
           {"instance_token", token(fmt::format("instance/{}", i))},
           {"visibility_token", "4"},
           {"attribute_tokens", Json::array({tables.attribute_token.at(attribute)})},
           {"translation", Json::array({b.center.x(), b.center.y(), (b.z_min_m + b.z_max_m) / 2.0})},
           {"size", Json::array({2 * b.half_width_m, 2 * b.half_length_m, b.z_max_m - b.z_min_m})},
           {"rotation", Quaternion(Eigen::Quaterniond(Eigen::AngleAxisd(b.yaw_rad, Eigen::Vector3d::UnitZ())))},
           {"prev", ""},
           {"next", ""},
           {"num_lidar_pts", lidar_pts[i]},
           {"num_radar_pts", radar_pts[i]}});
    }
  }
  for (std::size_t i = 0; i < per_instance.size(); ++i) {
    auto& anns = per_instance[i];
    if (anns.empty()) continue;
    for (std::size_t n = 0; n < anns.size(); ++n) {
      if (n > 0) anns[n]["prev"] = anns[n - 1]["token"];
      if (n + 1 < anns.size()) anns[n]["next"] = anns[n + 1]["token"];
      tables.sample_annotation.push_back(anns[n]);
    }
    tables.instance.push_back({{"token", token(fmt::format("instance/{}", i))},
                               {"category_token", tables.category_token.at(CategoryName(world.instances[i].cls))},
                               {"nbr_annotations", anns.size()},
                               {"first_annotation_token", anns.front()["token"]},
                               {"last_annotation_token", anns.back()["token"]}});
    result.annotations += anns.size();
  }

  // Ground truth: the static raster around the drive and the moving boxes at 20 Hz.
  GroundTruthRaster raster;
  raster.resolution_m = opt.ground_truth_resolution_m;
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (const PlanarState& s : world.ego.states) {
    x0 = std::min(x0, s.x_m), y0 = std::min(y0, s.y_m), x1 = std::max(x1, s.x_m), y1 = std::max(y1, s.y_m);
  }
  const double margin = 80.0;
  raster.origin_x_m = std::floor((x0 - margin) / raster.resolution_m) * raster.resolution_m;
  raster.origin_y_m = std::floor((y0 - margin) / raster.resolution_m) * raster.resolution_m;
  raster.width = static_cast<std::int64_t>(std::ceil((x1 + margin - raster.origin_x_m) / raster.resolution_m));
  raster.height = static_cast<std::int64_t>(std::ceil((y1 + margin - raster.origin_y_m) / raster.resolution_m));
  raster.occupied.assign(static_cast<std::size_t>(raster.width * raster.height), 0);
  for (const Box& b : world.statics) {
    const double radius = std::hypot(b.half_length_m, b.half_width_m);
    const auto c0 = std::max<std::int64_t>(
        0, static_cast<std::int64_t>((b.center.x() - radius - raster.origin_x_m) / raster.resolution_m));
    const auto c1 = std::min<std::int64_t>(
        raster.width - 1, static_cast<std::int64_t>((b.center.x() + radius - raster.origin_x_m) / raster.resolution_m));
    const auto r0 = std::max<std::int64_t>(
        0, static_cast<std::int64_t>((b.center.y() - radius - raster.origin_y_m) / raster.resolution_m));
    const auto r1 = std::min<std::int64_t>(
        raster.height - 1,
        static_cast<std::int64_t>((b.center.y() + radius - raster.origin_y_m) / raster.resolution_m));
    for (std::int64_t r = r0; r <= r1; ++r)
      for (std::int64_t c = c0; c <= c1; ++c) {
        const Eigen::Vector2d p(raster.origin_x_m + (static_cast<double>(c) + 0.5) * raster.resolution_m,
                                raster.origin_y_m + (static_cast<double>(r) + 0.5) * raster.resolution_m);
        if (b.Contains(p)) raster.occupied[static_cast<std::size_t>(r * raster.width + c)] = 1;
      }
  }
  std::vector<GroundTruthObject> objects;
  for (std::int64_t t = 0; t <= duration_us; t += 50000) {
    for (std::size_t i = 0; i < world.instances.size(); ++i) {
      const Instance& inst = world.instances[i];
      if (!inst.moving) continue;
      const Box b = inst.BoxAt(static_cast<double>(t) * 1e-6);
      objects.push_back(GroundTruthObject{t0 + t, token(fmt::format("instance/{}", i)), CategoryName(inst.cls),
                                          b.center.x(), b.center.y(), b.yaw_rad, 2 * b.half_length_m,
                                          2 * b.half_width_m, b.z_max_m - b.z_min_m});
    }
  }
  std::stable_sort(objects.begin(), objects.end(),
                   [](const GroundTruthObject& a, const GroundTruthObject& b) { return a.stamp_us < b.stamp_us; });
  WriteGroundTruth(opt.out / "parmg_ground_truth" / scene_name, raster, objects);
  return result;
}

}  // namespace

std::vector<SimRadar> NuScenesRadars() {
  return {{"RADAR_FRONT", Mount(3.412, 0.0, 0.5, 0.0)},
          {"RADAR_FRONT_LEFT", Mount(2.422, 0.800, 0.78, 88.0)},
          {"RADAR_FRONT_RIGHT", Mount(2.422, -0.800, 0.77, -91.0)},
          {"RADAR_BACK_LEFT", Mount(-0.562, 0.628, 0.53, 174.0)},
          {"RADAR_BACK_RIGHT", Mount(-0.562, -0.618, 0.53, -176.0)}};
}

std::vector<SimulatedScene> SimulateDataset(const SimulateOptions& opt,
                                            const std::function<void(const SimulatedScene&)>& progress) {
  if (opt.scenes < 1 || opt.scenes > 1000)
    throw InputError(fmt::format("--scenes {}: must be between 1 and 1000", opt.scenes));
  // At least one key frame (2 Hz) with a sweep of every radar (13 Hz) and a fused frame.
  if (!(opt.duration_s >= 1.0) || !(opt.duration_s <= 3600.0))
    throw InputError(fmt::format("--duration {}: must be a number of seconds in [1, 3600]", opt.duration_s));
  if (!(opt.ground_truth_resolution_m > 0.0)) throw InputError("ground truth resolution must be > 0");
  std::error_code ec;
  const fs::path table_dir = opt.out / opt.version;
  if (fs::exists(table_dir / "scene.json", ec) && !opt.force)
    throw InputError(opt.out.string() + ": already holds a dataset (" + (table_dir / "scene.json").string() +
                     "); choose another --out or pass --force to overwrite it");
  if (fs::exists(opt.out, ec) && !fs::is_directory(opt.out, ec))
    throw InputError(opt.out.string() + ": exists and is not a folder");
  std::vector<SimRadar> radars = opt.radars.empty() ? NuScenesRadars() : opt.radars;
  std::vector<std::string> channels;
  for (const SimRadar& r : radars) {
    if (r.channel.rfind("RADAR_", 0) != 0 || r.channel.find('/') != std::string::npos)
      throw InputError("sensor '" + r.channel + "': a simulated radar needs a nuScenes channel name (RADAR_…)");
    if (std::count(channels.begin(), channels.end(), r.channel) > 0)
      throw InputError("sensor '" + r.channel + "' is listed twice");
    channels.push_back(r.channel);
  }
  if (opt.lidar) channels.push_back("LIDAR_TOP");
  for (const std::string& folder : {std::string("samples"), std::string("sweeps")}) {
    for (const std::string& c : channels) {
      fs::create_directories(opt.out / folder / c, ec);
      if (ec) throw InputError((opt.out / folder / c).string() + ": cannot create: " + ec.message());
    }
  }
  fs::create_directories(table_dir, ec);
  if (ec) throw InputError(table_dir.string() + ": cannot create: " + ec.message());

  Tables tables;
  auto add_category = [&](const std::string& name, const std::string& description, int index) {
    tables.category_token[name] = Token(0, "category/" + name);
    tables.category.push_back(
        {{"token", tables.category_token[name]}, {"name", name}, {"description", description}, {"index", index}});
  };
  add_category("vehicle.car", "Vehicle designed primarily for personal use.", 17);
  add_category("human.pedestrian.adult", "Adult subcategory.", 2);
  for (const char* name :
       {"vehicle.moving", "vehicle.stopped", "vehicle.parked", "pedestrian.moving", "pedestrian.standing"}) {
    tables.attribute_token[name] = Token(0, std::string("attribute/") + name);
    tables.attribute.push_back({{"token", tables.attribute_token[name]}, {"name", name}, {"description", name}});
  }
  const char* levels[] = {"v0-40", "v40-60", "v60-80", "v80-100"};
  for (int v = 0; v < 4; ++v)
    tables.visibility.push_back({{"description", fmt::format("visibility of whole object is {}", levels[v])},
                                 {"token", std::to_string(v + 1)},
                                 {"level", levels[v]}});
  for (const std::string& c : channels) {
    tables.sensor_token[c] = Token(0, "sensor/" + c);
    tables.sensor.push_back(
        {{"token", tables.sensor_token[c]}, {"channel", c}, {"modality", c == "LIDAR_TOP" ? "lidar" : "radar"}});
  }
  SimulateOptions options = opt;
  options.radars = radars;
  std::vector<SimulatedScene> scenes;
  for (int k = 0; k < opt.scenes; ++k) {
    scenes.push_back(SimulateScene(options, k, tables));
    if (progress) progress(scenes.back());
  }
  // Tables last: a dataset whose tables exist is complete.
  const std::pair<const char*, const Json*> files[] = {
      {"category", &tables.category},
      {"attribute", &tables.attribute},
      {"visibility", &tables.visibility},
      {"instance", &tables.instance},
      {"sensor", &tables.sensor},
      {"calibrated_sensor", &tables.calibrated_sensor},
      {"ego_pose", &tables.ego_pose},
      {"log", &tables.log},
      {"sample", &tables.sample},
      {"sample_data", &tables.sample_data},
      {"sample_annotation", &tables.sample_annotation},
      {"map", &tables.map},
      {"scene", &tables.scene}};  // scene.json last: its presence marks a complete dataset
  for (const auto& [name, rows] : files) WriteJsonTable(table_dir / (std::string(name) + ".json"), *rows);
  return scenes;
}

}  // namespace parmg::sim
