// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace parmg {

/// One sweep of a nuScenes scene (a `sample_data` row): a radar's, with what it needs to be
/// mapped, or another channel's (LIDAR_TOP).
struct NuScenesSweep {
  std::string token;
  std::string channel;  ///< e.g. "RADAR_FRONT"
  std::int64_t stamp_us = 0;
  bool key_frame = false;
  std::string filename;                                               ///< As the table has it, relative to the dataroot
  std::filesystem::path file;                                         ///< Absolute path of the .pcd
  Eigen::Isometry3d world_from_ego = Eigen::Isometry3d::Identity();   ///< ego_pose at the sweep
  Eigen::Isometry3d ego_from_sensor = Eigen::Isometry3d::Identity();  ///< calibrated_sensor
};

/// A scene and all radar sweeps of its radar channels, in timestamp order.
struct NuScenesScene {
  std::string token;
  std::string name;
  std::string description;
  std::string log_location;
  std::vector<NuScenesSweep> sweeps;
};

/// One annotated box of a scene (a `sample_annotation` row) at its sample's time, world frame.
struct NuScenesAnnotation {
  std::string instance;
  std::int64_t stamp_us = 0;
  double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;
  double half_length_m = 0.0, half_width_m = 0.0;  ///< from size [width, length, height]
};

/// The tables of a nuScenes dataroot (`<dataroot>/<version>/*.json`): scene, sample, sample_data,
/// ego_pose, calibrated_sensor, sensor, log. Every failure is an InputError naming the file, the
/// key or the token: a missing or malformed table, a row without a required field, a token that
/// points nowhere, an unknown scene name (with the closest one).
class NuScenesDataset {
 public:
  NuScenesDataset(const std::filesystem::path& dataroot, const std::string& version = "v1.0-mini");
  ~NuScenesDataset();
  NuScenesDataset(NuScenesDataset&&) noexcept;
  NuScenesDataset& operator=(NuScenesDataset&&) noexcept;

  /// Scene names in table order.
  [[nodiscard]] std::vector<std::string> SceneNames() const;

  /// The sweeps of every channel whose name starts with "RADAR_", all sweeps (not only key
  /// frames), sorted by timestamp (ties by channel). Does not read the point clouds; a sweep whose
  /// file is missing is an InputError naming it.
  [[nodiscard]] NuScenesScene Scene(const std::string& name) const;
  /// The same for the channels whose name starts with 'channel_prefix' ("LIDAR_TOP", "CAM_");
  /// without 'require_files', a sweep whose file is missing is listed all the same (its reader
  /// names it later).
  [[nodiscard]] NuScenesScene Scene(const std::string& name, const std::string& channel_prefix,
                                    bool require_files = true) const;

  /// The boxes of every annotation of a scene's samples, by instance and then time; none when the
  /// root has no sample_annotation.json (a root without annotations). InputError naming the file
  /// and row for a malformed row.
  [[nodiscard]] std::vector<NuScenesAnnotation> Annotations(const std::string& scene_name) const;

  /// The table files read (scene.json, sample.json, ...), in the order read: with the sweeps'
  /// files, what a scene's outputs depend on (its fingerprint, docs/map-outputs.md).
  [[nodiscard]] std::vector<std::filesystem::path> TableFiles() const;
  /// The dataroot, absolute.
  [[nodiscard]] const std::filesystem::path& Dataroot() const;

 private:
  struct Tables;
  std::unique_ptr<Tables> tables_;
};

/// Isometry from a nuScenes translation [x, y, z] and rotation [w, x, y, z].
Eigen::Isometry3d NuScenesPose(const std::vector<double>& translation, const std::vector<double>& rotation);

}  // namespace parmg
