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

#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"
#include "yaml_file.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

// A CSV file read line by line; fields split at commas (the format has no quoting).
struct Csv {
  fs::path file;
  std::vector<std::string> header;
  std::vector<std::pair<std::size_t, std::vector<std::string>>> rows;  // (line number, fields)

  std::size_t Column(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw InputError(file.string() + ": header lacks the column '" + name + "'");
    return static_cast<std::size_t>(it - header.begin());
  }
};

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    std::string field = line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto b = field.find_first_not_of(" \t\r");
    const auto e = field.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? std::string() : field.substr(b, e - b + 1));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

Csv ReadCsv(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file.string() + ": file not found");
  std::ifstream in(file);
  Csv csv;
  csv.file = file;
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    std::vector<std::string> fields = Split(line);
    if (csv.header.empty()) {
      csv.header = std::move(fields);
      continue;
    }
    if (fields.size() != csv.header.size()) {
      throw InputError(file.string() + ":" + std::to_string(number) + ": " + std::to_string(fields.size()) +
                       " fields, the header has " + std::to_string(csv.header.size()));
    }
    csv.rows.emplace_back(number, std::move(fields));
  }
  if (csv.header.empty()) throw InputError(file.string() + ": empty (no header line)");
  return csv;
}

double Number(const Csv& csv, std::size_t line, std::size_t column, const std::string& text) {
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v)) {
    throw InputError(csv.file.string() + ":" + std::to_string(line) + ": column '" + csv.header[column] + "': '" +
                     text + "' is not a finite number");
  }
  return v;
}

// A finite number that a float (a detection's fields) holds.
float FloatNumber(const Csv& csv, std::size_t line, std::size_t column, const std::string& text) {
  const double v = Number(csv, line, column, text);
  if (std::abs(v) > std::numeric_limits<float>::max()) {
    throw InputError(csv.file.string() + ":" + std::to_string(line) + ": column '" + csv.header[column] + "': '" +
                     text + "' does not fit a 32-bit float");
  }
  return static_cast<float>(v);
}

// MRPT's clock counts 100 ns ticks in 64 bits: the timestamps it can hold, in microseconds.
constexpr std::int64_t kMaxStampUs = std::numeric_limits<std::int64_t>::max() / 10;

std::int64_t Stamp(const Csv& csv, std::size_t line, std::size_t column, const std::string& text) {
  std::int64_t v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size()) {
    throw InputError(csv.file.string() + ":" + std::to_string(line) + ": column '" + csv.header[column] + "': '" +
                     text + "' is not an integer timestamp in microseconds");
  }
  if (v > kMaxStampUs || v < -kMaxStampUs) {
    throw InputError(csv.file.string() + ":" + std::to_string(line) + ": column '" + csv.header[column] + "': " + text +
                     " us is beyond the +-" + std::to_string(kMaxStampUs) + " us that MRPT's clock holds");
  }
  return v;
}

mrpt::Clock::time_point TimeOf(std::int64_t stamp_us) {
  return mrpt::Clock::time_point(
      std::chrono::duration_cast<mrpt::Clock::duration>(std::chrono::microseconds(stamp_us)));
}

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

// The ego poses of ego_poses.csv, interpolated by MRPT within [first, last].
struct EgoPoses {
  fs::path file;
  mrpt::poses::CPose3DInterpolator path;
  std::int64_t first = 0, last = 0;

  // World pose of the ego at t (clamped to the pose range).
  [[nodiscard]] Eigen::Isometry3d At(std::int64_t t) const {
    mrpt::poses::CPose3D pose;
    bool valid = false;
    path.interpolate(TimeOf(std::clamp(t, first, last)), pose, valid);
    if (!valid) throw InputError(file.string() + ": cannot interpolate a pose at " + std::to_string(t) + " us");
    Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
    const auto r = pose.getRotationMatrix();
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) out.linear()(a, b) = r(a, b);
    }
    out.translation() = Eigen::Vector3d(pose.x(), pose.y(), pose.z());
    // Finite poses can interpolate to infinite ones (1e308 to -1e308 overflows).
    if (!out.matrix().allFinite()) {
      throw InputError(file.string() + ": the pose interpolated at " + std::to_string(t) + " us is not finite");
    }
    return out;
  }
};

// Ego poses: strictly increasing timestamps, unit quaternions.
EgoPoses ReadEgoPoses(const fs::path& file) {
  const Csv poses = ReadCsv(file);
  const std::array<std::size_t, 8> pc = {
      poses.Column("timestamp_us"), poses.Column("x"),  poses.Column("y"),  poses.Column("z"),
      poses.Column("qw"),           poses.Column("qx"), poses.Column("qy"), poses.Column("qz")};
  if (poses.rows.empty()) throw InputError(poses.file.string() + ": no poses");
  EgoPoses ego;
  ego.file = poses.file;
  ego.path.setInterpolationMethod(mrpt::poses::imLinearSlerp);
  std::int64_t& first = ego.first;
  std::int64_t& last = ego.last;
  for (std::size_t r = 0; r < poses.rows.size(); ++r) {
    const auto& [line, f] = poses.rows[r];
    const std::int64_t t = Stamp(poses, line, pc[0], f[pc[0]]);
    if (r > 0 && t <= last) {
      throw InputError(poses.file.string() + ":" + std::to_string(line) + ": timestamp " + std::to_string(t) +
                       " does not increase (previous " + std::to_string(last) + ")");
    }
    if (r == 0) first = t;
    last = t;
    double v[7];
    for (std::size_t k = 0; k < 7; ++k) v[k] = Number(poses, line, pc[k + 1], f[pc[k + 1]]);
    const double norm = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
    if (!(std::abs(norm - 1.0) < 1e-3)) {
      throw InputError(poses.file.string() + ":" + std::to_string(line) + ": rotation is not a unit quaternion");
    }
    const mrpt::math::CQuaternionDouble q(v[3] / norm, v[4] / norm, v[5] / norm, v[6] / norm);
    ego.path.insert(TimeOf(t), mrpt::poses::CPose3D(mrpt::poses::CPose3DQuat(v[0], v[1], v[2], q)).asTPose());
  }
  return ego;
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
