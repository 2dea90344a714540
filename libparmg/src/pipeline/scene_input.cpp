// SPDX-License-Identifier: BSD-3-Clause
// The scenes a run maps: a nuScenes scene's sweeps or a sequence directory's scans, as cycles.
#include <chrono>
#include <cmath>
#include <map>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "parmg/core/error.hpp"
#include "parmg/core/polar_detect.hpp"
#include "parmg/io/navtech_polar.hpp"
#include "parmg/io/sequence_dir.hpp"
#include "parmg/pipeline/scene_run.hpp"

namespace parmg::pipeline {

namespace fs = std::filesystem;

namespace {

// A scene's name becomes its output folder's: one plain path component, not hidden (the staging
// folders are) and no "." or "..". 'where' names the file it came from.
void CheckSceneName(const std::string& name, const std::string& where) {
  const bool bad = name.empty() || name == "." || name == ".." || name.front() == '.' ||
                   name.find('/') != std::string::npos || name.find('\0') != std::string::npos;
  if (bad) {
    throw InputError(where + ": scene name '" + name +
                     "' cannot name an output folder (one path component, not starting with '.')");
  }
}

// A power byte as a pseudo radar cross-section for the sensor model's weight: the same mapping as
// shared/data/oxford_radar_sequence's conversion (power / 255 · 40 - 10 dBsm), so a model tuned on
// one reads the other alike.
float PseudoRcs(float power) {
  return power / 255.0F * 40.0F - 10.0F;
}

}  // namespace

SceneInput FromNuScenes(const NuScenesDataset& data, const std::string& name) {
  const NuScenesScene scene = data.Scene(name);
  CheckSceneName(name, data.TableFiles().front().string());  // scene.json
  SceneInput in;
  in.name = name;
  in.format = "nuscenes";
  in.key_frames = true;
  in.root = data.Dataroot();
  in.sources = data.TableFiles();
  std::map<std::string, Eigen::Isometry3d> mounts;
  for (const NuScenesSweep& s : scene.sweeps) {
    in.sources.push_back(s.file);
    const auto [it, first] = mounts.emplace(s.channel, s.ego_from_sensor);
    if (!first && !it->second.isApprox(s.ego_from_sensor, 1e-9)) {
      throw InputError("scene " + name + ": calibration of " + s.channel + " changes within the scene (sample_data '" +
                       s.token + "')");
    }
    Cycle c;
    c.sensor = s.channel;
    c.stamp_us = s.stamp_us;
    c.world_from_ego = s.world_from_ego;
    c.key_frame = s.key_frame;
    c.pcd = s.file;
    in.cycles.push_back(std::move(c));
  }
  for (const auto& [channel, pose] : mounts) {
    SensorMount m;
    m.name = channel;
    m.ego_from_sensor = pose;
    in.mounts.push_back(m);
  }
  if (in.cycles.empty()) throw InputError("scene " + name + ": no radar sweeps");
  return in;
}

SceneInput FromSequence(const fs::path& dir) {
  const auto t0 = std::chrono::steady_clock::now();
  Sequence seq = LoadSequenceDir(dir);
  CheckSceneName(seq.name, (dir / "sequence.yaml").string() + ": name");
  SceneInput in;
  in.name = seq.name;
  in.format = "sequence";
  in.root = dir;
  in.sources = {dir / "sequence.yaml", dir / "ego_poses.csv", dir / "detections.csv"};
  for (const SequenceSensor& s : seq.sensors) {
    SensorMount m;
    m.name = s.name;
    m.ego_from_sensor = s.ego_from_sensor;
    in.mounts.push_back(m);
    if (!s.model.empty()) in.models[s.name] = s.model;
  }
  for (SequenceScan& scan : seq.scans) {
    Cycle c;
    c.sensor = scan.scan.sensor;
    c.stamp_us = scan.scan.stamp_us;
    c.world_from_ego = scan.world_from_ego;
    c.detections = std::move(scan.scan.detections);
    in.cycles.push_back(std::move(c));
  }
  if (in.cycles.empty()) throw InputError(dir.string() + ": detections.csv holds no detection");
  in.read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return in;
}

namespace {

// The virtual sensors: sector k spans [k·w, (k + 1)·w) clockwise from forward, the last one what
// is left of the turn; each looks along its middle (anticlockwise yaw: minus the bearing).
std::vector<SensorMount> SectorMounts(double sector_rad) {
  const auto sectors = static_cast<std::size_t>(std::ceil(2.0 * M_PI / sector_rad - 1e-9));
  std::vector<SensorMount> mounts;
  for (std::size_t k = 0; k < sectors; ++k) {
    const double lo = static_cast<double>(k) * sector_rad, hi = std::min(2.0 * M_PI, lo + sector_rad);
    SensorMount m;
    m.name = fmt::format("navtech_s{:02d}", k);
    m.ego_from_sensor = Eigen::Isometry3d(Eigen::AngleAxisd(-(lo + hi) / 2.0, Eigen::Vector3d::UnitZ()));
    mounts.push_back(m);
  }
  return mounts;
}

// What a sweep's detection needs besides the sweep: the folder's bins, the poses, the detector.
struct SweepContext {
  const NavtechFolder& folder;
  const RadarPoseTrack& poses;
  const SpinningRadarConfig& spinning;
  std::int32_t first_bin, last_bin;  // within the near band and the range gate
  std::vector<PolarPeak>& peaks;     // scratch
};

// One sector's cycle: at its azimuths' mean time and pose, each azimuth's detections placed in the
// world by the pose at its own time, then in the sector's frame.
Cycle SectorCycle(const NavtechSweep& sweep, const std::vector<std::size_t>& azimuths, const SensorMount& mount,
                  const Eigen::Isometry3d& view, SweepContext& x) {
  const std::string what = sweep.file.string();
  double mean_us = 0.0;
  for (const std::size_t a : azimuths) mean_us += static_cast<double>(sweep.azimuth_us[a] - sweep.stamp_us);
  Cycle c;
  c.sensor = mount.name;
  c.stamp_us = sweep.stamp_us + std::llround(mean_us / static_cast<double>(azimuths.size()));
  c.world_from_ego = x.poses.At(c.stamp_us, what);
  c.view_world_from_ego = view;
  const Eigen::Isometry3d sector_from_world = (c.world_from_ego * mount.ego_from_sensor).inverse();
  for (const std::size_t a : azimuths) {
    DetectAlongRange(sweep.Row(a), sweep.range_bins, x.first_bin, std::min(x.last_bin, sweep.range_bins),
                     x.spinning.detect, x.peaks);
    if (x.peaks.empty()) continue;
    const Eigen::Isometry3d sector_from_radar = sector_from_world * x.poses.At(sweep.azimuth_us[a], what);
    const double bearing = sweep.azimuth_rad[a];  // clockwise: y = -r sin
    for (const PolarPeak& p : x.peaks) {
      const double r = p.bin * x.folder.range_step_m;
      const Eigen::Vector3d at =
          sector_from_radar * Eigen::Vector3d(r * std::cos(bearing), -r * std::sin(bearing), 0.0);
      RadarDetection d;
      d.x_m = static_cast<float>(at.x()), d.y_m = static_cast<float>(at.y());
      d.rcs_dbsm = PseudoRcs(p.power);
      d.dyn_prop = 1;  // no Doppler: everything is taken as stationary
      d.ambig_state = 3;
      c.detections.push_back(d);
    }
  }
  return c;
}

}  // namespace

SceneInput FromNavtech(const fs::path& dir, const SpinningRadarConfig& spinning, double max_range_m) {
  const auto t0 = std::chrono::steady_clock::now();
  const NavtechFolder folder = OpenNavtechFolder(dir, spinning.range_step_m);
  const RadarPoseTrack poses = ReadNavtechPoses(folder);
  CheckSceneName(folder.name, dir.string());
  SceneInput in;
  in.name = folder.name;
  in.format = folder.layout == NavtechLayout::kOxford ? "oxford" : "radiate";
  in.root = dir;
  in.sources = folder.files;
  in.sources.push_back(folder.stamps_file);
  in.sources.push_back(folder.pose_file);
  const double sector_rad = spinning.sector_deg * M_PI / 180.0;
  in.mounts = SectorMounts(sector_rad);
  in.lidar = RadiateLidarStream(folder, poses, &in.no_lidar);
  std::vector<PolarPeak> peaks;
  const double gate_m = std::min(max_range_m, 1e6);
  SweepContext x{folder,
                 poses,
                 spinning,
                 static_cast<std::int32_t>(std::ceil(spinning.min_range_m / folder.range_step_m)),
                 static_cast<std::int32_t>(std::min(1e9, std::floor(gate_m / folder.range_step_m) + 1.0)),
                 peaks};
  for (std::size_t i = 0; i < folder.files.size(); ++i) {
    // Step 1: the sweep, and its azimuths by sector.
    const NavtechSweep sweep = ReadNavtechSweep(folder, i);
    const Eigen::Isometry3d view = poses.At(sweep.stamp_us, sweep.file.string());
    std::vector<std::vector<std::size_t>> by_sector(in.mounts.size());
    for (std::size_t a = 0; a < sweep.azimuth_rad.size(); ++a)
      by_sector[std::min(by_sector.size() - 1, static_cast<std::size_t>(sweep.azimuth_rad[a] / sector_rad))].push_back(
          a);
    // Step 2: a cycle per sector that has azimuths.
    for (std::size_t k = 0; k < by_sector.size(); ++k) {
      if (!by_sector[k].empty()) in.cycles.push_back(SectorCycle(sweep, by_sector[k], in.mounts[k], view, x));
    }
  }
  if (in.cycles.empty()) throw InputError(dir.string() + ": no sweep");
  in.read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return in;
}

}  // namespace parmg::pipeline
