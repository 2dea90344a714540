// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <memory>

#include <Eigen/Geometry>

#include "parmg/mapping/mapper.hpp"
#include "parmg/model/model_params.hpp"

namespace parmg {

/// Which sensor model, from where, with which params.
struct SensorModelChoice {
  std::string name = "radar_ism";
  std::string plugin_path;  ///< Empty: find `name` on the plugin search path.
  ModelParams params;
};

/// A radar mount from the config's `sensors:` list.
struct SensorMount {
  std::string name;
  Eigen::Isometry3d ego_from_sensor = Eigen::Isometry3d::Identity();
  /// This sensor's own model (`sensors[i].sensor_model`), when it is not the config's
  /// `sensor_model`: one vehicle can mix radars and models.
  bool has_model = false;
  SensorModelChoice model;
};

/// A parsed config file (config/*.yaml): mapper settings, the sensor model and optional mounts.
struct ConfigFile {
  MapperConfig mapper;
  SensorModelChoice model;
  std::vector<SensorMount> sensors;
};

/// Parses a YAML config. Every key is optional; an unknown key is an InputError naming the file,
/// the key and the closest valid key; a value of the wrong type names the file and key.
ConfigFile LoadConfigFile(const std::filesystem::path& path);

/// The same, with `key=value` overrides applied first (`grid.resolution_m=0.125`,
/// `sensor_model.params.penetration=0`); values are YAML scalars or flow lists (`[0, 3]`).
/// A malformed override is an InputError naming it; an unknown key is caught like one in the file.
ConfigFile LoadConfigFile(const std::filesystem::path& path, const std::vector<std::string>& overrides);

/// The closest of 'candidates' to 'key' by edit distance (for "did you mean" messages).
std::string ClosestKey(const std::string& key, const std::vector<std::string>& candidates);

}  // namespace parmg

namespace parmg {

/// Loads the plugin of 'choice' (by path, or by name on the search path) and creates its model.
std::shared_ptr<const SensorModel> MakeSensorModel(const SensorModelChoice& choice);

/// "model '<name>' from <library path>" for error messages (loads the plugin if it is not yet).
std::string SensorModelLabel(const SensorModelChoice& choice);

/// Sensors from the config's mounts, all with 'model'.
std::vector<SensorSetup> SensorsFromMounts(const std::vector<SensorMount>& mounts,
                                           const std::shared_ptr<const SensorModel>& model);

}  // namespace parmg
