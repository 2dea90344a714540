// SPDX-License-Identifier: BSD-3-Clause
// config/nuscenes.yaml says a missing key takes the built-in default and marks with [Q] the keys
// that differ from it; config/thesis.yaml spells out the defaults. These tests hold the files to
// that: every value written in them equals the code's default, except the [Q] keys, which must
// differ. Host keys are compared with the key table's defaults; a sensor model's params with the
// reference plugin, which exposes no defaults (the plugin ABI has only a factory), so a param
// counts as default when a model given only it produces the same evidence, bit for bit, as a model
// given no params.
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "parmg/io/config_file.hpp"
#include "parmg/model/polar_evidence.hpp"
#include "parmg/model/sensor_model.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

const fs::path kConfigDir = fs::path(PARMG_FIXTURES_DIR) / "../../config";

// A key written in a preset: its dotted path and whether its comment marks it [Q].
struct PresetKey {
  std::string path;
  bool marked_q = false;
};

// The keys with a value in a preset, from its text: the presets are block-style YAML, one key per
// line, nesting by indentation. YAML parsers drop comments, and the [Q] marks live in them.
std::vector<PresetKey> KeysWritten(const fs::path& file) {
  std::ifstream in(file);
  EXPECT_TRUE(in) << file;
  std::vector<std::pair<std::size_t, std::string>> open;  // (indent, name) of the enclosing maps
  std::vector<PresetKey> keys;
  for (std::string line; std::getline(in, line);) {
    // `<indent><name>:<value> #<comment>`; comments, blank lines and `- {...}` items are skipped.
    const std::size_t indent = line.find_first_not_of(' ');
    if (indent == std::string::npos ||
        !(std::isalpha(static_cast<unsigned char>(line[indent])) || line[indent] == '_')) {
      continue;
    }
    std::size_t end = indent;
    while (end < line.size() && (std::isalnum(static_cast<unsigned char>(line[end])) || line[end] == '_')) ++end;
    if (end == line.size() || line[end] != ':') continue;
    const std::string name = line.substr(indent, end - indent);
    const std::size_t hash = line.find('#', end);
    const std::string comment = hash == std::string::npos ? "" : line.substr(hash);
    const std::string rest = line.substr(end + 1, hash == std::string::npos ? std::string::npos : hash - end - 1);
    const bool has_value = rest.find_first_not_of(" \t") != std::string::npos;
    while (!open.empty() && open.back().first >= indent) open.pop_back();
    std::string path;
    for (const auto& [i, parent] : open) path += parent + ".";
    path += name;
    if (!has_value) {
      open.emplace_back(indent, name);
    } else {
      keys.push_back({path, comment.find("[Q]") != std::string::npos});
    }
  }
  return keys;
}

// The value at a dotted path of EffectiveConfigJson (a ConfigKey's json_name in the last place).
Json ValueAt(const Json& config, const ConfigKey& key) {
  const Json* at = &config;
  std::size_t start = 0;
  for (std::size_t dot = key.path.find('.'); dot != std::string::npos; dot = key.path.find('.', start)) {
    at = &at->at(key.path.substr(start, dot - start));
    start = dot + 1;
  }
  return at->at(key.json_name.empty() ? key.path.substr(start) : key.json_name);
}

RadarDetection Polar(double range_m, double azimuth_deg, float rcs_dbsm) {
  RadarDetection d;
  const double a = azimuth_deg * M_PI / 180.0;
  d.x_m = static_cast<float>(range_m * std::cos(a));
  d.y_m = static_cast<float>(range_m * std::sin(a));
  d.rcs_dbsm = rcs_dbsm;
  return d;
}

// A scan that exercises every option of the reference model: near and far range, azimuths out to
// the near field's edge (wide σ_θ), neighbours 1° and 5° to 20° apart (cones), targets behind
// one another on a bearing (penetration), weak and strong RCS.
std::vector<RadarDetection> RichScan() {
  std::vector<RadarDetection> s;
  for (int i = 0; i < 25; ++i) s.push_back(Polar(4.0 + 2.7 * i, -58.0 + 4.8 * i, static_cast<float>(-15 + 1.5 * i)));
  for (int i = 0; i < 6; ++i) s.push_back(Polar(30.0, 10.0 + 1.0 * i, 5.0F));
  for (const double az : {-30.0, -10.0, 20.0, 40.0}) s.push_back(Polar(60.0, az, 12.0F));
  for (const double r : {8.0, 16.0, 33.0}) s.push_back(Polar(r, -3.0, 0.0F));
  s.push_back(Polar(90.0, 2.0, 25.0F));
  return s;
}

PolarEvidence Evaluate(const SensorModel& model) {
  const std::vector<RadarDetection> detections = RichScan();
  RadarScan scan;
  scan.sensor = "R";
  scan.detections = detections;
  PolarEvidence e;
  e.Reset(model.Grid());
  model.Evaluate(scan, std::vector<std::uint8_t>(detections.size(), 0), e);
  return e;
}

bool SameEvidence(const PolarEvidence& a, const PolarEvidence& b) {
  return a.los_reach_m == b.los_reach_m && a.free_reach_m == b.free_reach_m &&
         a.free_los_log_odds == b.free_los_log_odds && a.free_nlos_log_odds == b.free_nlos_log_odds &&
         a.patches.size() == b.patches.size() && a.patch_values == b.patch_values;
}

// Checks the values written in 'preset' against the defaults; [Q] keys must differ, and only
// where 'marks_allowed'.
void ExpectDefaultsExceptMarked(const std::string& preset, bool marks_allowed) {
  const fs::path file = kConfigDir / preset;
  const ConfigFile loaded = LoadConfigFile(file);
  const Json effective = EffectiveConfigJson(loaded);
  const std::vector<PresetKey> written = KeysWritten(file);
  ASSERT_GT(written.size(), 10U) << preset;
  SensorModelChoice none = loaded.model;
  const std::vector<std::map<std::string, double>> kBases = {{}, {{"p_hit", 0.99995}, {"p_free_near", 1e-4}}};
  // Params that the model takes only with another: negative information needs line of sight.
  const std::map<std::string, std::map<std::string, double>> kNeeds = {
      {"detection_probability", {{"penetration", 0.0}}}};
  for (const PresetKey& w : written) {
    SCOPED_TRACE(preset + ": " + w.path + (w.marked_q ? " [Q]" : ""));
    if (w.path == "extends") continue;
    if (!marks_allowed) {
      EXPECT_FALSE(w.marked_q);
    }
    const std::string params = "sensor_model.params.";
    if (w.path.rfind(params, 0) == 0) {
      // The param alone on the model with no params, and on one pushed into the probability clamps
      // (where p_min and p_max show); default only if neither changes the evidence.
      const std::string name = w.path.substr(params.size());
      bool same = true;
      for (std::map<std::string, double> base : kBases) {
        if (base.count(name) > 0) continue;
        if (const auto needs = kNeeds.find(name); needs != kNeeds.end())
          base.insert(needs->second.begin(), needs->second.end());
        SensorModelChoice with = none, without = none;
        with.params = without.params = ModelParams("sensor_model.params");
        for (const auto& [k, v] : base) {
          with.params.SetNumbers(k, {v});
          without.params.SetNumbers(k, {v});
        }
        if (const auto n = loaded.model.params.numbers().find(name); n != loaded.model.params.numbers().end()) {
          with.params.SetNumbers(name, n->second);
        } else {
          with.params.SetString(name, loaded.model.params.String(name, ""));
        }
        same = same && SameEvidence(Evaluate(*MakeSensorModel(with)), Evaluate(*MakeSensorModel(without)));
      }
      EXPECT_EQ(same, !w.marked_q);
      continue;
    }
    const auto& keys = ConfigKeys();
    const auto key = std::find_if(keys.begin(), keys.end(), [&](const ConfigKey& k) { return k.path == w.path; });
    ASSERT_NE(key, keys.end()) << "not a key of the table";
    const Json value = ValueAt(effective, *key);
    if (w.marked_q) {
      EXPECT_NE(value, key->default_value) << value.dump();
    } else {
      EXPECT_EQ(value, key->default_value)
          << value.dump() << " in the file, " << key->default_value.dump() << " in the code";
    }
  }
}

TEST(ConfigPresets, TheNuScenesPresetShowsTheDefaultsExceptItsMarkedChoices) {
  ExpectDefaultsExceptMarked("nuscenes.yaml", true);
}

TEST(ConfigPresets, TheNuScenesPresetWritesEveryHostKey) {
  // It is the commented list of every key (config/README.md): a key the table has and the file
  // lacks is undocumented there.
  const std::vector<PresetKey> written = KeysWritten(kConfigDir / "nuscenes.yaml");
  for (const ConfigKey& k : ConfigKeys()) {
    if (k.path == "sensor_model.plugin") continue;  // the preset names its model; a path is for other plugins
    EXPECT_TRUE(std::any_of(written.begin(), written.end(), [&](const PresetKey& w) { return w.path == k.path; }))
        << k.path;
  }
}

TEST(ConfigPresets, TheThesisPresetWritesOnlyDefaults) {
  ExpectDefaultsExceptMarked("thesis.yaml", false);
}

}  // namespace
}  // namespace parmg
