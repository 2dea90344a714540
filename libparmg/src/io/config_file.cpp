// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/config_file.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include <yaml-cpp/yaml.h>

#include "parmg/core/error.hpp"
#include "yaml_file.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    throw InputError(file_ + ": " + key + ": " + what);
  }

  // Checks that 'node' is a map whose keys are all in 'known'.
  void Keys(const YAML::Node& node, const std::string& where, const std::vector<std::string>& known) const {
    if (!node.IsMap()) Fail(where.empty() ? "(top level)" : where, "must be a mapping");
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      if (std::find(known.begin(), known.end(), key) == known.end()) {
        Fail(Join(where, key), "unknown key (did you mean '" + Join(where, ClosestKey(key, known)) + "'?)");
      }
    }
  }

  template <typename T>
  void Get(const YAML::Node& node, const std::string& where, const char* key, T& out) const {
    const YAML::Node v = node[key];
    if (!v) return;
    try {
      out = v.as<T>();
    } catch (const YAML::Exception&) {
      Fail(Join(where, key), "has the wrong type");
    }
  }

  static std::string Join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

 private:
  std::string file_;
};

Eigen::Isometry3d Mount(const Reader& reader, const YAML::Node& node, const std::string& where) {
  reader.Keys(node, where, {"name", "translation", "rotation", "yaw_deg", "sensor_model"});
  std::vector<double> t{0.0, 0.0, 0.0};
  reader.Get(node, where, "translation", t);
  if (t.size() != 3) reader.Fail(where + ".translation", "needs 3 numbers [x, y, z]");
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  if (node["rotation"] && node["yaw_deg"]) reader.Fail(where, "give rotation or yaw_deg, not both");
  if (node["rotation"]) {
    std::vector<double> q;
    reader.Get(node, where, "rotation", q);
    if (q.size() != 4) reader.Fail(where + ".rotation", "needs 4 numbers [w, x, y, z]");
    const Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
    if (!(std::abs(quat.norm() - 1.0) < 1e-3)) reader.Fail(where + ".rotation", "is not a unit quaternion");
    pose.linear() = quat.normalized().toRotationMatrix();
  } else {
    double yaw_deg = 0.0;
    reader.Get(node, where, "yaw_deg", yaw_deg);
    pose.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }
  if (!pose.matrix().allFinite()) reader.Fail(where, "is not finite");
  return pose;
}

// Flattens a params block into ModelParams: numbers and lists of numbers, or strings.
void FlattenParams(const Reader& reader, const YAML::Node& node, const std::string& prefix, ModelParams& out) {
  for (const auto& kv : node) {
    const std::string key = prefix.empty() ? kv.first.as<std::string>() : prefix + "." + kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    if (v.IsMap()) {
      FlattenParams(reader, v, key, out);
    } else if (v.IsSequence()) {
      std::vector<double> numbers;
      try {
        numbers = v.as<std::vector<double>>();
      } catch (const YAML::Exception&) {
        reader.Fail("sensor_model.params." + key, "lists must hold numbers");
      }
      out.SetNumbers(key, numbers);
    } else if (v.IsScalar()) {
      double number = 0.0;
      if (YAML::convert<double>::decode(v, number)) {
        out.SetNumbers(key, {number});
      } else {
        out.SetString(key, v.as<std::string>());
      }
    }
  }
}

}  // namespace

std::string ClosestKey(const std::string& key, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = SIZE_MAX;
  for (const std::string& c : candidates) {
    std::vector<std::size_t> row(c.size() + 1);
    for (std::size_t j = 0; j <= c.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= key.size(); ++i) {
      std::size_t diagonal = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= c.size(); ++j) {
        const std::size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (key[i - 1] == c[j - 1] ? 0U : 1U)});
        diagonal = up;
      }
    }
    if (row[c.size()] < best_distance) {
      best_distance = row[c.size()];
      best = c;
    }
  }
  return best;
}

namespace {

// 'over' merged onto a copy of 'base': maps key by key, anything else replaced.
YAML::Node Merge(const YAML::Node& base, const YAML::Node& over) {
  if (!base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const std::string key = kv.first.as<std::string>();
    out[key] = out[key] ? Merge(out[key], kv.second) : YAML::Clone(kv.second);
  }
  return out;
}

// The file with its `extends:` chain resolved: the named file (relative to this one's folder,
// ".yaml" optional) is loaded first and this one's keys merged onto it.
YAML::Node LoadWithBase(const fs::path& path, int depth) {
  YAML::Node root = LoadYamlFile(path, "no such config file");
  if (!root.IsMap() || !root["extends"]) return root;
  if (depth >= 8) throw InputError(path.string() + ": key 'extends': more than 8 files deep (a cycle?)");
  std::string name;
  try {
    name = root["extends"].as<std::string>();
  } catch (const YAML::Exception&) {
    throw InputError(path.string() + ": key 'extends' must name a config file");
  }
  fs::path base = path.parent_path() / name;
  std::error_code ec;
  if (!fs::is_regular_file(base, ec) && base.extension() != ".yaml") base += ".yaml";
  if (!fs::is_regular_file(base, ec))
    throw InputError(path.string() + ": key 'extends': " + base.string() + ": no such config file");
  root.remove("extends");
  return Merge(LoadWithBase(base, depth + 1), root);
}

}  // namespace

ConfigFile LoadConfigFile(const fs::path& path) {
  return LoadConfigFile(path, {});
}

ConfigFile LoadConfigFile(const fs::path& path, const std::vector<std::string>& overrides) {
  const Reader reader(path.string());
  YAML::Node root = LoadWithBase(path, 0);
  for (const std::string& item : overrides) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw InputError("--set " + item + ": expected key=value");
    const std::string key = item.substr(0, eq);
    YAML::Node value;
    try {
      value = YAML::Load(item.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      throw InputError("--set " + item + ": the value is not valid YAML");
    }
    // Walk a.b.c, making maps on the way; yaml-cpp nodes are handles, so assignment edits 'root'.
    std::vector<YAML::Node> chain{root};
    std::size_t start = 0;
    while (true) {
      const std::size_t dot = key.find('.', start);
      const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
      if (part.empty()) throw InputError("--set " + item + ": empty key component");
      if (!chain.back().IsMap() && !chain.back().IsNull())
        throw InputError("--set " + item + ": '" + part + "' is inside a value");
      if (dot == std::string::npos) {
        chain.back()[part] = value;
        break;
      }
      YAML::Node next = chain.back()[part];
      if (!next) chain.back()[part] = YAML::Node(YAML::NodeType::Map);
      chain.push_back(chain.back()[part]);
      start = dot + 1;
    }
  }
  ConfigFile out;
  if (root.IsNull()) return out;
  reader.Keys(root, "", {"grid", "layers", "split", "filter", "vehicle", "sensor_model", "sensors"});
  MapperConfig& m = out.mapper;

  if (const YAML::Node g = root["grid"]) {
    reader.Keys(g, "grid", {"resolution_m", "edge_m", "memory_limit_mb"});
    reader.Get(g, "grid", "resolution_m", m.resolution_m);
    reader.Get(g, "grid", "edge_m", m.edge_m);
    reader.Get(g, "grid", "memory_limit_mb", m.memory_limit_mb);
  }
  if (const YAML::Node l = root["layers"]) {
    reader.Keys(l, "layers",
                {"log_odds_limit", "dynamic_tau_s", "dynamic_forget_below", "hit_priority_s", "shield_above_log_odds",
                 "shield_max_drop_log_odds", "occlusion_above_log_odds", "occlusion_margin_m"});
    reader.Get(l, "layers", "occlusion_above_log_odds", m.occlusion_above);
    reader.Get(l, "layers", "occlusion_margin_m", m.occlusion_margin_m);
    reader.Get(l, "layers", "hit_priority_s", m.hit_priority_s);
    reader.Get(l, "layers", "shield_above_log_odds", m.shield_above);
    reader.Get(l, "layers", "shield_max_drop_log_odds", m.shield_max_drop);
    reader.Get(l, "layers", "log_odds_limit", m.log_odds_limit);
    reader.Get(l, "layers", "dynamic_tau_s", m.dynamic_tau_s);
    reader.Get(l, "layers", "dynamic_forget_below", m.dynamic_forget_below);
  }
  if (const YAML::Node s = root["split"]) {
    reader.Keys(s, "split", {"method", "v_dynamic_mps", "moving_dyn_props"});
    std::string method = "velocity";
    reader.Get(s, "split", "method", method);
    if (method == "velocity") {
      m.split = DynamicSplit::kVelocity;
    } else if (method == "dyn_prop") {
      m.split = DynamicSplit::kDynProp;
    } else {
      reader.Fail("split.method", "must be 'velocity' or 'dyn_prop', got '" + method + "'");
    }
    reader.Get(s, "split", "v_dynamic_mps", m.v_dynamic_mps);
    reader.Get(s, "split", "moving_dyn_props", m.moving_dyn_props);
  }
  if (const YAML::Node f = root["filter"]) {
    reader.Keys(f, "filter",
                {"quality_filters", "invalid_states", "dyn_props", "ambig_states", "max_pdh0", "max_range_m"});
    reader.Get(f, "filter", "quality_filters", m.filter.quality_filters_enabled);
    reader.Get(f, "filter", "invalid_states", m.filter.invalid_states);
    reader.Get(f, "filter", "dyn_props", m.filter.dyn_props);
    reader.Get(f, "filter", "ambig_states", m.filter.ambig_states);
    reader.Get(f, "filter", "max_pdh0", m.filter.max_pdh0);
    reader.Get(f, "filter", "max_range_m", m.filter.max_range_m);
  }
  if (const YAML::Node v = root["vehicle"]) {
    reader.Keys(v, "vehicle", {"reference_view"});
    std::vector<double> r{m.reference_view_in_ego.x(), m.reference_view_in_ego.y(), m.reference_view_in_ego.z()};
    reader.Get(v, "vehicle", "reference_view", r);
    if (r.size() != 3) reader.Fail("vehicle.reference_view", "needs 3 numbers [x, y, z]");
    m.reference_view_in_ego = Eigen::Vector3d(r[0], r[1], r[2]);
  }
  out.model.params = ModelParams("sensor_model.params");
  if (const YAML::Node sm = root["sensor_model"]) {
    reader.Keys(sm, "sensor_model", {"name", "plugin", "params"});
    reader.Get(sm, "sensor_model", "name", out.model.name);
    reader.Get(sm, "sensor_model", "plugin", out.model.plugin_path);
    if (const YAML::Node p = sm["params"]) {
      if (!p.IsMap()) reader.Fail("sensor_model.params", "must be a mapping");
      FlattenParams(reader, p, "", out.model.params);
    }
  }
  if (const YAML::Node list = root["sensors"]) {
    if (!list.IsSequence()) reader.Fail("sensors", "must be a list");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string where = "sensors[" + std::to_string(i) + "]";
      SensorMount mount;
      reader.Get(list[i], where, "name", mount.name);
      if (mount.name.empty()) reader.Fail(where + ".name", "is required");
      mount.ego_from_sensor = Mount(reader, list[i], where);
      if (const YAML::Node sm = list[i]["sensor_model"]) {
        const std::string at = where + ".sensor_model";
        reader.Keys(sm, at, {"name", "plugin", "params"});
        mount.has_model = true;
        mount.model.params = ModelParams(at + ".params");
        reader.Get(sm, at, "name", mount.model.name);
        reader.Get(sm, at, "plugin", mount.model.plugin_path);
        if (const YAML::Node p = sm["params"]) {
          if (!p.IsMap()) reader.Fail(at + ".params", "must be a mapping");
          FlattenParams(reader, p, "", mount.model.params);
        }
      }
      out.sensors.push_back(mount);
    }
  }
  try {
    ValidateMapperConfig(m);
  } catch (const InputError& e) {
    throw InputError(path.string() + ": " + e.what());
  }
  return out;
}

}  // namespace parmg

#include "parmg/model/plugin_loader.hpp"

namespace parmg {

std::shared_ptr<const SensorModel> MakeSensorModel(const SensorModelChoice& choice) {
  const LoadedPlugin& plugin =
      choice.plugin_path.empty() ? LoadPluginByName(choice.name) : LoadPlugin(choice.plugin_path);
  if (!choice.name.empty() && plugin.entry->name != choice.name) {
    throw InputError(plugin.path.string() + ": holds model '" + plugin.entry->name + "', config asks for '" +
                     choice.name + "'");
  }
  return CreateModel(plugin, choice.params);
}

std::string SensorModelLabel(const SensorModelChoice& choice) {
  const LoadedPlugin& plugin =
      choice.plugin_path.empty() ? LoadPluginByName(choice.name) : LoadPlugin(choice.plugin_path);
  return "model '" + std::string(plugin.entry->name) + "' from " + plugin.path.string();
}

std::vector<SensorSetup> SensorsFromMounts(const std::vector<SensorMount>& mounts,
                                           const std::shared_ptr<const SensorModel>& model) {
  std::vector<SensorSetup> out;
  for (const SensorMount& m : mounts) out.push_back(SensorSetup{m.name, m.ego_from_sensor, model});
  return out;
}

}  // namespace parmg
