// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "parmg/sim/lidar_sim.hpp"
#include "parmg/sim/radar_sim.hpp"
#include "parmg/sim/street_scene.hpp"

namespace parmg::sim {

/// A radar of the simulated vehicle (name = nuScenes channel) and where it sits on the ego.
struct SimRadar {
  std::string channel;
  Eigen::Isometry3d ego_from_sensor = Eigen::Isometry3d::Identity();
};

/// What `parmg simulate` writes (docs/simulator.md).
struct SimulateOptions {
  std::filesystem::path out;
  std::string version = "v1.0-mini";
  int scenes = 1;
  std::uint64_t seed = 1;
  double duration_s = 20.0;  ///< [1, 3600] s
  bool lidar = true;
  bool force = false;            ///< write into a folder that already holds a dataset
  std::vector<SimRadar> radars;  ///< the five nuScenes radars when empty
  StreetConfig street;           ///< duration_s is taken from above
  RadarSimConfig radar;
  LidarSimConfig lidar_config;
  double ground_truth_resolution_m = 0.1;
  double annotation_range_m = 60.0;  ///< objects annotated within this distance of the ego
};

/// The per-sweep and per-fused-frame figures of one scene (compared with the thesis and the real
/// sweeps by the calibration test). A fused frame: at each RADAR_FRONT cycle, the latest sweep of
/// every radar. "Kept": the nuScenes devkit's default filters.
struct SimulatedScene {
  std::string name;
  std::string token;
  std::size_t radar_sweeps = 0;
  std::size_t lidar_sweeps = 0;
  std::size_t samples = 0;
  std::size_t annotations = 0;
  std::size_t fused_frames = 0;
  double fused_kept_mean = 0.0;  ///< all ranges (up to 250 m)
  double fused_kept_sd = 0.0;
  double fused_kept_50m_mean = 0.0;  ///< within 50 m
  double fused_kept_50m_sd = 0.0;
  double sweep_points_mean = 0.0;  ///< clusters per sweep before filtering
  double kept_fraction = 0.0;      ///< over all sweeps
};

/// The five nuScenes radars at their approximate calibrated mounts.
std::vector<SimRadar> NuScenesRadars();

/// Simulates 'scenes' scenes and writes them in nuScenes layout under options.out:
/// `<version>/*.json`, `samples/<CHANNEL>/`, `sweeps/<CHANNEL>/`, and the ground truth of each
/// scene in `parmg_ground_truth/<scene>/`. Deterministic for a seed. Refuses (InputError) a
/// folder that already holds `<version>/scene.json` unless options.force. 'progress' gets one
/// line per scene.
std::vector<SimulatedScene> SimulateDataset(const SimulateOptions& options,
                                            const std::function<void(const SimulatedScene&)>& progress = {});

}  // namespace parmg::sim
