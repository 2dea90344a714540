// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/config_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <type_traits>
#include <utility>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "parmg/core/error.hpp"
#include "yaml_file.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

std::string Join(const std::string& a, const std::string& b) {
  return a.empty() ? b : b.empty() ? a : a + "." + b;
}

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

// A value as it was written, for error messages: scalars verbatim, lists and maps in flow style.
std::string Text(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  if (node.IsNull()) return "nothing";
  YAML::Emitter e;
  e.SetSeqFormat(YAML::Flow);
  e.SetMapFormat(YAML::Flow);
  e << node;
  return e.c_str();
}

// Where the values come from, for errors: the config file, or the `--set` item that wrote a key
// (a value given on the command line is named as given there, not blamed on the file).
class Source {
 public:
  explicit Source(std::string file) : file_(std::move(file)) {}

  void AddSet(const std::string& key, const std::string& item) { sets_.emplace_back(key, item); }

  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    throw InputError(Origin(key) + ": " + key + ": " + what);
  }

  // The --set item that wrote 'key', something inside it or around it (the last one wins, as in
  // the merge); else the file.
  [[nodiscard]] std::string Origin(const std::string& key) const {
    const auto within = [](const std::string& inner, const std::string& outer) {
      return inner == outer || StartsWith(inner, outer + ".") || StartsWith(inner, outer + "[");
    };
    for (auto it = sets_.rbegin(); it != sets_.rend(); ++it) {
      if (within(it->first, key) || within(key, it->first)) return "--set " + it->second;
    }
    return file_;
  }

 private:
  std::string file_;
  std::vector<std::pair<std::string, std::string>> sets_;  // (key, "key=value")
};

// ---- What an entry of the key tables is made of -------------------------------------------------

// The check of a number (or of each number in a list): a predicate and how an error says it.
struct Rule {
  std::string text;                // "a positive number"; empty: any value of the type
  std::function<bool(double)> ok;  // on the value as double
};

Rule Any() {
  return {};
}
Rule Positive() {
  return {"a positive number", [](double v) { return std::isfinite(v) && v > 0.0; }};
}
Rule NonNegative() {
  return {"a finite number >= 0", [](double v) { return std::isfinite(v) && v >= 0.0; }};
}
Rule AtLeastZero() {  // as ValidateMapperConfig has it: +inf passes
  return {"a number >= 0", [](double v) { return v >= 0.0; }};
}
Rule Within(double lo, double hi) {
  return {fmt::format("a number in [{}, {}]", lo, hi), [lo, hi](double v) { return v >= lo && v <= hi; }};
}
Rule CountAtLeastZero() {
  return {"a whole number >= 0", [](double v) { return v >= 0.0; }};
}
Rule SignedBytes() {  // the radar's enum fields are int8 (docs/radar-ism.md); lists compile to 256-entry tables
  return {"a list of whole numbers in [-128, 127]", [](double v) { return v >= -128.0 && v <= 127.0; }};
}
Rule Finite() {
  return {"finite numbers", [](double v) { return std::isfinite(v); }};
}

// Per value type: its name in docs and errors, how YAML decodes it, how JSON shows it, and the rule.
template <typename T>
struct Kind;
template <>
struct Kind<double> {
  static constexpr const char* kName = "number";
};
template <>
struct Kind<float> {
  static constexpr const char* kName = "number";
};
template <>
struct Kind<int> {
  static constexpr const char* kName = "whole number";
};
template <>
struct Kind<std::int64_t> {
  static constexpr const char* kName = "whole number";
};
template <>
struct Kind<bool> {
  static constexpr const char* kName = "boolean (true or false)";
};
template <>
struct Kind<std::string> {
  static constexpr const char* kName = "string";
};
template <>
struct Kind<std::vector<int>> {
  static constexpr const char* kName = "list of whole numbers";
};
template <>
struct Kind<Eigen::Vector3d> {
  static constexpr const char* kName = "[x, y, z]";
};

template <typename T>
T Decode(const YAML::Node& node) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(std::string("has the wrong type (expected a ") + Kind<T>::kName + ", got " + Text(node) + ")");
  }
}
template <>
Eigen::Vector3d Decode<Eigen::Vector3d>(const YAML::Node& node) {
  std::vector<double> v;
  try {
    v = node.as<std::vector<double>>();
  } catch (const YAML::Exception&) {
    v.clear();
  }
  if (v.size() != 3) throw InputError("needs 3 numbers [x, y, z], got " + Text(node));
  return {v[0], v[1], v[2]};
}

template <typename T>
Json ToJson(const T& v) {
  return Json(v);
}
template <>
Json ToJson<Eigen::Vector3d>(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}

template <typename T>
bool Passes(const Rule& rule, const T& v) {
  if (!rule.ok) return true;
  if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
    return rule.ok(static_cast<double>(v));
  } else if constexpr (std::is_same_v<T, std::vector<int>>) {
    return std::all_of(v.begin(), v.end(), [&](int x) { return rule.ok(x); });
  } else if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
    return rule.ok(v.x()) && rule.ok(v.y()) && rule.ok(v.z());
  } else {
    return true;
  }
}

// An entry whose member is reached by 'field' (a generic lambda `[](auto& c) -> auto& {…}`, so
// one accessor serves reading into a Target and writing JSON from a const one).
template <typename Target, typename F>
ConfigKeyOf<Target> Key(std::string path, std::string unit, std::string doc, const Rule& rule, F field) {
  using T = std::decay_t<decltype(field(std::declval<Target&>()))>;
  ConfigKeyOf<Target> k;
  k.path = std::move(path);
  k.type = Kind<T>::kName;
  k.unit = std::move(unit);
  k.doc = std::move(doc);
  k.check = rule.text;
  k.read = [rule, field](const YAML::Node& node, Target& target) {
    const T v = Decode<T>(node);
    if (!Passes(rule, v)) throw InputError("must be " + rule.text + ", got " + Text(node));
    field(target) = v;
  };
  k.value = [field](const Target& target) { return ToJson(field(target)); };
  return k;
}

// An entry for a string member with a fixed set of names, each standing for a value of it.
template <typename Target, typename F, typename E>
ConfigKeyOf<Target> Choice(std::string path, std::string doc, std::vector<std::pair<std::string, E>> names, F field) {
  std::string text;
  for (std::size_t i = 0; i < names.size(); ++i)
    text += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + ("'" + names[i].first + "'");
  ConfigKeyOf<Target> k;
  k.path = std::move(path);
  k.type = "string";
  k.doc = std::move(doc);
  k.check = text;
  k.read = [names, text, field](const YAML::Node& node, Target& target) {
    const auto name = Decode<std::string>(node);
    for (const auto& [n, v] : names) {
      if (n == name) {
        field(target) = v;
        return;
      }
    }
    throw InputError("must be " + text + ", got '" + name + "'");
  };
  k.value = [names, field](const Target& target) {
    for (const auto& [n, v] : names) {
      if (v == field(target)) return Json(n);
    }
    return Json(nullptr);
  };
  return k;
}

template <typename Target>
std::vector<ConfigKeyOf<Target>> WithDefaults(std::vector<ConfigKeyOf<Target>> keys) {
  const Target defaults;  // not `{}`: GCC 12 warns (falsely) that the aggregate-initialised lists may be uninitialised
  for (ConfigKeyOf<Target>& k : keys) k.default_value = k.value(defaults);
  return keys;
}

}  // namespace

// ---- The tables: one entry per key ---------------------------------------------------------------
// Order: summary.json's "config" and docs/config.md follow it, and "did you mean" prefers the
// earlier of two equally close keys. Checks on one key are here; those that relate keys (a grid
// over the memory limit, shield_above_log_odds <= log_odds_limit) stay in ValidateMapperConfig,
// which also guards code that builds a MapperConfig without a file.

const std::vector<ConfigKey>& ConfigKeys() {
  using C = ConfigFile;
  static const std::vector<ConfigKey> keys = WithDefaults<C>({
      Key<C>(
          "grid.resolution_m", "m", "cell edge of the map", Positive(),
          [](auto& c) -> auto& { return c.mapper.resolution_m; }),
      Key<C>(
          "grid.edge_m", "m", "ego-view edge; round(edge_m / resolution_m) + 1 cells per side", Positive(),
          [](auto& c) -> auto& { return c.mapper.edge_m; }),
      Key<C>(
          "grid.memory_limit_mb", "MB", "refuse a grid whose layers would need more memory", Positive(),
          [](auto& c) -> auto& { return c.mapper.memory_limit_mb; }),
      Key<C>(
          "grid.window_margin_cells", "cells",
          "extra world-window cells beyond what the ego view needs at any heading, on each side", CountAtLeastZero(),
          [](auto& c) -> auto& { return c.mapper.window_margin_cells; }),
      Key<C>(
          "grid.scroll_step_cells", "cells",
          "the window re-centres once the reference view is this far off its centre (0: every cell)",
          CountAtLeastZero(), [](auto& c) -> auto& { return c.mapper.scroll_step_cells; }),
      Key<C>(
          "layers.log_odds_limit", "log-odds", "clamp of every cell to [-limit, limit]", Positive(),
          [](auto& c) -> auto& { return c.mapper.log_odds_limit; }),
      Key<C>(
          "layers.dynamic_tau_s", "s", "the dynamic layer forgets by exp(-dt / tau)", Positive(),
          [](auto& c) -> auto& { return c.mapper.dynamic_tau_s; }),
      Key<C>(
          "layers.dynamic_forget_below", "log-odds", "dynamic values below this magnitude become unknown (0)",
          AtLeastZero(), [](auto& c) -> auto& { return c.mapper.dynamic_forget_below; }),
      Key<C>(
          "layers.hit_priority_s", "s",
          "a cell a detection hit less than this ago gets no free update from another scan (0: off)", Within(0.0, 1.0),
          [](auto& c) -> auto& { return c.mapper.hit_priority_s; }),
      Key<C>(
          "layers.shield_above_log_odds", "log-odds",
          "static cells at least this sure lose at most shield_max_drop_log_odds per scan (0: off; <= "
          "log_odds_limit)",
          NonNegative(), [](auto& c) -> auto& { return c.mapper.shield_above; }),
      Key<C>(
          "layers.shield_max_drop_log_odds", "log-odds", "the most a shielded cell loses to one scan's free evidence",
          NonNegative(), [](auto& c) -> auto& { return c.mapper.shield_max_drop; }),
      Key<C>(
          "layers.occlusion_above_log_odds", "log-odds",
          "drop detections behind a static cell at least this sure (0: off; <= log_odds_limit)", NonNegative(),
          [](auto& c) -> auto& { return c.mapper.occlusion_above; }),
      Key<C>(
          "layers.occlusion_margin_m", "m", "... unless that cell lies within this of the detection", NonNegative(),
          [](auto& c) -> auto& { return c.mapper.occlusion_margin_m; }),
      Choice<C>(
          "split.method",
          "velocity: faster than v_dynamic_mps (ego-compensated) is dynamic; dyn_prop: the classes in moving_dyn_props",
          std::vector<std::pair<std::string, DynamicSplit>>{{"velocity", DynamicSplit::kVelocity},
                                                            {"dyn_prop", DynamicSplit::kDynProp}},
          [](auto& c) -> auto& { return c.mapper.split; }),
      Key<C>(
          "split.v_dynamic_mps", "m/s", "faster (ego-compensated) is dynamic", NonNegative(),
          [](auto& c) -> auto& { return c.mapper.v_dynamic_mps; }),
      Key<C>(
          "split.moving_dyn_props", "", "dyn_prop classes that move (split.method dyn_prop)", SignedBytes(),
          [](auto& c) -> auto& { return c.mapper.moving_dyn_props; }),
      // summary.json has called this one quality_filters_enabled since before the table.
      [] {
        ConfigKey k = Key<C>(
            "filter.quality_filters", "", "false disables the three lists below", Any(),
            [](auto& c) -> auto& { return c.mapper.filter.quality_filters_enabled; });
        k.json_name = "quality_filters_enabled";
        return k;
      }(),
      Key<C>(
          "filter.invalid_states", "", "kept values of invalid_state", SignedBytes(),
          [](auto& c) -> auto& { return c.mapper.filter.invalid_states; }),
      Key<C>(
          "filter.dyn_props", "", "kept values of dyn_prop", SignedBytes(),
          [](auto& c) -> auto& { return c.mapper.filter.dyn_props; }),
      Key<C>(
          "filter.ambig_states", "", "kept values of ambig_state", SignedBytes(),
          [](auto& c) -> auto& { return c.mapper.filter.ambig_states; }),
      Key<C>(
          "filter.max_pdh0", "", "keep pdh0 <= this (7, 100 % false-alarm probability, keeps all)", Any(),
          [](auto& c) -> auto& { return c.mapper.filter.max_pdh0; }),
      Key<C>(
          "filter.max_range_m", "m", "range gate on hypot(x, y)", Positive(),
          [](auto& c) -> auto& { return c.mapper.filter.max_range_m; }),
      Key<C>(
          "vehicle.reference_view", "m", "the reference view in the ego frame (x forward, y left, z up)", Finite(),
          [](auto& c) -> auto& { return c.mapper.reference_view_in_ego; }),
      Key<C>(
          "sensor_model.name", "", "the model (plugin libparmg_<name>.so on the plugin search path)", Any(),
          [](auto& c) -> auto& { return c.model.name; }),
      Key<C>(
          "sensor_model.plugin", "", "a plugin library's path instead (empty: find name on the search path)", Any(),
          [](auto& c) -> auto& { return c.model.plugin_path; }),
  });
  return keys;
}

namespace {

// A mount's rotation as the quaternion [w, x, y, z] and its yaw, both from its pose.
Eigen::Quaterniond RotationOf(const SensorMount& m) {
  return Eigen::Quaterniond(m.ego_from_sensor.linear());
}

}  // namespace

const std::vector<MountKey>& MountKeys() {
  using M = SensorMount;
  static const std::vector<MountKey> keys = [] {
    MountKey translation;
    translation.path = "translation";
    translation.type = Kind<Eigen::Vector3d>::kName;
    translation.unit = "m";
    translation.doc = "the radar's position in the ego frame";
    translation.read = [](const YAML::Node& node, M& m) {
      m.ego_from_sensor.translation() = Decode<Eigen::Vector3d>(node);
    };
    translation.value = [](const M& m) { return ToJson<Eigen::Vector3d>(m.ego_from_sensor.translation()); };
    MountKey rotation;
    rotation.path = "rotation";
    rotation.type = "[w, x, y, z]";
    rotation.doc = "its orientation as a unit quaternion (or yaw_deg, not both)";
    rotation.check = "a unit quaternion";
    rotation.read = [](const YAML::Node& node, M& m) {
      std::vector<double> q;
      try {
        q = node.as<std::vector<double>>();
      } catch (const YAML::Exception&) {
        q.clear();
      }
      if (q.size() != 4) throw InputError("needs 4 numbers [w, x, y, z], got " + Text(node));
      const Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
      if (!(std::abs(quat.norm() - 1.0) < 1e-3)) throw InputError("is not a unit quaternion, got " + Text(node));
      m.ego_from_sensor.linear() = quat.normalized().toRotationMatrix();
    };
    rotation.value = [](const M& m) {
      const Eigen::Quaterniond q = RotationOf(m);
      return Json{q.w(), q.x(), q.y(), q.z()};
    };
    MountKey yaw;
    yaw.path = "yaw_deg";
    yaw.type = Kind<double>::kName;
    yaw.unit = "deg";
    yaw.doc = "its orientation as a yaw about z, counter-clockwise from forward (or rotation)";
    yaw.read = [](const YAML::Node& node, M& m) {
      const auto deg = Decode<double>(node);
      m.ego_from_sensor.linear() = Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    };
    yaw.value = [](const M& m) {
      const Eigen::Matrix3d r = m.ego_from_sensor.linear();
      return Json(std::atan2(r(1, 0), r(0, 0)) * 180.0 / M_PI);
    };
    return WithDefaults<M>({
        Key<M>(
            "name", "", "the radar's channel, as in the scans (required)", Any(),
            [](auto& m) -> auto& { return m.name; }),
        translation,
        rotation,
        yaw,
        Key<M>(
            "sensor_model.name", "", "this radar's own model, when it is not the config's sensor_model", Any(),
            [](auto& m) -> auto& { return m.model.name; }),
        Key<M>(
            "sensor_model.plugin", "", "... or its plugin library's path", Any(),
            [](auto& m) -> auto& { return m.model.plugin_path; }),
    });
  }();
  return keys;
}

Json EffectiveConfigJson(const ConfigFile& config) {
  Json out = Json::object();
  for (const ConfigKey& k : ConfigKeys()) {
    Json* at = &out;
    std::size_t start = 0;
    for (std::size_t dot = k.path.find('.'); dot != std::string::npos; dot = k.path.find('.', start)) {
      at = &(*at)[k.path.substr(start, dot - start)];
      start = dot + 1;
    }
    (*at)[k.json_name.empty() ? k.path.substr(start) : k.json_name] = k.value(config);
  }
  // The model's params as given (the model knows their defaults, the host does not).
  Json params;
  for (const auto& [k, v] : config.model.params.numbers()) params[k] = v.size() == 1 ? Json(v[0]) : Json(v);
  for (const auto& [k, v] : config.model.params.strings()) params[k] = v;
  out["sensor_model"]["params"] = params;
  return out;
}

namespace {

// Reads the map 'node' found at 'rel' (a path relative to the table; "" for the table's root)
// through 'keys': an entry's key is read by it, a 'passthrough' path is left to the caller, any
// other name is unknown unless it leads to entries (then the map below it is read the same way).
// 'where' prefixes every key in errors ("sensors[0]").
template <typename Target>
void ReadKeys(const Source& source, const YAML::Node& node, const std::string& where, const std::string& rel,
              const std::vector<ConfigKeyOf<Target>>& keys, const std::vector<std::string>& passthrough, Target& out) {
  if (!node.IsMap()) {
    source.Fail(where.empty() && rel.empty() ? "(top level)" : Join(where, rel),
                "must be a mapping, got " + Text(node));
  }
  // The names valid here, in table order.
  std::vector<std::string> known;
  const auto add = [&](const std::string& path) {
    if (!rel.empty() && !StartsWith(path, rel + ".")) return;
    const std::string rest = rel.empty() ? path : path.substr(rel.size() + 1);
    const std::string name = rest.substr(0, rest.find('.'));
    if (std::find(known.begin(), known.end(), name) == known.end()) known.push_back(name);
  };
  for (const auto& k : keys) add(k.path);
  for (const std::string& p : passthrough) add(p);
  for (const auto& kv : node) {
    const std::string name = kv.first.as<std::string>();
    const std::string path = Join(rel, name);
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      source.Fail(Join(where, path),
                  "unknown key (did you mean '" + Join(where, Join(rel, ClosestKey(name, known))) + "'?)");
    }
    if (std::find(passthrough.begin(), passthrough.end(), path) != passthrough.end()) continue;
    const auto entry = std::find_if(keys.begin(), keys.end(), [&](const auto& k) { return k.path == path; });
    if (entry == keys.end()) {
      ReadKeys(source, kv.second, where, path, keys, passthrough, out);
      continue;
    }
    try {
      entry->read(kv.second, out);
    } catch (const InputError& e) {
      source.Fail(Join(where, path), e.what());
    }
  }
}

// Flattens a params block into ModelParams: numbers and lists of numbers, or strings.
void FlattenParams(const Source& source, const YAML::Node& node, const std::string& at, const std::string& prefix,
                   ModelParams& out) {
  for (const auto& kv : node) {
    const std::string key = prefix.empty() ? kv.first.as<std::string>() : prefix + "." + kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    if (v.IsMap()) {
      FlattenParams(source, v, at, key, out);
    } else if (v.IsSequence()) {
      std::vector<double> numbers;
      try {
        numbers = v.as<std::vector<double>>();
      } catch (const YAML::Exception&) {
        source.Fail(at + "." + key, "lists must hold numbers, got " + Text(v));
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

namespace {

// One `--set key=value` applied to 'root': the path a.b.c (a list item as `name[i]`) is walked,
// maps are made on the way, and the value replaces what was there. Returns the key.
std::string ApplySet(YAML::Node& root, const std::string& item) {
  const std::size_t eq = item.find('=');
  if (eq == std::string::npos || eq == 0) throw InputError("--set " + item + ": expected key=value");
  const std::string key = item.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(item.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw InputError("--set " + item + ": the value is not valid YAML");
  }
  // yaml-cpp nodes are handles: assigning through 'at' edits 'root'. Assigning to 'at' itself
  // would copy into the node it refers to, so it moves down with reset().
  YAML::Node at;
  at.reset(root);
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    // `sensors[1]`: an item of a list that is already there (the file's own list).
    std::optional<std::size_t> index;
    if (const std::size_t open = part.find('['); open != std::string::npos && part.back() == ']') {
      const std::string digits = part.substr(open + 1, part.size() - open - 2);
      if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos)
        throw InputError("--set " + item + ": '" + part + "': a list index is a whole number");
      index = std::stoul(digits);
      part.resize(open);
    }
    if (part.empty()) throw InputError("--set " + item + ": empty key component");
    if (!at.IsMap() && !at.IsNull()) throw InputError("--set " + item + ": '" + part + "' is inside a value");
    if (index) {
      YAML::Node list = at[part];
      if (!list.IsSequence() || *index >= list.size()) {
        throw InputError("--set " + item + ": '" + part + "' " +
                         (list.IsSequence() ? "has " + std::to_string(list.size()) + " items" : "is not a list"));
      }
      if (dot == std::string::npos) {
        list[*index] = value;
        break;
      }
      at.reset(list[*index]);
    } else {
      if (dot == std::string::npos) {
        at[part] = value;
        break;
      }
      if (!at[part]) at[part] = YAML::Node(YAML::NodeType::Map);
      at.reset(at[part]);
    }
    start = dot + 1;
  }
  return key;
}

SensorMount ReadMount(const Source& source, const YAML::Node& node, const std::string& where) {
  SensorMount mount;
  if (node.IsMap() && node["sensor_model"]) {
    mount.has_model = true;
    mount.model.params = ModelParams(where + ".sensor_model.params");
  }
  ReadKeys<SensorMount>(source, node, where, "", MountKeys(), {"sensor_model.params"}, mount);
  if (mount.name.empty()) source.Fail(where + ".name", "is required");
  if (node["rotation"] && node["yaw_deg"]) source.Fail(where, "give rotation or yaw_deg, not both");
  if (!mount.ego_from_sensor.matrix().allFinite()) source.Fail(where, "is not finite");
  if (mount.has_model) {
    if (const YAML::Node p = node["sensor_model"]["params"]) {
      if (!p.IsMap()) source.Fail(where + ".sensor_model.params", "must be a mapping");
      FlattenParams(source, p, where + ".sensor_model.params", "", mount.model.params);
    }
  }
  return mount;
}

}  // namespace

ConfigFile LoadConfigFile(const fs::path& path, const std::vector<std::string>& overrides) {
  Source source(path.string());
  YAML::Node root = LoadWithBase(path, 0);
  for (const std::string& item : overrides) source.AddSet(ApplySet(root, item), item);
  ConfigFile out;
  out.model.params = ModelParams("sensor_model.params");
  if (root.IsNull()) return out;
  const YAML::Node& read = root;  // const: yaml-cpp's non-const operator[] would add the keys it looks up
  ReadKeys<ConfigFile>(source, read, "", "", ConfigKeys(), {"sensor_model.params", "sensors"}, out);
  if (const YAML::Node sm = read["sensor_model"]) {
    if (const YAML::Node p = sm["params"]) {
      if (!p.IsMap()) source.Fail("sensor_model.params", "must be a mapping");
      FlattenParams(source, p, "sensor_model.params", "", out.model.params);
    }
  }
  if (const YAML::Node list = read["sensors"]) {
    if (!list.IsSequence()) source.Fail("sensors", "must be a list");
    for (std::size_t i = 0; i < list.size(); ++i)
      out.sensors.push_back(ReadMount(source, list[i], "sensors[" + std::to_string(i) + "]"));
  }
  try {
    ValidateMapperConfig(out.mapper);
  } catch (const InputError& e) {
    // "<key>: <what>": named as coming from the file or the --set that gave the key.
    const std::string what = e.what();
    throw InputError(source.Origin(what.substr(0, what.find(':'))) + ": " + what);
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
