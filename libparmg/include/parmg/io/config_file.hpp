// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "parmg/core/polar_detect.hpp"
#include "parmg/mapping/mapper.hpp"
#include "parmg/model/model_params.hpp"

namespace YAML {
class Node;  // yaml-cpp stays private to parmg_io; only config_file.cpp calls a ConfigKey's read
}  // namespace YAML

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
/// How a spinning radar's polar power becomes scans (docs/spinning-radar.md): detection along
/// range per azimuth, the near band left out, and the sweep cut into virtual sensors ("sectors")
/// that the model and the rasteriser take one at a time, each at its own time and pose.
struct SpinningRadarConfig {
  PolarDetectConfig detect;
  double min_range_m = 2.0;   ///< bins nearer than this are the radar's own near-range band
  double sector_deg = 22.5;   ///< azimuth span of one virtual sensor
  double range_step_m = 0.0;  ///< metres per range bin; 0: the format's own
};

struct ConfigFile {
  MapperConfig mapper;
  SensorModelChoice model;
  std::vector<SensorMount> sensors;
  SpinningRadarConfig spinning;
};

/// One config key, declared once: the YAML reader, `--set`, the "did you mean" suggestions, the
/// effective configuration in summary.json and docs/config.md's key list all come from its entry
/// (the tables are in config_keys.cpp). 'Target' is the struct the key fills: ConfigFile for the
/// host's keys, SensorMount for the keys of one `sensors:` item. Sensor-model params are not here:
/// they pass through as ModelParams and the model validates them.
template <typename Target>
struct ConfigKeyOf {
  std::string path;   ///< Dotted, relative to Target: "grid.resolution_m", "translation".
  std::string type;   ///< For docs: "number", "integer", "boolean", "string", "[x, y, z]", ...
  std::string unit;   ///< "m", "s", "MB", "cells", "log-odds", "m/s", or empty.
  std::string doc;    ///< One line.
  std::string check;  ///< What a value must be, as an error says it ("a positive number"); empty: any.
  /// Its name in summary.json when that is not the path's last part (kept from before the table).
  std::string json_name;
  /// The value in a default Target: the library's own defaults (MapperConfig's initialisers),
  /// which code that never reads a file uses too, so the table does not restate them.
  nlohmann::ordered_json default_value;
  /// Reads 'node' into its member of 'target'; throws InputError saying what is wrong with the
  /// value (not where: the caller prefixes the file and key).
  std::function<void(const YAML::Node& node, Target& target)> read;
  /// The member's value in 'target'.
  std::function<nlohmann::ordered_json(const Target& target)> value;
};
using ConfigKey = ConfigKeyOf<ConfigFile>;
using MountKey = ConfigKeyOf<SensorMount>;

/// The host's keys, in the order of summary.json's "config".
const std::vector<ConfigKey>& ConfigKeys();
/// The keys of one `sensors:` item (`sensors[i].<path>`).
const std::vector<MountKey>& MountKeys();

/// The effective configuration as summary.json records it: every ConfigKeys() entry at its path,
/// and the sensor model's params as given (`sensor_model.params`).
nlohmann::ordered_json EffectiveConfigJson(const ConfigFile& config);

/// The folder of the presets (nuscenes.yaml, thesis.yaml, ...): `../share/parmg/config` next to
/// the running executable when it holds nuscenes.yaml (an installed parmg), else the source tree's
/// `config/`.
std::filesystem::path ConfigPresetDir();

/// The preset called 'name' ("nuscenes"): ConfigPresetDir()/name.yaml, whether it exists or not.
std::filesystem::path PresetPath(const std::string& name);

/// Parses a YAML config. `extends: BASE` names a file next to this one (".yaml" optional) or,
/// when there is none and BASE is a bare name, a preset of ConfigPresetDir(), as `--config` does.
/// Every key is optional; an unknown key is an InputError naming the file,
/// the key and the closest valid key; a bad value names the file, the key and the value.
ConfigFile LoadConfigFile(const std::filesystem::path& path);

/// The same, with `key=value` overrides applied first (`grid.resolution_m=0.125`,
/// `sensor_model.params.penetration=0`, `sensors[0].yaw_deg=2`); values are YAML scalars or flow
/// lists (`[0, 3]`). A malformed override is an InputError naming it; an unknown key or a bad value
/// is caught like one in the file, but named as `--set <key>=<value>: <key>: …`.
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
