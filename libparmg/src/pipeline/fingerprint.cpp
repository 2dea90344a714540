// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/pipeline/fingerprint.hpp"

#include <algorithm>
#include <fstream>
#include <set>

#include <fmt/format.h>
#include <mrpt/system/md5.h>

#include "parmg/core/error.hpp"
#include "parmg/model/plugin_loader.hpp"

namespace parmg::pipeline {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

const char* ParmgVersion() {
  return PARMG_VERSION;
}

namespace {

// One line per file, named as 'name' says; the times are the file system's, in nanoseconds.
struct FilesHasher {
  std::string lines;
  FilesIdentity id;

  void Add(const fs::path& file, const std::string& name) {
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(file, ec);
    if (ec) throw InputError(file.string() + ": cannot read: " + ec.message());
    const auto mtime = fs::last_write_time(file, ec);
    if (ec) throw InputError(file.string() + ": cannot read: " + ec.message());
    lines += fmt::format("{}\t{}\t{}\n", name, size, mtime.time_since_epoch().count());
    ++id.files;
    id.bytes += size;
  }

  FilesIdentity Done() {
    id.md5 = mrpt::system::md5(lines);
    return id;
  }
};

std::string RelativeName(const fs::path& file, const fs::path& root) {
  std::error_code ec;
  const fs::path rel = fs::absolute(file, ec).lexically_normal().lexically_relative(fs::absolute(root, ec));
  return rel.empty() || *rel.begin() == ".." ? file.string() : rel.generic_string();
}

// The plugin libraries the scene's models come from: the config's model, the sensors' own ones
// and those a sequence names (SceneRun::SetUpSensors' choices), once each, sorted.
std::set<fs::path> PluginFiles(const SceneInput& in, const ConfigFile& config) {
  std::set<fs::path> files;
  const auto add = [&](const SensorModelChoice& c) {
    files.insert(c.plugin_path.empty() ? LoadPluginByName(c.name).path : LoadPlugin(c.plugin_path).path);
  };
  add(config.model);
  for (const SensorMount& m : config.sensors) {
    if (m.has_model) add(m.model);
  }
  for (const auto& [sensor, model] : in.models) files.insert(LoadPluginByName(model).path);
  return files;
}

// The "md5" of a part of a stored fingerprint ("" when it is not there).
std::string StoredMd5(const nlohmann::json& fingerprint, const char* part) {
  const auto it = fingerprint.find(part);
  return it != fingerprint.end() && it->is_object() ? it->value("md5", "") : "";
}

Json Flat(const nlohmann::json& j) {
  return j.is_structured() ? Json(j.flatten()) : Json::object();
}

// The configuration keys whose values differ, as dotted paths (a few; "…" for the rest).
std::string ChangedKeys(const nlohmann::json& before, const nlohmann::json& now) {
  const Json a = Flat(before), b = Flat(now);
  std::vector<std::string> keys;
  for (const auto& [key, value] : b.items()) {
    if (!a.contains(key) || a[key] != value) keys.push_back(key);
  }
  for (const auto& [key, value] : a.items()) {
    if (!b.contains(key)) keys.push_back(key);
  }
  std::string out;
  for (std::size_t i = 0; i < keys.size() && i < 3; ++i) {
    std::string dotted = keys[i].substr(1);
    std::replace(dotted.begin(), dotted.end(), '/', '.');
    out += (i == 0 ? "" : ", ") + dotted;
  }
  if (keys.size() > 3) out += fmt::format(" and {} more", keys.size() - 3);
  return out;
}

}  // namespace

Fingerprint SceneFingerprint(const SceneInput& in, const ConfigFile& config, const SceneRunOptions& options,
                             const SceneExtras& extras) {
  Fingerprint f;
  f.parmg_version = ParmgVersion();
  f.config_md5 = mrpt::system::md5(EffectiveConfigJson(config).dump());
  f.options = {{"format", in.format},
               {"version", in.format == "nuscenes" ? options.version : ""},
               {"cadence_hz", options.cadence_hz},
               {"frames_3d", options.frames_3d}};
  FilesHasher input;
  for (const fs::path& file : in.sources) input.Add(file, RelativeName(file, in.root));
  if (!extras.ground_truth_path.empty()) {
    std::vector<fs::path> truth;
    std::error_code ec;
    for (const auto& e : fs::recursive_directory_iterator(extras.ground_truth_path, ec)) {
      if (e.is_regular_file()) truth.push_back(e.path());
    }
    if (ec) throw InputError(extras.ground_truth_path + ": cannot read: " + ec.message());
    std::sort(truth.begin(), truth.end());
    for (const fs::path& file : truth) input.Add(file, RelativeName(file, in.root));
  }
  if (extras.scan_reference) f.options["reference"] = "radar_scan";  // the scans are the scene's sources already
  if (extras.lidar_reference) {  // scored against the LiDAR: its sweeps are inputs too
    f.options["reference"] = "lidar";
    for (const NuScenesSweep& s : extras.lidar_reference->sweeps) input.Add(s.file, RelativeName(s.file, in.root));
  }
  f.input = input.Done();
  FilesHasher models;
  for (const fs::path& file : PluginFiles(in, config)) models.Add(file, file.string());
  f.models = models.Done();
  const Json parts = {{"parmg_version", f.parmg_version},
                      {"config_md5", f.config_md5},
                      {"options", f.options},
                      {"input_md5", f.input.md5},
                      {"models_md5", f.models.md5}};
  f.digest = mrpt::system::md5(parts.dump());
  return f;
}

Json FingerprintJson(const Fingerprint& f) {
  const auto files = [](const FilesIdentity& id) {
    return Json{{"files", id.files}, {"bytes", id.bytes}, {"md5", id.md5}};
  };
  return {{"digest", f.digest},   {"parmg_version", f.parmg_version}, {"config_md5", f.config_md5},
          {"options", f.options}, {"input", files(f.input)},          {"models", files(f.models)}};
}

std::string WhyOutdated(const fs::path& summary_path, const Fingerprint& now, const ConfigFile& config) {
  std::ifstream file(summary_path);
  if (!file) return "no summary.json";
  nlohmann::json s;
  try {
    s = nlohmann::json::parse(file);
  } catch (const nlohmann::json::exception&) {
    return "its summary.json is not valid JSON";
  }
  if (!s.is_object() || !s.value("complete", false)) return "its summary.json is not complete";
  const nlohmann::json& stored = s.contains("fingerprint") ? s["fingerprint"] : nlohmann::json();
  if (!stored.is_object()) return "its summary.json has no fingerprint (an older parmg)";
  if (stored.value("digest", "") == now.digest) return "";
  if (stored.value("parmg_version", "") != now.parmg_version)
    return "parmg's version changed (" + stored.value("parmg_version", "?") + " -> " + now.parmg_version + ")";
  if (stored.value("config_md5", "") != now.config_md5) {
    // Compared as written: JSON has no infinity (it is written null).
    const std::string keys =
        ChangedKeys(s.value("config", nlohmann::json()), nlohmann::json::parse(EffectiveConfigJson(config).dump()));
    return "the configuration changed" + (keys.empty() ? "" : " (" + keys + ")");
  }
  const nlohmann::json options = stored.value("options", nlohmann::json());
  if (options != nlohmann::json(now.options))
    return "the options changed (" + options.dump() + " -> " + now.options.dump() + ")";
  if (StoredMd5(stored, "input") != now.input.md5) return "the input changed (files, sizes or modification times)";
  if (StoredMd5(stored, "models") != now.models.md5) return "a sensor-model plugin changed";
  return "the fingerprint differs";
}

}  // namespace parmg::pipeline
