// SPDX-License-Identifier: BSD-3-Clause
// Radar maps fused into LiDAR sweeps (`parmg fuse`, thesis section 5.4.3, docs/lidar.md): every
// LIDAR_TOP sweep of a scene gets the radar map's cells appended as points, in the nuScenes
// `.pcd.bin` layout the detectors' loaders read unchanged.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "parmg/core/scrolling_layers.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/io/lidar_pcd_bin.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/lidar/fog_root.hpp"
#include "parmg/pipeline/scene_run.hpp"

namespace parmg::lidar {

/// Which radar map a LiDAR sweep gets.
enum class SyncRule {
  /// The map after every radar scan up to the LiDAR's timestamp, drawn at the LiDAR's own ego pose
  /// (the world-aligned layers hold the map in the world, so it can be drawn at any pose).
  kCausal,
  /// The thesis's rule: the map of the radar sample nearest in time (the earlier one on a tie),
  /// drawn in that sample's ego frame and taken as the LiDAR's: off by the vehicle's motion
  /// between. The radar samples are the scans of one channel, the frame clock (RADAR_FRONT, 13 Hz,
  /// where there is one; else the first with a key frame), each with every scan up to it.
  kNearest,
};

/// How a point's probability becomes its intensity.
enum class IntensityRule {
  /// Quantile mapping: the radar points of a sweep, ranked by probability (ties share their mean
  /// rank), take the intensities of the sweep's LiDAR points at the same ranks, so they follow the
  /// LiDAR's distribution and its median (docs/lidar.md).
  kQuantile,
  /// Every radar point takes the median of the sweep's LiDAR intensities.
  kMedian,
};

/// How the map becomes points (thesis section 5.4.3; defaults are the thesis's).
struct MapPointOptions {
  double resolution_m = 0.15;  ///< the map's cell: replaces the config's grid.resolution_m
  int downsample = 2;          ///< blocks of downsample² world-aligned cells become one point (1 … 16)
  /// The uncertainty band dropped: a block with band_low <= p <= band_high gives no point.
  float band_low = 0.45F;
  float band_high = 0.55F;
  bool keep_empty = false;  ///< also give empty blocks (p < band_low) a point, on the road (z = 0)
  IntensityRule intensity = IntensityRule::kQuantile;
};

/// InputError naming the option (as `parmg fuse` spells it) for a resolution that is not a positive
/// number, a factor outside 1 … 16, or a band that is not 0 < low <= high < 1.
void ValidateMapPointOptions(const MapPointOptions& options);

/// One block of the map as a point, in the ego frame of the pose it was drawn at (x forward, y left,
/// z up from the ground), with where it is in the world.
struct MapPoint {
  float x_m, y_m, z_m;
  float probability;  ///< the mean of the block's cells' probabilities (unknown cells count 0.5)
  double world_x_m, world_y_m;
};

/// The map's blocks as points, drawn at 'world_from_ego': each block of options.downsample²
/// world-aligned cells (block (bx, by) holds cells bx·d … bx·d + d − 1, likewise in y, so blocks do
/// not move between sweeps) that lies wholly inside the layers' window, whose centre lies in the
/// ego view (the square of 'edge_m' around the reference view, aligned with the vehicle) and whose
/// probability is outside the band (or above it, unless keep_empty). options.downsample must be 1 …
/// 16 (std::invalid_argument else; ValidateMapPointOptions says so for a user's value). Occupied blocks get
/// z = 'occupied_z_m' (the two-slice height of section 4.3.1), empty ones z = 0. Clears 'out'.
void MapPoints(const ScrollingLayers& layers, const Eigen::Isometry3d& world_from_ego,
               const Eigen::Vector3d& reference_view_in_ego, double edge_m, float occupied_z_m,
               const MapPointOptions& options, std::vector<MapPoint>& out);

/// Intensities for points of the given probabilities from a LiDAR sweep's intensities (the rule of
/// 'rule'): 'intensities' may be reordered (sorted, unless they are whole numbers 0 … 255). A sweep without points
/// gives intensity 0. 'out' gets one value per probability, in their order.
void MapIntensities(const std::vector<float>& probabilities, std::vector<float>& intensities, IntensityRule rule,
                    std::vector<float>& out);

/// How far the map a rule gives a LiDAR sweep is from the sweep, for alignment.csv.
struct FrameAlignment {
  std::string token;  ///< the LiDAR's sample_data
  std::int64_t stamp_us = 0;
  bool key_frame = false;
  std::size_t lidar_points = 0;
  std::size_t radar_points = 0;  ///< points the map added under the chosen rule
  /// The thesis's rule: the nearest radar sample (kNearest), LiDAR minus radar time, and how far
  /// (in the plane) and how much turned the vehicle was between the two: the map's misplacement.
  std::int64_t nearest_radar_us = 0;
  std::string nearest_channel;
  double nearest_dt_ms = 0.0, nearest_offset_m = 0.0, nearest_yaw_deg = 0.0;
  /// The causal rule: the last radar scan integrated (INT64_MIN: none yet), how old it is, and how
  /// far the vehicle moved since (NaN: none). The map is drawn at the LiDAR's own pose, so static
  /// structure is in place; this is how stale its newest evidence is.
  std::int64_t causal_radar_us = 0;
  double causal_age_ms = 0.0, causal_offset_m = 0.0;
  double ego_speed_mps = 0.0;  ///< from the radar poses around the sweep
};

/// Where a scene's fusion spent its time, in seconds.
struct FusionTimings {
  double radar_read = 0.0, integrate = 0.0, map_points = 0.0, intensity = 0.0, transform = 0.0, lidar_read = 0.0,
         lidar_write = 0.0, other = 0.0, total = 0.0;
};

/// A scene's fusion.
struct SceneFusion {
  std::string scene;
  std::size_t radar_scans = 0;
  std::vector<FrameAlignment> frames;
  FusionTimings timings;
};

/// What to fuse and how.
struct FusionRequest {
  const pipeline::SceneInput* radar = nullptr;        ///< the scene's radar cycles (FromNuScenes)
  const std::vector<NuScenesSweep>* lidar = nullptr;  ///< its LIDAR_TOP sweeps, in time order
  const ConfigFile* config = nullptr;                 ///< grid.resolution_m replaced by options.resolution_m
  std::shared_ptr<const SensorModel> config_model;    ///< the config's model (made once by the caller)
  std::map<std::string, pipeline::SceneExtras::OwnModel> sensor_models;  ///< sensors with their own
  SyncRule sync = SyncRule::kCausal;
  MapPointOptions points;
  std::filesystem::path out_root;  ///< each sweep is written to out_root / its table filename
  /// Called after each fused sweep: sweeps done, of how many.
  std::function<void(std::size_t done, std::size_t total)> on_progress;
};

/// Fuses one scene: integrates its radar cycles in time order and writes every LiDAR sweep with
/// the map's points appended (ring kRadarRing), in the LIDAR_TOP frame. InputError for a scene
/// without radar cycles or LiDAR sweeps, sweeps out of time order, and what the readers and the
/// mapper refuse. Each sweep is placed with its own calibration and ego pose.
SceneFusion FuseScene(const FusionRequest& request);

/// alignment.csv's text: a header and one row per sweep (docs/lidar.md).
std::string AlignmentCsv(const SceneFusion& fusion);

/// A whole dataroot fused (`parmg fuse`).
struct FuseRootRequest {
  std::filesystem::path input, out;
  std::string version = "v1.0-mini";
  std::vector<std::string> scenes;  ///< empty: every scene
  const ConfigFile* config = nullptr;
  std::shared_ptr<const SensorModel> config_model;
  std::map<std::string, pipeline::SceneExtras::OwnModel> sensor_models;
  SyncRule sync = SyncRule::kCausal;
  MapPointOptions points;
  int jobs = 1;
  /// Bird's-eye PNGs of fused key frames, `parmg_fusion/<scene>/<token>.png`: LiDAR by intensity,
  /// the radar points marked, the ego vehicle.
  KeyFramePictures pictures = KeyFramePictures::kMiddle;
  nlohmann::ordered_json config_json;  ///< what fusion.json records as the configuration
  /// A line for people (a scene done or failed); called from the scenes' threads, one at a time.
  std::function<void(const std::string& line)> on_line;
  /// Each scene's progress: its name, sweeps done, of how many (from the scenes' threads).
  std::function<void(const std::string& scene, std::size_t done, std::size_t total)> on_progress;
};

struct FuseRootResult {
  std::vector<SceneFusion> scenes;                          ///< fused, in the order of the scenes asked
  std::vector<std::pair<std::string, std::string>> failed;  ///< scene, its one-line error
  std::size_t shared_files = 0;                             ///< files linked or copied from the input
  std::vector<std::filesystem::path> pictures;              ///< the PNGs written, relative to the output
  double total_s = 0.0;
};

/// Fuses the scenes of a dataroot into 'out' (docs/lidar.md): a nuScenes dataroot sharing every
/// file of the input (hard links where possible) except the fused scenes' LIDAR_TOP sweeps, which
/// it rewrites, plus parmg_fusion/ (fusion.json, <scene>/alignment.csv). Written under a staging
/// name and moved into place whole. InputError before anything is written for: a root that cannot
/// be read, an unknown scene, no LIDAR_TOP sweep in any scene asked, an input that is itself a
/// fused root, an output inside the input (CheckDerivedRoot). A scene that fails is reported in
/// 'failed' and fusion.json, its LIDAR_TOP files are left out (a loader fails on them instead of
/// reading unfused LiDAR), and the others are fused.
FuseRootResult FuseDataroot(const FuseRootRequest& request);

}  // namespace parmg::lidar
