// SPDX-License-Identifier: BSD-3-Clause
// `parmg plugins`, and one vehicle mixing sensor models (sequence.yaml names, config per sensor).
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "temp_dir.hpp"

namespace parmg::test {
namespace {

namespace fs = std::filesystem;

TEST(CliPlugins, ListsModelsAbiAndOrigin) {
  const CommandResult r = RunParmg("plugins --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["schema"], "parmg.plugins/1");
  EXPECT_EQ(j["host_abi_version"], 1);
  std::set<std::string> names;
  for (const auto& p : j["plugins"]) {
    names.insert(p["name"].get<std::string>());
    EXPECT_EQ(p["abi_version"], 1);
    EXPECT_EQ(p["origin"], "next to the executable");
    EXPECT_TRUE(fs::is_regular_file(p["path"].get<std::string>()));
  }
  EXPECT_TRUE(names.count("radar_ism") && names.count("umrr_ism"));
  const CommandResult text = RunParmg("plugins");
  EXPECT_NE(text.out.find("umrr_ism         1  next to the executable"), std::string::npos) << text.out;
}

TEST(CliPlugins, BadLibrariesOnTheSearchPathAreListedAndFailTheCommand) {
  ::setenv("PARMG_PLUGIN_PATH", PARMG_TEST_PLUGIN_DIR, 1);
  const CommandResult r = RunParmg("plugins --json");
  ::unsetenv("PARMG_PLUGIN_PATH");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("2 plugin libraries failed to load"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  int errors = 0, loaded = 0;
  for (const auto& p : j["plugins"]) {
    if (p.contains("error")) {
      ++errors;
      EXPECT_NE(p["error"].get<std::string>().find(p["path"].get<std::string>()), std::string::npos);
    } else {
      ++loaded;
    }
  }
  EXPECT_EQ(errors, 2);  // bad ABI, no entry symbol
  EXPECT_EQ(loaded, 4);  // the throwing and NaN test models and the two in-tree ones
}

class CliMix : public ::testing::Test {
 protected:
  nlohmann::json Map(const std::string& config, int expect = 0, std::string* err = nullptr) {
    std::ofstream(dir_ / "c.yaml") << config;
    const CommandResult r =
        RunParmg("map " + ShellQuote(PARMG_FIXTURES_DIR "/sequence_umrr") + " --force --out " +
                 ShellQuote((dir_ / "out").string()) + " --config " + ShellQuote((dir_ / "c.yaml").string()));
    EXPECT_EQ(r.exit_code, expect) << r.err;
    if (err) *err = r.err;
    if (expect != 0) return {};
    std::ifstream in(dir_ / "out" / "umrr" / "summary.json");
    return nlohmann::json::parse(in);
  }
  const TempDir tmp_{"cli_mix"};
  const fs::path dir_ = tmp_.path();
};

TEST_F(CliMix, SequenceNamesAModelPerSensorAndTheConfigCanOverrideOne) {
  const auto s = Map("grid: {resolution_m: 0.25}\n");
  ASSERT_EQ(s["sensors"].size(), 2U);
  for (const auto& x : s["sensors"]) {
    EXPECT_EQ(x["model"], "umrr_ism");
    EXPECT_EQ(x["from"], "sequence.yaml");
  }
  // The UMRR model marks no free space past its targets: every empty cell is in line of sight.
  EXPECT_GT(s["final_metrics"]["occupied"].get<int>(), 100);
  EXPECT_GT(s["final_metrics"]["empty"].get<int>(), 1000);
  const auto mixed =
      Map("grid: {resolution_m: 0.25}\nsensors:\n"
          "  - {name: CORNER_RIGHT, translation: [3.5, -0.8, 0.5], yaw_deg: -45,\n"
          "     sensor_model: {name: radar_ism, params: {penetration: 0.5}}}\n");
  EXPECT_EQ(mixed["sensors"][0]["model"], "umrr_ism");
  EXPECT_EQ(mixed["sensors"][1]["model"], "radar_ism");
  EXPECT_EQ(mixed["sensors"][1]["from"], "config sensors[].sensor_model");
  EXPECT_NE(mixed["final_metrics"]["empty"], s["final_metrics"]["empty"]);
  std::string err;
  Map("sensors:\n  - {name: CORNER_RIGHT, translation: [0, 0, 0], sensor_model: {name: umrr_ism, params: {gain: 2}}}\n",
      1, &err);
  EXPECT_NE(err.find("libparmg_umrr_ism.so: model 'umrr_ism' rejected its params: sensors[0].sensor_model.params.gain: "
                     "is not a parameter of this model"),
            std::string::npos)
      << err;
  Map("sensors:\n  - {name: CORNER_RIGHT, translation: [0, 0, 0], sensor_model: {name: nosuch}}\n", 1, &err);
  EXPECT_NE(err.find("nosuch"), std::string::npos) << err;
}

TEST_F(CliMix, AModelReturningNonFiniteEvidenceStopsItsSceneNamingSensorModelAndLibrary) {
  const std::string lib = std::string(PARMG_TEST_PLUGIN_DIR) + "/libparmg_nan_evidence.so";
  // The UMRR fixture's detections with a sequence.yaml that names no model: the config's is used.
  const fs::path seq = dir_ / "seq";
  fs::create_directories(seq);
  for (const char* f : {"ego_poses.csv", "detections.csv"})
    fs::copy_file(fs::path(PARMG_FIXTURES_DIR "/sequence_umrr") / f, seq / f);
  std::ofstream(seq / "sequence.yaml")
      << "name: plain\nsensors:\n"
         "  - {name: CORNER_LEFT, translation: [3.5, 0.8, 0.5], rotation: [1, 0, 0, 0]}\n"
         "  - {name: CORNER_RIGHT, translation: [3.5, -0.8, 0.5], rotation: [1, 0, 0, 0]}\n";
  std::ofstream(dir_ / "nan.yaml") << "sensor_model: {name: nan_evidence, plugin: " << lib << "}\n";
  const CommandResult r = RunParmg("map " + ShellQuote(seq.string()) + " --out " + ShellQuote((dir_ / "o").string()) +
                                   " --config " + ShellQuote((dir_ / "nan.yaml").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("(model 'nan_evidence' from " + lib +
                       "): model evidence has a non-finite free log-odds at "
                       "range bin 7"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "o" / "plain" / "summary.json"));  // nothing half-written claims completeness
}

}  // namespace
}  // namespace parmg::test
