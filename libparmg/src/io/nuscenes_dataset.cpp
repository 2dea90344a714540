// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/nuscenes_dataset.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <type_traits>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

// One table: its rows by token, and the file it came from (for messages).
struct Table {
  fs::path file;
  std::vector<Json> rows;
  std::unordered_map<std::string, std::size_t> by_token;

  const Json& Row(const std::string& token, const std::string& referrer) const {
    const auto it = by_token.find(token);
    if (it == by_token.end()) {
      throw InputError(file.string() + ": no row with token '" + token + "' (referenced by " + referrer + ")");
    }
    return rows[it->second];
  }
};

Table LoadTable(const fs::path& dir, const std::string& name) {
  Table t;
  t.file = dir / (name + ".json");
  std::error_code ec;
  if (!fs::is_regular_file(t.file, ec)) throw InputError(t.file.string() + ": table not found");
  std::ifstream in(t.file);
  Json doc;
  try {
    doc = Json::parse(in);
  } catch (const Json::exception& e) {
    throw InputError(t.file.string() + ": not valid JSON: " + e.what());
  }
  if (!doc.is_array()) throw InputError(t.file.string() + ": a table must be a JSON array of rows");
  t.rows.reserve(doc.size());
  for (std::size_t i = 0; i < doc.size(); ++i) {
    Json& row = doc[i];
    if (!row.is_object() || !row.contains("token") || !row["token"].is_string()) {
      throw InputError(t.file.string() + ": row " + std::to_string(i) + " has no string 'token'");
    }
    const std::string token = row["token"].get<std::string>();
    if (!t.by_token.emplace(token, t.rows.size()).second) {
      throw InputError(t.file.string() + ": token '" + token + "' appears twice");
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

// Whether a JSON value is one nlohmann converts to T without changing it: its get<T>() also turns
// booleans into numbers, and floating-point numbers into integers by a cast (undefined for
// 1e300), and the timestamps are integers.
template <typename T>
bool HoldsExactly(const Json& v) {
  if constexpr (std::is_same_v<T, std::int64_t>) {
    return v.is_number_integer() &&
           (!v.is_number_unsigned() ||
            v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()));
  } else if constexpr (std::is_same_v<T, std::vector<double>>) {
    return v.is_array() && std::all_of(v.begin(), v.end(), [](const Json& x) { return x.is_number(); });
  } else {
    return true;  // strings and booleans: get<T>() throws for anything else
  }
}

template <typename T>
T Field(const Table& table, const Json& row, const char* key) {
  const std::string token = row["token"].get<std::string>();
  if (!row.contains(key)) throw InputError(table.file.string() + ": row '" + token + "' has no field '" + key + "'");
  const Json& value = row[key];
  try {
    if (HoldsExactly<T>(value)) return value.get<T>();
  } catch (const Json::exception&) {
  }
  throw InputError(table.file.string() + ": row '" + token + "' field '" + key + "' has the wrong type");
}

// An optional text field: "" when it is absent or null.
std::string OptionalText(const Table& table, const Json& row, const char* key) {
  if (!row.contains(key) || row[key].is_null()) return "";
  return Field<std::string>(table, row, key);
}

Eigen::Isometry3d PoseOf(const Table& table, const Json& row) {
  const auto t = Field<std::vector<double>>(table, row, "translation");
  const auto q = Field<std::vector<double>>(table, row, "rotation");
  const std::string where = table.file.string() + ": row '" + row["token"].get<std::string>() + "'";
  if (t.size() != 3 || q.size() != 4)
    throw InputError(where + " needs translation [x, y, z] and rotation [w, x, y, z]");
  // As sequence directories and config mounts have it: a rotation that is no unit quaternion
  // (all zeros, say, which Eigen would turn into the identity) is a broken row, not a rotation.
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(std::abs(norm - 1.0) < 1e-3)) throw InputError(where + ": rotation is not a unit quaternion");
  const Eigen::Isometry3d pose = NuScenesPose(t, q);
  if (!pose.matrix().allFinite()) throw InputError(where + " has a non-finite pose");
  return pose;
}

}  // namespace

Eigen::Isometry3d NuScenesPose(const std::vector<double>& translation, const std::vector<double>& rotation) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(translation[0], translation[1], translation[2]);
  pose.linear() =
      Eigen::Quaterniond(rotation[0], rotation[1], rotation[2], rotation[3]).normalized().toRotationMatrix();
  return pose;
}

struct NuScenesDataset::Tables {
  fs::path dataroot;
  Table scene, sample, sample_data, ego_pose, calibrated_sensor, sensor, log;
  // sample_data's rows by scene token, made once on the first Scene() (a dataset of 850 scenes
  // would otherwise walk all of sample_data for each): every row's sample is resolved then, so a
  // broken row fails every scene's lookup, as a walk of the table did.
  std::once_flag indexed;
  std::unordered_map<std::string, std::vector<std::size_t>> rows_by_scene;

  void Index() {
    std::call_once(indexed, [this] {
      std::unordered_map<std::string, std::vector<std::size_t>> index;
      for (std::size_t i = 0; i < sample_data.rows.size(); ++i) {
        const Json& row = sample_data.rows[i];
        const std::string token = Field<std::string>(sample_data, row, "token");
        const std::string sample_token = Field<std::string>(sample_data, row, "sample_token");
        const Json& s = sample.Row(sample_token, "sample_data '" + token + "'");
        index[Field<std::string>(sample, s, "scene_token")].push_back(i);
      }
      rows_by_scene = std::move(index);
    });
  }
};

NuScenesDataset::NuScenesDataset(const fs::path& dataroot, const std::string& version)
    : tables_(std::make_unique<Tables>()) {
  std::error_code ec;
  const fs::path dir = dataroot / version;
  if (!fs::is_directory(dir, ec)) {
    throw InputError(dir.string() + ": no nuScenes tables (is the dataroot or --version right?)");
  }
  Tables& t = *tables_;
  t.dataroot = fs::absolute(dataroot, ec);
  t.scene = LoadTable(dir, "scene");
  t.sample = LoadTable(dir, "sample");
  t.sample_data = LoadTable(dir, "sample_data");
  t.ego_pose = LoadTable(dir, "ego_pose");
  t.calibrated_sensor = LoadTable(dir, "calibrated_sensor");
  t.sensor = LoadTable(dir, "sensor");
  t.log = LoadTable(dir, "log");
}

std::vector<fs::path> NuScenesDataset::TableFiles() const {
  const Tables& t = *tables_;
  return {t.scene.file,  t.sample.file, t.sample_data.file, t.ego_pose.file, t.calibrated_sensor.file,
          t.sensor.file, t.log.file};
}

const fs::path& NuScenesDataset::Dataroot() const {
  return tables_->dataroot;
}

NuScenesDataset::~NuScenesDataset() = default;
NuScenesDataset::NuScenesDataset(NuScenesDataset&&) noexcept = default;
NuScenesDataset& NuScenesDataset::operator=(NuScenesDataset&&) noexcept = default;

std::vector<std::string> NuScenesDataset::SceneNames() const {
  std::vector<std::string> names;
  for (const Json& row : tables_->scene.rows) names.push_back(Field<std::string>(tables_->scene, row, "name"));
  return names;
}

NuScenesScene NuScenesDataset::Scene(const std::string& name) const {
  return Scene(name, "RADAR_");
}

NuScenesScene NuScenesDataset::Scene(const std::string& name, const std::string& channel_prefix,
                                     bool require_files) const {
  const Tables& t = *tables_;
  const Json* scene_row = nullptr;
  for (const Json& row : t.scene.rows) {
    if (Field<std::string>(t.scene, row, "name") == name) scene_row = &row;
  }
  if (scene_row == nullptr) {
    throw InputError(t.scene.file.string() + ": no scene named '" + name + "' (closest: '" +
                     ClosestKey(name, SceneNames()) + "')");
  }
  NuScenesScene scene;
  scene.token = Field<std::string>(t.scene, *scene_row, "token");
  scene.name = name;
  scene.description = OptionalText(t.scene, *scene_row, "description");
  const std::string log_token = Field<std::string>(t.scene, *scene_row, "log_token");
  scene.log_location = OptionalText(t.log, t.log.Row(log_token, "scene '" + name + "'"), "location");

  // Every sample_data row whose sample belongs to this scene and whose channel has the prefix.
  std::map<std::string, std::string> channel_of_calibration;
  tables_->Index();
  const auto rows = t.rows_by_scene.find(scene.token);
  static const std::vector<std::size_t> kNone;
  for (const std::size_t index : rows == t.rows_by_scene.end() ? kNone : rows->second) {
    const Json& row = t.sample_data.rows[index];
    const std::string token = Field<std::string>(t.sample_data, row, "token");
    const std::string calibration_token = Field<std::string>(t.sample_data, row, "calibrated_sensor_token");
    const Json& calibration = t.calibrated_sensor.Row(calibration_token, "sample_data '" + token + "'");
    auto channel = channel_of_calibration.find(calibration_token);
    if (channel == channel_of_calibration.end()) {
      const std::string sensor_token = Field<std::string>(t.calibrated_sensor, calibration, "sensor_token");
      const Json& sensor = t.sensor.Row(sensor_token, "calibrated_sensor '" + calibration_token + "'");
      channel =
          channel_of_calibration.emplace(calibration_token, Field<std::string>(t.sensor, sensor, "channel")).first;
    }
    if (channel->second.rfind(channel_prefix, 0) != 0) continue;

    NuScenesSweep sweep;
    sweep.token = token;
    sweep.channel = channel->second;
    sweep.stamp_us = Field<std::int64_t>(t.sample_data, row, "timestamp");
    sweep.key_frame = Field<bool>(t.sample_data, row, "is_key_frame");
    sweep.filename = Field<std::string>(t.sample_data, row, "filename");
    sweep.file = t.dataroot / sweep.filename;
    const std::string pose_token = Field<std::string>(t.sample_data, row, "ego_pose_token");
    sweep.world_from_ego = PoseOf(t.ego_pose, t.ego_pose.Row(pose_token, "sample_data '" + token + "'"));
    sweep.ego_from_sensor = PoseOf(t.calibrated_sensor, calibration);
    std::error_code ec;
    if (require_files && !fs::is_regular_file(sweep.file, ec)) {
      throw InputError(sweep.file.string() + ": " +
                       (channel_prefix == "RADAR_" ? "radar sweep" : channel->second + " sweep") + " of sample_data '" +
                       token + "' not found");
    }
    scene.sweeps.push_back(std::move(sweep));
  }
  std::sort(scene.sweeps.begin(), scene.sweeps.end(), [](const NuScenesSweep& a, const NuScenesSweep& b) {
    return a.stamp_us != b.stamp_us ? a.stamp_us < b.stamp_us : a.channel < b.channel;
  });
  return scene;
}

std::vector<NuScenesAnnotation> NuScenesDataset::Annotations(const std::string& scene_name) const {
  const Tables& t = *tables_;
  const fs::path dir = t.sample.file.parent_path();
  std::error_code ec;
  if (!fs::is_regular_file(dir / "sample_annotation.json", ec)) return {};
  const Table annotations = LoadTable(dir, "sample_annotation");
  const std::string scene_token = Scene(scene_name, "LIDAR_TOP", false).token;
  std::vector<NuScenesAnnotation> out;
  for (const Json& row : annotations.rows) {
    const std::string token = Field<std::string>(annotations, row, "token");
    const Json& sample =
        t.sample.Row(Field<std::string>(annotations, row, "sample_token"), "sample_annotation '" + token + "'");
    if (Field<std::string>(t.sample, sample, "scene_token") != scene_token) continue;
    const Eigen::Isometry3d pose = PoseOf(annotations, row);
    const auto size = Field<std::vector<double>>(annotations, row, "size");
    if (size.size() != 3 || !(size[0] >= 0.0 && size[1] >= 0.0) || !std::isfinite(size[0] + size[1]))
      throw InputError(annotations.file.string() + ": row '" + token + "' needs size [width, length, height] >= 0");
    NuScenesAnnotation a;
    a.instance = Field<std::string>(annotations, row, "instance_token");
    a.stamp_us = Field<std::int64_t>(t.sample, sample, "timestamp");
    a.x_m = pose.translation().x();
    a.y_m = pose.translation().y();
    a.yaw_rad = std::atan2(pose.linear()(1, 0), pose.linear()(0, 0));
    a.half_width_m = size[0] / 2.0;
    a.half_length_m = size[1] / 2.0;
    out.push_back(std::move(a));
  }
  std::sort(out.begin(), out.end(), [](const NuScenesAnnotation& a, const NuScenesAnnotation& b) {
    return a.instance != b.instance ? a.instance < b.instance : a.stamp_us < b.stamp_us;
  });
  return out;
}

}  // namespace parmg
