// SPDX-License-Identifier: BSD-3-Clause
// Mapping one scene (docs/map-outputs.md): what `parmg map`, `parmg demo` and `parmg bench
// --quality` run per scene. Reads the scene's scans, maps them, scores emitted frames against
// visible ground truth, writes the outputs and returns a typed summary; summary.json is that
// summary as JSON (SummaryJson).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "parmg/core/accuracy.hpp"
#include "parmg/core/ego_view.hpp"
#include "parmg/core/metrics.hpp"
#include "parmg/core/radar_scan.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/io/ground_truth.hpp"
#include "parmg/io/lidar_reference.hpp"
#include "parmg/io/navtech_polar.hpp"
#include "parmg/io/nuscenes_dataset.hpp"

namespace parmg::pipeline {

/// One radar cycle of a scene, with what is needed to read and place it.
struct Cycle {
  std::string sensor;
  std::int64_t stamp_us = 0;
  Eigen::Isometry3d world_from_ego = Eigen::Isometry3d::Identity();
  bool key_frame = false;
  std::filesystem::path pcd;               ///< nuScenes: read when integrated
  std::vector<RadarDetection> detections;  ///< sequence directories: already read
  /// Where the views drawn after this cycle stand, if not at its own pose (a spinning radar's
  /// sector: at its sweep's stamp).
  std::optional<Eigen::Isometry3d> view_world_from_ego;
};

/// A scene to map: its radars, their cycles in time order, and how frames are emitted.
struct SceneInput {
  std::string name;
  std::string format;  ///< "nuscenes" | "sequence" | "oxford" | "radiate"
  std::vector<SensorMount> mounts;
  std::map<std::string, std::string> models;  ///< per-sensor model names (sequence.yaml), if any
  std::vector<Cycle> cycles;
  bool key_frames = false;  ///< emit at key frames (nuScenes) or at the cadence (sequences)
  /// The files the scene is read from (nuScenes: the tables and the scene's radar files; a
  /// sequence: its three files) and the folder they are named relative to in the fingerprint.
  std::filesystem::path root;
  std::vector<std::filesystem::path> sources;
  /// A LiDAR stream the folder carries (RADIATE's velo_lidar), for --reference lidar; else why not.
  std::shared_ptr<const LidarReferenceInput> lidar;
  std::string no_lidar;
  /// Seconds spent reading the input before the run (a sequence's files, a spinning radar's PNGs
  /// and their detection): the run adds them to its read stage and total.
  double read_s = 0.0;
};

/// A scene of a nuScenes dataroot; InputError for a calibration that changes or no sweeps.
SceneInput FromNuScenes(const NuScenesDataset& data, const std::string& name);
/// A sequence directory (sequence.yaml); InputError when it holds no detection.
SceneInput FromSequence(const std::filesystem::path& dir);
/// A spinning-radar folder as it ships (Oxford format or RADIATE; parmg/io/navtech_polar.hpp):
/// each sweep's azimuths detected along range and cut into sectors of 'spinning.sector_deg', one
/// virtual sensor each (navtech_s00, ...) at the vehicle origin, integrated at the sector's mean
/// time and pose; every detection placed by the pose at its own azimuth's time; views at the
/// sweep's stamp. InputError naming the file: see OpenNavtechFolder, ReadNavtechSweep and a sweep
/// outside the poses.
SceneInput FromNavtech(const std::filesystem::path& dir, const SpinningRadarConfig& spinning, double max_range_m);

/// How a scene is run.
struct SceneRunOptions {
  double cadence_hz = 0.0;            ///< 0: every key frame (nuScenes), 2 Hz (sequences)
  bool frames_3d = false;             ///< PCD, .bt and .ot for every emitted frame, not only the final one
  bool scores_only = false;           ///< write nothing, render only the scored views (parmg bench --quality)
  std::string input_path;             ///< how summary.json names the input
  std::string version = "v1.0-mini";  ///< the nuScenes version summary.json records
};

/// What a caller adds to a scene's mapping.
struct SceneExtras {
  std::shared_ptr<const GroundTruth> ground_truth;  ///< score emitted frames against it
  std::string ground_truth_path;
  /// Score against the drive's own LiDAR instead (docs/map-outputs.md, "Scores against the
  /// drive's own LiDAR"); wins over 'ground_truth'.
  std::shared_ptr<const LidarReferenceInput> lidar_reference;
  /// Score against a spinning radar's own dense scans instead (docs/spinning-radar.md); wins over both.
  std::shared_ptr<const DenseScanReference> scan_reference;
  /// Why a scene asked to be scored is not: summary.json's accuracy.not_scored (the scene is mapped).
  std::string not_scored;
  /// Sensors with their own model (the config's sensors[i].sensor_model), made once by the caller.
  struct OwnModel {
    std::shared_ptr<const SensorModel> model;
    std::string name;   ///< for summary.json
    std::string label;  ///< for error messages: SensorModelLabel
  };
  std::map<std::string, OwnModel> sensor_models;
  /// Called after an integrated scan with the ego view of the accumulated map: after every scan
  /// for which 'view_wanted' says yes (every scan without it). An ego view is drawn only where one
  /// is written, scored or wanted here.
  std::function<void(const EgoGrid& view, const Cycle& cycle)> on_view;
  std::function<bool(const Cycle& cycle)> view_wanted;
  /// summary.json's "fingerprint" when the caller has it already (FingerprintJson of
  /// SceneFingerprint, fingerprint.hpp); null: RunScene computes it.
  nlohmann::ordered_json fingerprint;
  /// Called every 25 scans, from the first: scans integrated, of how many, at what rate.
  std::function<void(std::size_t scan, std::size_t scans, double scans_per_s)> on_progress;
};

/// The accuracy scores, by name, in the order of metrics.csv and summary.json.
const std::vector<std::pair<const char*, double AccuracyMetrics::*>>& AccuracyScores();

/// Which model mapped a sensor, and where that choice came from.
struct SensorUse {
  std::string name;
  std::string model;
  std::string from;  ///< "config sensor_model" | "sequence.yaml" | "config sensors[].sensor_model"
};

/// What a scene's run did and how good the map came out: summary.json, typed.
struct SceneSummary {
  std::string scene;
  std::string format;      ///< of the input: "nuscenes" | "sequence"
  std::string input_path;  ///< SceneRunOptions::input_path
  std::string version;     ///< the nuScenes version; empty for a sequence
  ConfigFile config;       ///< the effective configuration
  std::vector<SensorUse> sensors;
  double resolution_m = 0.0;  ///< of the ego view
  std::int64_t size_cells = 0;
  struct Counts {
    std::size_t scans = 0, frames = 0, points_in = 0, points_kept = 0, sensors = 0;
  } counts;
  struct Timings {
    double total_s = 0.0, update_ms_median = 0.0, update_ms_total = 0.0;
    /// Where the scene's time went, in seconds (summary.json timings.stages_s): reading the radar
    /// files, the mapper's integration, the visible ground truth's ray casting, drawing ego views,
    /// the per-scan metrics (the map's and the raw baseline's), scoring emitted frames, writing
    /// outputs (frames, final exports, metrics.csv, summary.json); 'other' is the rest of total_s.
    struct Stages {
      double read = 0.0, integrate = 0.0, truth = 0.0, views = 0.0, metrics = 0.0, scoring = 0.0, outputs = 0.0,
             other = 0.0;
    } stages;
    /// Scans whose map metrics were counted on a drawn view because the records' entropy was too
    /// near a rounding edge of metrics.csv's six digits (parmg/core/cell_stats.hpp).
    std::size_t metrics_recounted = 0;
    /// The process's peak resident memory (VmHWM) when the scene was done, in MB: with --jobs N,
    /// that of all the scenes mapped at the same time.
    double peak_rss_mb = 0.0;
  } timings;
  GridMetrics final_metrics;      ///< of the map's last ego view
  GridMetrics final_raw_metrics;  ///< of the raw-detection baseline on the same grid
  struct Accuracy {
    std::string reference = "ground_truth";  ///< "ground_truth", "lidar" or "radar_scan"
    std::string ground_truth;                ///< its folder (the dataroot for "lidar")
    std::string not_scored;                  ///< why nothing was scored; then nothing else is set
    std::size_t lidar_sweeps = 0;            ///< "lidar": the sweeps read
    std::size_t frames_scored = 0;
    AccuracyMetrics final;  ///< the last scan's view
    /// The mean of each AccuracyScores() entry over the scored frames that define it (NaN: none);
    /// the counts are not averaged and stay 0.
    AccuracyMetrics mean_over_frames;
  };
  std::optional<Accuracy> accuracy;  ///< without ground truth: none
  /// What made the outputs (fingerprint.hpp): summary.json's "fingerprint".
  nlohmann::ordered_json fingerprint;
  bool complete = true;
  /// Every file written (frames, final.*, metrics.csv, summary.json), in the order written.
  std::vector<std::filesystem::path> written;
};

/// This process's peak resident set so far (VmHWM, which a new program starts afresh), in MB; 0
/// where /proc does not say.
double PeakRssMb();

/// The summary as summary.json holds it (schema parmg.map-summary/1, docs/map-outputs.md).
nlohmann::ordered_json SummaryJson(const SceneSummary& summary);

/// Maps one scene into 'dir' (frames/, metrics.csv, summary.json, final.*; nothing with
/// options.scores_only) and returns its summary. 'config_model' is the config's sensor model,
/// made once by the caller (models are stateless and may be shared between threads).
SceneSummary RunScene(const SceneInput& in, const ConfigFile& config,
                      const std::shared_ptr<const SensorModel>& config_model, const std::filesystem::path& dir,
                      const SceneRunOptions& options, const SceneExtras& extras = {});

}  // namespace parmg::pipeline
