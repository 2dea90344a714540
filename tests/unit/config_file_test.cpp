// SPDX-License-Identifier: BSD-3-Clause
// config/*.yaml: the shipped preset loads and every key reaches its consumer; bad keys are named.
#include "parmg/io/config_file.hpp"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "parmg/core/error.hpp"
#include "temp_dir.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

const fs::path kPreset = fs::path(PARMG_FIXTURES_DIR) / "../../config/nuscenes.yaml";

// The config files the tests write, side by side (so `extends:` finds a sibling by name) in one
// scratch folder per test process, made at the first write and removed at exit.
fs::path WriteConfig(const std::string& name, const std::string& text) {
  static const test::TempDir dir("cfg");
  const fs::path path = dir / name;
  std::ofstream(path) << text;
  return path;
}

void ExpectError(const std::string& text, const std::string& phrase) {
  const fs::path path = WriteConfig("bad.yaml", text);
  try {
    LoadConfigFile(path);
    ADD_FAILURE() << text;
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path.string() + ": ", 0), 0U) << e.what();
    EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
  }
  fs::remove(path);
}

TEST(ConfigFile, TheNuScenesPresetLoadsAndTheModelUsesEveryParam) {
  const ConfigFile c = LoadConfigFile(kPreset);
  EXPECT_DOUBLE_EQ(c.mapper.resolution_m, 0.25);
  EXPECT_DOUBLE_EQ(c.mapper.dynamic_tau_s, 0.1);
  EXPECT_EQ(c.mapper.filter.ambig_states, std::vector<int>({3}));
  EXPECT_DOUBLE_EQ(c.mapper.reference_view_in_ego.z(), 1.56);
  EXPECT_EQ(c.model.name, "radar_ism");
  EXPECT_EQ(c.model.params.Numbers("sigma_azimuth_near_deg", {}), std::vector<double>({0.3, 1.0, 5.0}));
  ASSERT_EQ(c.sensors.size(), 5U);
  EXPECT_EQ(c.sensors[1].name, "RADAR_FRONT_LEFT");
  EXPECT_NEAR(c.sensors[1].ego_from_sensor.translation().y(), 0.80, 1e-12);
  // The model reads every key of the params block (a leftover key would be an error).
  const ConfigFile fresh = LoadConfigFile(kPreset);
  EXPECT_NO_THROW(MakeSensorModel(fresh.model));
}

TEST(ConfigFile, UnknownKeysNameTheClosestValidKey) {
  ExpectError("grid:\n  resolutoin_m: 0.5\n", "grid.resolutoin_m: unknown key (did you mean 'grid.resolution_m'?)");
  ExpectError("filtre: {}\n", "filtre: unknown key (did you mean 'filter'?)");
  ExpectError("grid:\n  resolution_m: fast\n", "grid.resolution_m: has the wrong type");
  ExpectError("grid:\n  resolution_m: -1\n", "grid.resolution_m: must be a positive number");
  ExpectError("split:\n  method: guess\n", "split.method: must be 'velocity' or 'dyn_prop'");
  ExpectError("sensors:\n  - {name: A, translation: [1, 2]}\n", "sensors[0].translation: needs 3 numbers");
  ExpectError("sensors:\n  - {translation: [1, 2, 3]}\n", "sensors[0].name: is required");
  ExpectError("grid: [1, 2\n", "not valid YAML");
  try {
    LoadConfigFile("/nonexistent/parmg.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/parmg.yaml: no such config file");
  }
}

TEST(ConfigFile, KeysAndTextThatAreNoTextAreNamed) {
  // Found by tests/fuzz (config_file): a list or a map as a key escaped as yaml-cpp's exception,
  // and text that is not UTF-8 went on into summary.json, whose JSON writer threw.
  ExpectError("? [grid, layers]\n: 1\n", "(top level): a key must be text, got [grid, layers]");
  ExpectError("sensor_model:\n  params:\n    {a: 1}: 2\n", "sensor_model.params: a key must be text, got {a: 1}");
  ExpectError("sensor_model:\n  params:\n    accuracy: dat\xffsheet\n",
              "sensor_model.params.accuracy: is not UTF-8 text");
  ExpectError("sensor_model:\n  params:\n    p_\xc3hit: 0.7\n", "sensor_model.params: a key is not UTF-8 text");
  ExpectError("sensors:\n  - {name: \"RADAR_\xed\xa0\x80\"}\n", "sensors[0].name: is not UTF-8 text");  // a surrogate
  // YAML's escapes are code points, which yaml-cpp writes as UTF-8: fine.
  EXPECT_EQ(LoadConfigFile(WriteConfig("escapes.yaml", "sensor_model: {name: \"\\xe9t\\u00e9\"}\n")).model.name,
            "\xc3\xa9t\xc3\xa9");
  // A value quoted in the message stays on one line.
  ExpectError("grid: {resolution_m: \"0.5\\n0.25\"}\n", "(expected a number, got 0.5\\n0.25)");
}

TEST(ConfigFile, AliasesThatExpandBeyondAnyConfigAreRefused) {
  // Seven lines of anchors, each mapping ten keys to the one before: 10^7 params once expanded,
  // which the reader flattened for minutes into gigabytes.
  std::string text =
      "sensor_model:\n  params:\n    p0: &b0 {k0: 1, k1: 1, k2: 1, k3: 1, k4: 1, k5: 1, k6: 1, k7: 1, k8: 1, k9: 1}\n";
  for (int i = 1; i < 7; ++i) {
    text += "    p" + std::to_string(i) + ": &b" + std::to_string(i) + " {";
    for (int k = 0; k < 10; ++k) text += (k ? ", k" : "k") + std::to_string(k) + ": *b" + std::to_string(i - 1);
    text += "}\n";
  }
  ExpectError(text, "more than 100000 values once its aliases are expanded (an alias bomb?)");
}

TEST(ConfigFile, SetOverridesThatCannotBeAppliedAreNamed) {
  const fs::path path = WriteConfig("set.yaml", "sensors:\n  - {name: A}\n");
  const auto expect_error = [&](const std::string& item, const std::string& phrase) {
    try {
      LoadConfigFile(path, {item});
      ADD_FAILURE() << item;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--set " + item + ": ", 0), 0U) << e.what();
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    }
  };
  // std::stoul threw std::out_of_range for this one (tests/fuzz).
  expect_error("sensors[99999999999999999999].yaw_deg=1",
               "'sensors[99999999999999999999]': no list has that many items");
  expect_error("sensors[1].yaw_deg=1", "'sensors' has 1 items");
  expect_error("sensor_model.name=radar_\xe2\x82", "sensor_model.name: is not UTF-8 text");
  fs::remove(path);
}

TEST(ConfigFile, UnknownModelParamsAreRefusedByTheModel) {
  const fs::path path = WriteConfig("params.yaml", "sensor_model:\n  params:\n    sigma_range_nera_m: 0.1\n");
  const ConfigFile c = LoadConfigFile(path);
  try {
    MakeSensorModel(c.model);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sensor_model.params.sigma_range_nera_m: is not a parameter of this model"),
              std::string::npos)
        << e.what();
  }
  fs::remove(path);
}

TEST(ConfigFile, ClosestKey) {
  EXPECT_EQ(ClosestKey("resolutoin_m", {"edge_m", "resolution_m", "memory_limit_mb"}), "resolution_m");
  EXPECT_EQ(ClosestKey("x", {"a", "xy"}), "a");  // ties keep the first
}

}  // namespace
}  // namespace parmg

namespace parmg {
namespace {

TEST(ConfigFile, ExtendsMergesOntoItsBaseKeyByKey) {
  const fs::path base = WriteConfig("base.yaml",
                                    "grid: {resolution_m: 0.5, edge_m: 60.0}\n"
                                    "sensor_model: {params: {p_hit: 0.8, penetration: 0.5}}\n");
  const fs::path child = WriteConfig("child.yaml", "extends: " + base.filename().string() +
                                                       "\ngrid: {resolution_m: 0.25}\n"
                                                       "sensor_model: {params: {penetration: 0.0}}\n"
                                                       "layers: {occlusion_above_log_odds: 1.5}\n");
  const ConfigFile c = LoadConfigFile(child, {"sensor_model.params.p_free_near=0.4"});
  EXPECT_DOUBLE_EQ(c.mapper.resolution_m, 0.25);  // the child's
  EXPECT_DOUBLE_EQ(c.mapper.edge_m, 60.0);        // the base's, kept beside it
  EXPECT_FLOAT_EQ(c.mapper.occlusion_above, 1.5F);
  EXPECT_DOUBLE_EQ(c.model.params.Number("p_hit", 0.0), 0.8);
  EXPECT_DOUBLE_EQ(c.model.params.Number("penetration", 1.0), 0.0);
  EXPECT_DOUBLE_EQ(c.model.params.Number("p_free_near", 0.0), 0.4);  // --set comes last
  fs::remove(base);
  fs::remove(child);
}

TEST(ConfigFile, AnotherModelThanTheBasesStartsFromItsOwnParams) {
  const fs::path base = WriteConfig("base_model.yaml",
                                    "grid: {resolution_m: 0.5}\n"
                                    "sensor_model: {name: radar_ism, params: {p_hit: 0.8, penetration: 0.5}}\n");
  // The same model: params merged, key by key.
  const fs::path same = WriteConfig("same_model.yaml",
                                    "extends: base_model\n"
                                    "sensor_model: {name: radar_ism, params: {p_hit: 0.7}}\n");
  ConfigFile c = LoadConfigFile(same, {});
  EXPECT_DOUBLE_EQ(c.model.params.Number("p_hit", 0.0), 0.7);
  EXPECT_DOUBLE_EQ(c.model.params.Number("penetration", 0.0), 0.5);
  // Another model: only its own params (and --set's); the rest of the base still merged.
  const fs::path other = WriteConfig("other_model.yaml",
                                     "extends: base_model\n"
                                     "sensor_model: {name: power_row, params: {p_max: 0.9}}\n");
  c = LoadConfigFile(other, {"sensor_model.params.p_free=0.4"});
  EXPECT_EQ(c.model.name, "power_row");
  EXPECT_DOUBLE_EQ(c.model.params.Number("p_max", 0.0), 0.9);
  EXPECT_DOUBLE_EQ(c.model.params.Number("p_free", 0.0), 0.4);
  EXPECT_DOUBLE_EQ(c.model.params.Number("p_hit", -1.0), -1.0);  // not inherited
  EXPECT_DOUBLE_EQ(c.model.params.Number("penetration", -1.0), -1.0);
  EXPECT_DOUBLE_EQ(c.mapper.resolution_m, 0.5);
  // Another model and no params of its own: none at all.
  const fs::path bare = WriteConfig("bare_model.yaml", "extends: base_model\nsensor_model: {name: umrr_ism}\n");
  c = LoadConfigFile(bare, {});
  EXPECT_DOUBLE_EQ(c.model.params.Number("p_hit", -1.0), -1.0);
  for (const fs::path& p : {base, same, other, bare}) fs::remove(p);
}

TEST(ConfigFile, ExtendsABareNameFindsThePresetUnlessAFileBesideItHasThatName) {
  // No nuscenes.yaml beside it: the preset (config/nuscenes.yaml: 0.125 m, the evidential layer).
  const fs::path child = WriteConfig("child_of_preset.yaml", "extends: nuscenes\nfilter: {max_range_m: 40.0}\n");
  ConfigFile c = LoadConfigFile(child, {});
  const ConfigFile preset = LoadConfigFile(ConfigPresetDir() / "nuscenes.yaml", {});
  EXPECT_DOUBLE_EQ(c.mapper.resolution_m, preset.mapper.resolution_m);
  EXPECT_EQ(c.mapper.evidential, preset.mapper.evidential);
  EXPECT_TRUE(c.mapper.evidential);
  EXPECT_DOUBLE_EQ(c.mapper.filter.max_range_m, 40.0);
  // A file of that name beside it wins.
  const fs::path local = WriteConfig("nuscenes.yaml", "grid: {resolution_m: 0.75}\n");
  c = LoadConfigFile(child, {});
  EXPECT_DOUBLE_EQ(c.mapper.resolution_m, 0.75);
  fs::remove(local);
  fs::remove(child);
}

TEST(ConfigFile, ExtendsThatCannotBeFollowedNameTheFile) {
  ExpectError("extends: no_such_base\n", "key 'extends'");
  ExpectError("extends: [a, b]\n", "key 'extends' must name a config file");
  // A cycle: a extends b, b extends a.
  const fs::path a = WriteConfig("cycle_a.yaml", "extends: cycle_b.yaml\n");
  const fs::path b = WriteConfig("cycle_b.yaml", "extends: " + a.filename().string() + "\n");
  try {
    LoadConfigFile(a);
    ADD_FAILURE() << "a cycle was followed";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("more than 8 files deep"), std::string::npos) << e.what();
  }
  fs::remove(a);
  fs::remove(b);
}

TEST(ConfigFile, ThePresetsLoadAndDifferWhereTheyShould) {
  const fs::path dir = kPreset.parent_path();
  const ConfigFile def = LoadConfigFile(kPreset);
  const ConfigFile thesis = LoadConfigFile(dir / "thesis.yaml");
  const ConfigFile los = LoadConfigFile(dir / "line_of_sight.yaml");
  EXPECT_EQ(thesis.model.params.String("empty_area", ""), "penetrating");
  EXPECT_EQ(los.model.params.String("empty_area", ""), "line_of_sight");
  EXPECT_EQ(def.model.params.String("empty_area", ""), "line_of_sight");
  EXPECT_GT(def.mapper.occlusion_above, 0.0F);
  EXPECT_EQ(thesis.mapper.occlusion_above, 0.0F);
  EXPECT_EQ(thesis.sensors.size(), def.sensors.size());  // the mounts come from nuscenes.yaml
  for (const ConfigFile* c : {&def, &thesis, &los}) EXPECT_NO_THROW(MakeSensorModel(c->model));
}

}  // namespace
}  // namespace parmg
