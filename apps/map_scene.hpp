// SPDX-License-Identifier: BSD-3-Clause
// Mapping one scene: shared by `parmg map` and `parmg demo`.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "parmg/core/accuracy.hpp"
#include "parmg/core/radar_scan.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/io/ground_truth.hpp"
#include "parmg/io/nuscenes_dataset.hpp"

namespace parmg::cli {

struct MapOptions {
  std::string input;
  std::string out = "out/map";
  std::string config = DefaultConfig();
  std::vector<std::string> sets;
  std::vector<std::string> scenes;
  std::string version = "v1.0-mini";
  int jobs = 1;
  bool force = false;
  double cadence_hz = 0.0;  // 0: every key frame (nuScenes), 2 Hz (sequences)
  bool frames_3d = false;
  bool ground_truth = true;  // score against parmg_ground_truth/<scene>/ when the dataroot has it
  bool scores_only = false;  // write nothing, render only the scored views (parmg bench --quality)
};

// One radar cycle of a scene, with what is needed to read and place it.
struct Cycle {
  std::string sensor;
  std::int64_t stamp_us = 0;
  Eigen::Isometry3d world_from_ego = Eigen::Isometry3d::Identity();
  bool key_frame = false;
  std::filesystem::path pcd;               // nuScenes: read when integrated
  std::vector<RadarDetection> detections;  // sequence directories: already read
};

struct SceneInput {
  std::string name;
  std::string format;  // "nuscenes" | "sequence"
  std::vector<SensorMount> mounts;
  std::map<std::string, std::string> models;  // per-sensor model names (sequence.yaml), if any
  std::vector<Cycle> cycles;
  bool key_frames = false;  // emit at key frames (nuScenes) or at the cadence (sequences)
};

SceneInput FromNuScenes(const NuScenesDataset& data, const std::string& name);
SceneInput FromSequence(const std::filesystem::path& dir);

struct Progress {
  std::mutex mutex;
  bool tty = false;
  std::size_t scenes = 0;
  std::atomic<std::size_t> done{0};
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();

  Progress();
  void Line(const std::string& text);
  void Status(const std::string& scene, std::size_t scan, std::size_t scans, double scans_per_s);
};

// What a caller adds to a scene's mapping.
struct SceneExtras {
  std::shared_ptr<const GroundTruth> ground_truth;  // score emitted frames against it
  std::string ground_truth_path;
  // Sensors with their own model (the config's sensors[i].sensor_model), made once by the caller.
  struct OwnModel {
    std::shared_ptr<const SensorModel> model;
    std::string name;   // for summary.json
    std::string label;  // for error messages: SensorModelLabel
  };
  std::map<std::string, OwnModel> sensor_models;
  // Called after every integrated scan with the ego view of the accumulated map.
  std::function<void(const EgoGrid& view, const Cycle& cycle)> on_view;
};

// The accuracy scores, by name, in the order of metrics.csv and summary.json.
const std::vector<std::pair<const char*, double AccuracyMetrics::*>>& AccuracyScores();

// Maps one scene into 'dir' (frames/, metrics.csv, summary.json, final.*); returns its summary.
nlohmann::ordered_json MapScene(const SceneInput& in, const ConfigFile& config,
                                const std::shared_ptr<const SensorModel>& config_model,
                                const std::filesystem::path& dir, const MapOptions& opt,
                                const std::string& input_identity, Progress& progress, const SceneExtras& extras = {});

}  // namespace parmg::cli
