// SPDX-License-Identifier: BSD-3-Clause
// --config NAME|FILE and --set on every command that reads a config (map, demo, bench, bench
// --quality, simulate): the same one-line errors, exit code 1, and a valid --set takes effect.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include "temp_dir.hpp"

#include "cli_support.hpp"

namespace parmg::test {
namespace {

namespace fs = std::filesystem;

class CliConfig : public ::testing::Test {
 protected:
  [[nodiscard]] std::string Q(const fs::path& p) const { return ShellQuote(p.string()); }
  static nlohmann::json ReadJson(const fs::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
  }
  // Each command that takes a config, with the options that make it quick.
  [[nodiscard]] std::vector<std::pair<std::string, std::string>> Commands() const {
    return {{"map",
             "map " + ShellQuote(std::string(PARMG_FIXTURES_DIR) + "/sequence_street") + " --out " + Q(dir_ / "map")},
            {"demo", "demo --out " + Q(dir_ / "demo") + " --duration 2 --no-lidar"},
            {"bench", "bench --frames 1 --no-peers --resolution 1"},
            {"bench --quality", "bench --quality --seeds 5 --duration 1"},
            {"simulate", "simulate --out " + Q(dir_ / "sim") + " --duration 1 --no-lidar"}};
  }
  TempDir scratch_{"cliconfig"};
  const fs::path& dir_ = scratch_.path();
};

// One line on stderr naming the problem, nothing on stdout, exit code 1.
void ExpectOneLineError(const CommandResult& r, const std::string& needle, const std::string& what) {
  EXPECT_EQ(r.exit_code, 1) << what << ": " << r.err;
  EXPECT_EQ(r.err.rfind("parmg: error: ", 0), 0U) << what << ": " << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << what << ": " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << what << ": " << r.err;
  EXPECT_EQ(r.out, "") << what;
}

TEST_F(CliConfig, EveryCommandRefusesAnUnknownKeyABadValueAndAnUnknownPreset) {
  for (const auto& [name, command] : Commands()) {
    ExpectOneLineError(RunParmg(command + " --set grid.resolutoin_m=1"),
                       "--set grid.resolutoin_m=1: grid.resolutoin_m: unknown key (did you mean "
                       "'grid.resolution_m'?)",
                       name);
    ExpectOneLineError(RunParmg(command + " --set layers.hit_priority_s=2"),
                       "--set layers.hit_priority_s=2: layers.hit_priority_s: must be a number in [0, 1], got 2", name);
    ExpectOneLineError(RunParmg(command + " --set filter.max_range_m=far"),
                       "filter.max_range_m: has the wrong type (expected a number, got far)", name);
    ExpectOneLineError(RunParmg(command + " --set grid.resolution_m"), "--set grid.resolution_m: expected key=value",
                       name);
    ExpectOneLineError(RunParmg(command + " --config no_such_preset"), "--config no_such_preset: no such config file",
                       name);
  }
  EXPECT_FALSE(fs::exists(dir_ / "sim" / "v1.0-mini"));  // nothing was simulated
  EXPECT_FALSE(fs::exists(dir_ / "demo" / "dataset"));
}

TEST_F(CliConfig, MapWritesTheSetKeysInTheEffectiveConfig) {
  const CommandResult r =
      RunParmg(Commands()[0].second + " --set grid.window_margin_cells=3 --set grid.scroll_step_cells=8");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json c = ReadJson(dir_ / "map" / "street" / "summary.json")["config"];
  EXPECT_EQ(c["grid"]["window_margin_cells"], 3);
  EXPECT_EQ(c["grid"]["scroll_step_cells"], 8);
}

TEST_F(CliConfig, DemoMapsAtTheSetResolutionWithEveryConfiguration) {
  const CommandResult r = RunParmg(Commands()[1].second + " --set grid.resolution_m=0.5 --config nuscenes");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mapped at 0.5 m: 201 x 201 cells"), std::string::npos) << r.out;
  for (const char* summary : {"summary.json", "thesis/summary.json", "line_of_sight/summary.json"}) {
    EXPECT_EQ(ReadJson(dir_ / "demo" / summary)["config"]["grid"]["resolution_m"], 0.5) << summary;
  }
}

TEST_F(CliConfig, TheTimingBenchUsesTheSetKeysAndRefusesItsOwnGridKeys) {
  const CommandResult r = RunParmg(Commands()[2].second + " --json --set filter.max_range_m=30 --config thesis");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["load"]["max_range_m"], 30.0);
  ExpectOneLineError(
      RunParmg(Commands()[2].second + " --set grid.resolution_m=0.5"),
      "--set grid.resolution_m=0.5: the timing bench sets grid.resolution_m with --resolution and --edge", "bench");
}

TEST_F(CliConfig, SimulatePlacesTheRadarsOfTheSetSensorsItem) {
  const CommandResult r =
      RunParmg(Commands()[4].second + " --config nuscenes --set " + ShellQuote("sensors[0].translation=[3.5, 0, 0.5]"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  bool found = false;
  for (const auto& c : ReadJson(dir_ / "sim" / "v1.0-mini" / "calibrated_sensor.json")) {
    found = found || c["translation"] == nlohmann::json({3.5, 0.0, 0.5});
  }
  EXPECT_TRUE(found);
  ExpectOneLineError(RunParmg(Commands()[4].second + " --force --set " + ShellQuote("sensors[7].yaw_deg=1")),
                     "--set sensors[7].yaw_deg=1: 'sensors' has 5 items", "simulate");
}

}  // namespace
}  // namespace parmg::test
