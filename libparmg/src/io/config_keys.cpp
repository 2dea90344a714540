// SPDX-License-Identifier: BSD-3-Clause
// The config keys, declared once: the kit an entry is made of (a value's kind, its check, how it
// is read from YAML and shown in JSON) and the two tables, ConfigKeys() for the host's keys and
// MountKeys() for one `sensors:` item, with the effective configuration they give summary.json.
// Reading a file through them (extends:, --set, unknown keys) is config_file.cpp's.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <type_traits>
#include <utility>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"
#include "yaml_file.hpp"

namespace parmg {
namespace {

using Json = nlohmann::ordered_json;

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
    throw InputError(std::string("has the wrong type (expected a ") + Kind<T>::kName + ", got " + YamlText(node) + ")");
  }
}
template <>
std::string Decode<std::string>(const YAML::Node& node) {
  if (!node.IsScalar() && !node.IsNull()) {
    throw InputError(std::string("has the wrong type (expected a ") + Kind<std::string>::kName + ", got " +
                     YamlText(node) + ")");
  }
  return YamlString(node);  // and UTF-8
}
template <>
Eigen::Vector3d Decode<Eigen::Vector3d>(const YAML::Node& node) {
  std::vector<double> v;
  try {
    v = node.as<std::vector<double>>();
  } catch (const YAML::Exception&) {
    v.clear();
  }
  if (v.size() != 3) throw InputError("needs 3 numbers [x, y, z], got " + YamlText(node));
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
    if (!Passes(rule, v)) throw InputError("must be " + rule.text + ", got " + YamlText(node));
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
          "layers.evidence",
          "bayes: one log-odds layer (the thesis); evidential: occupied and free evidence summed apart, free "
          "evidence discounted by exp(-occupied / free_discount_log_odds)",
          std::vector<std::pair<std::string, bool>>{{"bayes", false}, {"evidential", true}},
          [](auto& c) -> auto& { return c.mapper.evidential; }),
      Key<C>(
          "layers.free_discount_log_odds", "log-odds",
          "evidential: a cell's free evidence counts exp(-O / this) for occupied evidence O", Positive(),
          [](auto& c) -> auto& { return c.mapper.free_discount_log_odds; }),
      Key<C>(
          "layers.negative_stop_above_log_odds", "log-odds",
          "free evidence past line of sight stops at a static cell at least this sure (0: off; <= log_odds_limit)",
          NonNegative(), [](auto& c) -> auto& { return c.mapper.negative_stop_above; }),
      Key<C>(
          "layers.negative_stop_margin_m", "m", "... this short of it", NonNegative(),
          [](auto& c) -> auto& { return c.mapper.negative_stop_margin_m; }),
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
      Choice<C>(
          "spinning_radar.detector",
          "spinning radars' power images: ca_cfar (cell-averaging), os_cfar (ordered statistic), k_strongest "
          "bins per azimuth, or power (no detection: every bin of at least the threshold, with its power, for "
          "the power_row model; docs/spinning-radar.md)",
          std::vector<std::pair<std::string, PolarDetector>>{{"ca_cfar", PolarDetector::kCaCfar},
                                                             {"os_cfar", PolarDetector::kOsCfar},
                                                             {"k_strongest", PolarDetector::kKStrongest},
                                                             {"power", PolarDetector::kPower}},
          [](auto& c) -> auto& { return c.spinning.detect.detector; }),
      Key<C>(
          "spinning_radar.guard_bins", "bins", "CFAR: bins either side of the cell under test left out",
          CountAtLeastZero(), [](auto& c) -> auto& { return c.spinning.detect.guard_bins; }),
      Key<C>(
          "spinning_radar.training_bins", "bins", "CFAR: bins either side beyond the guard that estimate the noise",
          Within(1, 10000), [](auto& c) -> auto& { return c.spinning.detect.training_bins; }),
      Key<C>(
          "spinning_radar.threshold", "counts",
          "CFAR: power above the noise estimate, in the image's counts; k_strongest and power: the least power kept",
          NonNegative(), [](auto& c) -> auto& { return c.spinning.detect.threshold; }),
      Key<C>(
          "spinning_radar.os_rank", "", "OS-CFAR: the noise is this quantile of the training bins", Within(0.0, 1.0),
          [](auto& c) -> auto& { return c.spinning.detect.os_rank; }),
      Key<C>(
          "spinning_radar.k_strongest", "bins", "k_strongest: bins kept per azimuth", Within(1, 10000),
          [](auto& c) -> auto& { return c.spinning.detect.k_strongest; }),
      Key<C>(
          "spinning_radar.peaks_only", "",
          "keep only the strongest bin of each run of adjacent detected bins (not with power)", Any(),
          [](auto& c) -> auto& { return c.spinning.detect.peaks_only; }),
      Key<C>(
          "spinning_radar.min_range_m", "m", "bins nearer than this are the radar's near-range band", NonNegative(),
          [](auto& c) -> auto& { return c.spinning.min_range_m; }),
      Key<C>(
          "spinning_radar.sector_deg", "deg", "azimuth span of one virtual sensor (each at its own time and pose)",
          Within(0.5, 90.0), [](auto& c) -> auto& { return c.spinning.sector_deg; }),
      Key<C>(
          "spinning_radar.range_step_m", "m", "metres per range bin (0: the format's own)", NonNegative(),
          [](auto& c) -> auto& { return c.spinning.range_step_m; }),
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
      if (q.size() != 4) throw InputError("needs 4 numbers [w, x, y, z], got " + YamlText(node));
      const Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
      if (!(std::abs(quat.norm() - 1.0) < 1e-3)) throw InputError("is not a unit quaternion, got " + YamlText(node));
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

}  // namespace parmg
