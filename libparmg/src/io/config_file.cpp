// SPDX-License-Identifier: BSD-3-Clause
// Reading a config file: its `extends:` chain merged, the `--set` overrides applied, then every
// key read through the tables of config_keys.cpp (unknown keys with a "did you mean"), the
// sensors' mounts and the model's params passed through; and the sensor model it names.
#include "parmg/io/config_file.hpp"

#include <algorithm>
#include <cstdint>
#include <map>
#include <optional>
#include <utility>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "parmg/core/error.hpp"
#include "yaml_file.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

std::string Join(const std::string& a, const std::string& b) {
  return a.empty() ? b : b.empty() ? a : a + "." + b;
}

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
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

// Reads the map 'node' found at 'rel' (a path relative to the table; "" for the table's root)
// through 'keys': an entry's key is read by it, a 'passthrough' path is left to the caller, any
// other name is unknown unless it leads to entries (then the map below it is read the same way).
// 'where' prefixes every key in errors ("sensors[0]").
template <typename Target>
void ReadKeys(const Source& source, const YAML::Node& node, const std::string& where, const std::string& rel,
              const std::vector<ConfigKeyOf<Target>>& keys, const std::vector<std::string>& passthrough, Target& out) {
  if (!node.IsMap()) {
    source.Fail(where.empty() && rel.empty() ? "(top level)" : Join(where, rel),
                "must be a mapping, got " + YamlText(node));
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
    std::string name;
    try {
      name = YamlString(kv.first);
    } catch (const InputError& e) {
      source.Fail(where.empty() && rel.empty() ? "(top level)" : Join(where, rel), std::string("a key ") + e.what());
    }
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
    std::string name;
    try {
      name = YamlString(kv.first);
    } catch (const InputError& e) {
      source.Fail(prefix.empty() ? at : at + "." + prefix, std::string("a key ") + e.what());
    }
    const std::string key = prefix.empty() ? name : prefix + "." + name;
    const YAML::Node& v = kv.second;
    if (v.IsMap()) {
      FlattenParams(source, v, at, key, out);
    } else if (v.IsSequence()) {
      std::vector<double> numbers;
      try {
        numbers = v.as<std::vector<double>>();
      } catch (const YAML::Exception&) {
        source.Fail(at + "." + key, "lists must hold numbers, got " + YamlText(v));
      }
      out.SetNumbers(key, numbers);
    } else if (v.IsScalar()) {
      double number = 0.0;
      if (YAML::convert<double>::decode(v, number)) {
        out.SetNumbers(key, {number});
      } else {
        try {
          out.SetString(key, YamlString(v));
        } catch (const InputError& e) {
          source.Fail(at + "." + key, e.what());
        }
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

// 'over' (from 'file') merged onto a copy of 'base': maps key by key, anything else replaced.
YAML::Node Merge(const YAML::Node& base, const YAML::Node& over, const fs::path& file) {
  if (!base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    std::string key;
    try {
      key = YamlString(kv.first);
    } catch (const InputError& e) {
      throw InputError(file.string() + ": a key " + e.what());
    }
    out[key] = out[key] ? Merge(out[key], kv.second, file) : YAML::Clone(kv.second);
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
    name = YamlString(root["extends"]);
  } catch (const InputError&) {
    throw InputError(path.string() + ": key 'extends' must name a config file");
  }
  fs::path base = path.parent_path() / name;
  std::error_code ec;
  if (!fs::is_regular_file(base, ec) && base.extension() != ".yaml") base += ".yaml";
  // A bare name with no file beside this one: the preset of that name, as --config finds it.
  if (!fs::is_regular_file(base, ec) && name.find('/') == std::string::npos) {
    const fs::path preset = PresetPath(fs::path(name).extension() == ".yaml" ? fs::path(name).stem().string() : name);
    if (fs::is_regular_file(preset, ec)) base = preset;
  }
  if (!fs::is_regular_file(base, ec))
    throw InputError(path.string() + ": key 'extends': " + base.string() + ": no such config file, nor a preset");
  root.remove("extends");
  const YAML::Node base_root = LoadWithBase(base, depth + 1);
  YAML::Node merged = Merge(base_root, root, path);
  // A file that names another sensor model than its base does not inherit the base model's
  // params: they belong to that model, whose keys the new one would refuse.
  const auto model_name = [](const YAML::Node& n) {  // "" where the file names none
    const YAML::Node model = n.IsMap() ? n["sensor_model"] : YAML::Node();
    if (!model || !model.IsMap()) return std::string();  // a missing key's node is false (IsMap would throw)
    const YAML::Node named = model["name"];
    return named && named.IsScalar() ? named.Scalar() : std::string();
  };
  const std::string base_model = model_name(base_root).empty() ? SensorModelChoice{}.name : model_name(base_root);
  if (!model_name(root).empty() && model_name(root) != base_model) {
    const YAML::Node own = root["sensor_model"]["params"];
    merged["sensor_model"]["params"] = own ? YAML::Clone(own) : YAML::Node(YAML::NodeType::Map);
  }
  return merged;
}

}  // namespace

fs::path ConfigPresetDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "parmg" / "config";
    if (fs::is_regular_file(installed / "nuscenes.yaml", ec)) return installed;
  }
  return PARMG_CONFIG_DIR;
}

fs::path PresetPath(const std::string& name) {
  return ConfigPresetDir() / (name + ".yaml");
}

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
  if (TooManyYamlValues(value)) {
    throw InputError("--set " + item + ": the value holds more than " + std::to_string(kMaxYamlValues) +
                     " values once its aliases are expanded");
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
      // No list is that long: more digits would only overflow (std::stoul would throw).
      if (digits.size() > 9) throw InputError("--set " + item + ": '" + part + "': no list has that many items");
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
