// SPDX-License-Identifier: BSD-3-Clause
// The key table (ConfigKeys, MountKeys): each entry is read from a file and from --set, shows in
// the effective config, and names the source, key and value when the value is bad.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "temp_dir.hpp"

#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// A config file of its own per test (tests run in parallel under ctest).
class ConfigKeysTest : public ::testing::Test {
 protected:
  fs::path Write(const std::string& text) {
    const fs::path p = dir_ / "c.yaml";
    std::ofstream(p) << text;
    return p;
  }
  std::string ErrorOf(const std::string& text, const std::vector<std::string>& sets = {}) {
    try {
      LoadConfigFile(Write(text), sets);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  }
  test::TempDir scratch_{"keys"};
  const fs::path& dir_ = scratch_.path();
};

TEST_F(ConfigKeysTest, EveryEntryIsComplete) {
  std::set<std::string> paths;
  for (const ConfigKey& k : ConfigKeys()) {
    EXPECT_TRUE(paths.insert(k.path).second) << "twice: " << k.path;
    EXPECT_FALSE(k.doc.empty()) << k.path;
    EXPECT_FALSE(k.type.empty()) << k.path;
    EXPECT_TRUE(k.read && k.value) << k.path;
    EXPECT_FALSE(k.default_value.is_null()) << k.path;
  }
  for (const MountKey& k : MountKeys()) EXPECT_FALSE(k.doc.empty()) << k.path;
  // An empty file is the defaults, and the effective config shows each at its path.
  const Json defaults = EffectiveConfigJson(LoadConfigFile(Write("{}\n")));
  for (const ConfigKey& k : ConfigKeys()) {
    const std::string section = k.path.substr(0, k.path.find('.'));
    const std::string name = k.json_name.empty() ? k.path.substr(k.path.find('.') + 1) : k.json_name;
    EXPECT_EQ(defaults.at(section).at(name), k.default_value) << k.path;
  }
  EXPECT_TRUE(defaults["sensor_model"]["params"].is_null());  // the model's defaults are its own
}

TEST_F(ConfigKeysTest, EveryKeyIsReadFromAFileAndFromSet) {
  // Each key given its default, written as JSON (a YAML flow value), in a file and with --set.
  for (const ConfigKey& k : ConfigKeys()) {
    const std::string value = k.default_value.dump();
    const std::string section = k.path.substr(0, k.path.find('.'));
    const std::string name = k.path.substr(k.path.find('.') + 1);
    const ConfigFile from_file = LoadConfigFile(Write(section + ":\n  " + name + ": " + value + "\n"));
    EXPECT_EQ(k.value(from_file), k.default_value) << k.path;
    const ConfigFile from_set = LoadConfigFile(Write("{}\n"), {k.path + "=" + value});
    EXPECT_EQ(k.value(from_set), k.default_value) << k.path;
  }
}

TEST_F(ConfigKeysTest, TheWindowKeysAreSettable) {
  const ConfigFile c = LoadConfigFile(Write("grid:\n  window_margin_cells: 5\n"), {"grid.scroll_step_cells=4"});
  EXPECT_EQ(c.mapper.window_margin_cells, 5);
  EXPECT_EQ(c.mapper.scroll_step_cells, 4);
  const Json j = EffectiveConfigJson(c);
  EXPECT_EQ(j["grid"]["window_margin_cells"], 5);
  EXPECT_EQ(j["grid"]["scroll_step_cells"], 4);
  EXPECT_EQ(ErrorOf("grid:\n  scroll_step_cells: -1\n"),
            (dir_ / "c.yaml").string() + ": grid.scroll_step_cells: must be a whole number >= 0, got -1");
  EXPECT_NE(ErrorOf("grid:\n  window_margin_cells: 1.5\n").find("grid.window_margin_cells: has the wrong type"),
            std::string::npos);
}

TEST_F(ConfigKeysTest, BadValuesNameTheSourceTheKeyAndTheValue) {
  const std::string file = (dir_ / "c.yaml").string();
  EXPECT_EQ(ErrorOf("layers:\n  hit_priority_s: 2\n"),
            file + ": layers.hit_priority_s: must be a number in [0, 1], got 2");
  EXPECT_EQ(ErrorOf("{}\n", {"layers.hit_priority_s=2"}),
            "--set layers.hit_priority_s=2: layers.hit_priority_s: must be a number in [0, 1], got 2");
  EXPECT_EQ(ErrorOf("{}\n", {"grid.resolutoin_m=1"}),
            "--set grid.resolutoin_m=1: grid.resolutoin_m: unknown key (did you mean 'grid.resolution_m'?)");
  EXPECT_EQ(ErrorOf("{}\n", {"filter.max_range_m=far"}),
            "--set filter.max_range_m=far: filter.max_range_m: has the wrong type (expected a number, got far)");
  EXPECT_EQ(ErrorOf("{}\n", {"filter.dyn_props=[0, 300]"}),
            "--set filter.dyn_props=[0, 300]: filter.dyn_props: must be a list of whole numbers in [-128, 127], got "
            "[0, 300]");
  // A key the file gives is blamed on the file even when another key comes from --set.
  EXPECT_EQ(ErrorOf("split:\n  method: guess\n", {"grid.edge_m=50"}),
            file + ": split.method: must be 'velocity' or 'dyn_prop', got 'guess'");
  // Checks that relate keys name the --set that gave the key.
  EXPECT_EQ(ErrorOf("{}\n", {"layers.shield_above_log_odds=9"}).rfind("--set layers.shield_above_log_odds=9: ", 0), 0U);
}

TEST_F(ConfigKeysTest, SetReachesAnItemOfTheSensorsList) {
  const std::string two = "sensors:\n  - {name: A, translation: [1, 0, 0.5], yaw_deg: 0}\n  - {name: B}\n";
  const ConfigFile c = LoadConfigFile(Write(two), {"sensors[1].yaw_deg=90", "sensors[0].translation=[2, 0, 0.5]"});
  EXPECT_NEAR(c.sensors[1].ego_from_sensor.linear()(1, 0), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(c.sensors[0].ego_from_sensor.translation().x(), 2.0);
  EXPECT_EQ(ErrorOf(two, {"sensors[2].yaw_deg=1"}), "--set sensors[2].yaw_deg=1: 'sensors' has 2 items");
  EXPECT_EQ(ErrorOf(two, {"sensors[0].yaw=1"}),
            "--set sensors[0].yaw=1: sensors[0].yaw: unknown key (did you mean 'sensors[0].name'?)");
  EXPECT_EQ(ErrorOf(two, {"sensors[0].rotation=[1, 0, 0, 0]"}),
            "--set sensors[0].rotation=[1, 0, 0, 0]: sensors[0]: give rotation or yaw_deg, not both");
  EXPECT_EQ(ErrorOf(two, {"sensors[x].name=C"}),
            "--set sensors[x].name=C: 'sensors[x]': a list index is a whole number");
}

}  // namespace
}  // namespace parmg
