// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/sequence_dir.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>

#include <mrpt/poses/CPose3D.h>
#include <mrpt/poses/CPose3DInterpolator.h>
#include <mrpt/poses/CPose3DQuat.h>
#include <yaml-cpp/yaml.h>

#include "csv_poses.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"
#include "yaml_file.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;
using io_detail::Csv;
using io_detail::EgoPoses;
using io_detail::FloatNumber;
using io_detail::Number;
using io_detail::ReadCsv;
using io_detail::ReadEgoPoses;
using io_detail::Stamp;

// A value of sequence.yaml as text; InputError "<where>: <what is wrong>" (YamlString).
std::string TextAt(const YAML::Node& node, const std::string& where) {
  try {
    return YamlString(node);
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
}

// A key of the mapping at 'where' as text; InputError "<where>: a key <what is wrong>".
std::string KeyAt(const YAML::Node& key, const std::string& where) {
  try {
    return YamlString(key);
  } catch (const InputError& e) {
    throw InputError(where + ": a key " + e.what());
  }
}

std::vector<SequenceSensor> ReadSequenceYaml(const fs::path& file, std::string& name) {
  const YAML::Node root = LoadYamlFile(file, "file not found");
  if (!root.IsMap()) throw InputError(file.string() + ": must be a mapping with 'name' and 'sensors'");
  const std::vector<std::string> known = {"name", "sensors"};
  for (const auto& kv : root) {
    const std::string key = KeyAt(kv.first, file.string());
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      throw InputError(file.string() + ": " + key + ": unknown key (did you mean '" + ClosestKey(key, known) + "'?)");
    }
  }
  name = root["name"] ? TextAt(root["name"], file.string() + ": name") : file.parent_path().filename().string();
  const YAML::Node list = root["sensors"];
  if (!list || !list.IsSequence() || list.size() == 0)
    throw InputError(file.string() + ": sensors: needs a list of radars");
  std::vector<SequenceSensor> sensors;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = file.string() + ": sensors[" + std::to_string(i) + "]";
    const YAML::Node s = list[i];
    const std::vector<std::string> keys = {"name", "translation", "rotation", "model"};
    if (!s.IsMap()) throw InputError(where + ": must be a mapping");
    for (const auto& kv : s) {
      const std::string key = KeyAt(kv.first, where);
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        throw InputError(where + "." + key + ": unknown key (did you mean '" + ClosestKey(key, keys) + "'?)");
      }
    }
    SequenceSensor sensor;
    try {
      sensor.name = TextAt(s["name"], where + ".name");
      const auto t = s["translation"] ? s["translation"].as<std::vector<double>>() : std::vector<double>{0, 0, 0};
      const auto q = s["rotation"] ? s["rotation"].as<std::vector<double>>() : std::vector<double>{1, 0, 0, 0};
      if (t.size() != 3) throw InputError(where + ".translation: needs [x, y, z]");
      if (q.size() != 4) throw InputError(where + ".rotation: needs [w, x, y, z]");
      const Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
      if (!(std::abs(quat.norm() - 1.0) < 1e-3)) throw InputError(where + ".rotation: not a unit quaternion");
      sensor.ego_from_sensor.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
      sensor.ego_from_sensor.linear() = quat.normalized().toRotationMatrix();
      sensor.model = s["model"] ? TextAt(s["model"], where + ".model") : "";
    } catch (const YAML::Exception&) {
      throw InputError(where + ": needs name (text), translation [x, y, z] and rotation [w, x, y, z]");
    }
    for (const SequenceSensor& other : sensors) {
      if (other.name == sensor.name) throw InputError(where + ".name: '" + sensor.name + "' is listed twice");
    }
    sensors.push_back(sensor);
  }
  return sensors;
}

// The columns of detections.csv: Cartesian (x, y, z, rcs in dBsm, compensated velocities) or
// polar (range, azimuth, elevation, relative radial speed, rcs in m²); the optional ones -1 if absent.
struct DetectionColumns {
  bool polar = false;
  std::size_t t = 0, sensor = 0;
  std::size_t x = 0, y = 0, z = 0, rcs = 0, vx = 0, vy = 0;
  std::size_t range = 0, az = 0, el = 0, vr = 0, rcs_m2 = 0;
  long dyn = -1, amb = -1, inv = -1, pdh0 = -1, id = -1;
};

// Finds the columns of detections.csv (throws naming the first one missing).
DetectionColumns FindDetectionColumns(const Csv& det) {
  DetectionColumns c;
  c.polar = std::find(det.header.begin(), det.header.end(), "range_m") != det.header.end();
  c.t = det.Column("timestamp_us"), c.sensor = det.Column("sensor");
  if (c.polar) {
    c.range = det.Column("range_m"), c.az = det.Column("azimuth_deg"), c.el = det.Column("elevation_deg");
    c.vr = det.Column("radial_speed_mps"), c.rcs_m2 = det.Column("rcs_m2");
  } else {
    c.x = det.Column("x"), c.y = det.Column("y"), c.z = det.Column("z"), c.rcs = det.Column("rcs");
    c.vx = det.Column("vx_comp"), c.vy = det.Column("vy_comp");
  }
  auto optional = [&](const char* name) -> long {
    const auto it = std::find(det.header.begin(), det.header.end(), name);
    return it == det.header.end() ? -1 : static_cast<long>(it - det.header.begin());
  };
  c.dyn = optional("dyn_prop"), c.amb = optional("ambig_state"), c.inv = optional("invalid_state"),
  c.pdh0 = optional("pdh0"), c.id = optional("id");
  return c;
}

// The columns of detections.csv that PARMG does not read, in header order.
std::vector<std::string> ExtraColumns(const Csv& det) {
  const std::vector<std::string> known = {"timestamp_us",
                                          "sensor",
                                          "x",
                                          "y",
                                          "z",
                                          "rcs",
                                          "vx_comp",
                                          "vy_comp",
                                          "dyn_prop",
                                          "ambig_state",
                                          "invalid_state",
                                          "pdh0",
                                          "id",
                                          "range_m",
                                          "azimuth_deg",
                                          "elevation_deg",
                                          "radial_speed_mps",
                                          "rcs_m2"};
  std::vector<std::string> extra;
  for (const std::string& h : det.header) {
    if (std::find(known.begin(), known.end(), h) == known.end()) extra.push_back(h);
  }
  return extra;
}

// An optional integer column that T holds (int8 quality fields, the int16 id); 'fallback' if the
// column is absent.
template <typename T>
T IntegerField(const Csv& det, std::size_t line, long column, const std::string& text, T fallback) {
  if (column < 0) return fallback;
  const double v = Number(det, line, static_cast<std::size_t>(column), text);
  constexpr double lo = std::numeric_limits<T>::min(), hi = std::numeric_limits<T>::max();
  if (v != std::floor(v) || v < lo || v > hi) {
    throw InputError(det.file.string() + ":" + std::to_string(line) + ": column '" + det.header[column] + "': " + text +
                     " is not an integer in [" + std::to_string(static_cast<int>(lo)) + ", " +
                     std::to_string(static_cast<int>(hi)) + "]");
  }
  return static_cast<T>(v);
}

// A polar detection in Cartesian form, its radial speed ego-motion compensated: the object's
// radial speed = the measured (relative) one plus the sensor's own speed along the line of sight,
// the sensor's velocity from the poses ±20 ms.
void ReadPolarDetection(const Csv& det, std::size_t line, const std::vector<std::string>& f, const DetectionColumns& c,
                        const EgoPoses& ego, const Eigen::Isometry3d& mount, const Eigen::Isometry3d& world_from_ego,
                        std::int64_t t, RadarDetection& d) {
  const double range = FloatNumber(det, line, c.range, f[c.range]);
  const double az = Number(det, line, c.az, f[c.az]) * M_PI / 180.0;
  const double el = Number(det, line, c.el, f[c.el]) * M_PI / 180.0;
  const double vr = FloatNumber(det, line, c.vr, f[c.vr]);
  const double rcs_m2 = Number(det, line, c.rcs_m2, f[c.rcs_m2]);
  if (!(range >= 0.0)) {
    throw InputError(det.file.string() + ":" + std::to_string(line) + ": column 'range_m': " + f[c.range] +
                     " is negative");
  }
  if (!(rcs_m2 > 0.0)) {
    throw InputError(det.file.string() + ":" + std::to_string(line) + ": column 'rcs_m2': " + f[c.rcs_m2] +
                     " must be positive (linear m², converted to dBsm)");
  }
  const Eigen::Vector3d u(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  d.x_m = static_cast<float>(range * u.x());
  d.y_m = static_cast<float>(range * u.y());
  d.z_m = static_cast<float>(range * u.z());
  d.rcs_dbsm = static_cast<float>(10.0 * std::log10(rcs_m2));
  const std::int64_t t0 = std::max(ego.first, t - 20000), t1 = std::min(ego.last, t + 20000);
  Eigen::Vector3d v_sensor = Eigen::Vector3d::Zero();
  if (t1 > t0) {
    v_sensor = ((ego.At(t1) * mount).translation() - (ego.At(t0) * mount).translation()) /
               (static_cast<double>(t1 - t0) * 1e-6);
  }
  const Eigen::Isometry3d world_from_sensor = world_from_ego * mount;
  const double v_comp = vr + v_sensor.dot(world_from_sensor.linear() * u);
  d.vx_mps = static_cast<float>(vr * u.x());
  d.vy_mps = static_cast<float>(vr * u.y());
  d.vx_comp_mps = static_cast<float>(v_comp * u.x());
  d.vy_comp_mps = static_cast<float>(v_comp * u.y());
}

// A Cartesian detection as it stands in the file.
void ReadCartesianDetection(const Csv& det, std::size_t line, const std::vector<std::string>& f,
                            const DetectionColumns& c, RadarDetection& d) {
  d.x_m = FloatNumber(det, line, c.x, f[c.x]);
  d.y_m = FloatNumber(det, line, c.y, f[c.y]);
  d.z_m = FloatNumber(det, line, c.z, f[c.z]);
  d.rcs_dbsm = FloatNumber(det, line, c.rcs, f[c.rcs]);
  d.vx_comp_mps = FloatNumber(det, line, c.vx, f[c.vx]);
  d.vy_comp_mps = FloatNumber(det, line, c.vy, f[c.vy]);
}

// The optional quality fields and id of a detection (the ARS 408 defaults where absent).
void ReadQualityFields(const Csv& det, std::size_t line, const std::vector<std::string>& f, const DetectionColumns& c,
                       RadarDetection& d) {
  d.dyn_prop = IntegerField<std::int8_t>(det, line, c.dyn, c.dyn < 0 ? "" : f[c.dyn], 1);
  d.ambig_state = IntegerField<std::int8_t>(det, line, c.amb, c.amb < 0 ? "" : f[c.amb], 3);
  d.invalid_state = IntegerField<std::int8_t>(det, line, c.inv, c.inv < 0 ? "" : f[c.inv], 0);
  d.pdh0 = IntegerField<std::int8_t>(det, line, c.pdh0, c.pdh0 < 0 ? "" : f[c.pdh0], 1);
  d.id = IntegerField<std::int16_t>(det, line, c.id, c.id < 0 ? "" : f[c.id], d.id);
}

// The index of the sensor named on a detection's line (throws naming the closest one if unknown).
std::size_t SensorOf(const Csv& det, std::size_t line, const std::string& name,
                     const std::map<std::string, std::size_t>& sensor_index, const Sequence& seq) {
  const auto s = sensor_index.find(name);
  if (s == sensor_index.end()) {
    std::vector<std::string> names;
    for (const SequenceSensor& x : seq.sensors) names.push_back(x.name);
    throw InputError(det.file.string() + ":" + std::to_string(line) + ": sensor '" + name +
                     "' is not in sequence.yaml (closest: '" + ClosestKey(name, names) + "')");
  }
  return s->second;
}

}  // namespace

Sequence LoadSequenceDir(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + ": not a directory");
  Sequence seq;
  seq.sensors = ReadSequenceYaml(dir / "sequence.yaml", seq.name);
  const EgoPoses ego = ReadEgoPoses(dir / "ego_poses.csv");

  // Detections: one cycle per (timestamp_us, sensor).
  const Csv det = ReadCsv(dir / "detections.csv");
  const DetectionColumns c = FindDetectionColumns(det);
  seq.extra_columns = ExtraColumns(det);
  std::map<std::string, std::size_t> sensor_index;
  for (std::size_t i = 0; i < seq.sensors.size(); ++i) sensor_index[seq.sensors[i].name] = i;
  std::map<std::pair<std::int64_t, std::size_t>, std::size_t> cycle_of;  // (stamp, sensor) -> scan index
  for (const auto& [line, f] : det.rows) {
    const std::int64_t t = Stamp(det, line, c.t, f[c.t]);
    const std::size_t sensor = SensorOf(det, line, f[c.sensor], sensor_index, seq);
    auto [it, inserted] = cycle_of.emplace(std::make_pair(t, sensor), seq.scans.size());
    if (inserted) {
      if (t < ego.first || t > ego.last) {
        throw InputError(det.file.string() + ":" + std::to_string(line) + ": cycle at " + std::to_string(t) +
                         " us is outside the ego poses [" + std::to_string(ego.first) + ", " +
                         std::to_string(ego.last) + "] us (no extrapolation)");
      }
      SequenceScan scan;
      scan.scan.sensor = f[c.sensor];
      scan.scan.stamp_us = t;
      scan.world_from_ego = ego.At(t);  // t is within the pose range (checked above)
      seq.scans.push_back(std::move(scan));
    }
    RadarDetection d;
    if (c.polar) {
      ReadPolarDetection(det, line, f, c, ego, seq.sensors[sensor].ego_from_sensor,
                         seq.scans[it->second].world_from_ego, t, d);
    } else {
      ReadCartesianDetection(det, line, f, c, d);
    }
    ReadQualityFields(det, line, f, c, d);
    seq.scans[it->second].scan.detections.push_back(d);
  }
  std::stable_sort(seq.scans.begin(), seq.scans.end(), [&](const SequenceScan& a, const SequenceScan& b) {
    return a.scan.stamp_us != b.scan.stamp_us ? a.scan.stamp_us < b.scan.stamp_us
                                              : sensor_index[a.scan.sensor] < sensor_index[b.scan.sensor];
  });
  return seq;
}

}  // namespace parmg
