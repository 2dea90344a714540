// SPDX-License-Identifier: BSD-3-Clause
// `parmg plugins` and `parmg plugins --check`, and one vehicle mixing sensor models (sequence.yaml
// names, config per sensor).
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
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
  EXPECT_TRUE(names.count("radar_ism") && names.count("umrr_ism") && names.count("power_row"));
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
  // The throwing, NaN, segfaulting and hanging test models and the three in-tree ones: listing only
  // loads a library, so one whose code crashes or hangs when called is listed like any other.
  EXPECT_EQ(loaded, 7);
  std::set<std::string> names;
  for (const auto& p : j["plugins"])
    if (p["name"].is_string()) names.insert(p["name"].get<std::string>());
  EXPECT_TRUE(names.count("segfault_evidence") && names.count("hang_evidence")) << r.out;
}

// The --timeout of the checks: short, but a good plugin's check (about 0.3 s here, mostly the
// process's start-up) must fit in it also under the sanitizers.
#ifdef __SANITIZE_ADDRESS__
constexpr int kTimeoutS = 10;
#else
constexpr int kTimeoutS = 2;
#endif

// `parmg plugins --check`: each library's contract kit in a process of its own, with a timeout.
class CliPluginsCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path in_tree = fs::path(PARMG_EXE).parent_path().parent_path() / "lib" / "parmg" / "plugins";
    fs::copy_file(in_tree / "libparmg_radar_ism.so", dir_ / "libparmg_radar_ism.so");  // a good one
    for (const char* bad : {"segfault_evidence", "hang_evidence", "nan_evidence", "bad_abi"}) {
      const std::string file = std::string("libparmg_") + bad + ".so";
      fs::copy_file(fs::path(PARMG_TEST_PLUGIN_DIR) / file, dir_ / file);
    }
    fs::copy_file(fs::path(PARMG_CRASH_ON_LOAD_PLUGIN_DIR) / "libparmg_crash_on_load.so",
                  dir_ / "libparmg_crash_on_load.so");
  }
  CommandResult Check(const std::string& options, double* seconds = nullptr) {
    ::setenv("PARMG_PLUGIN_PATH", dir_.c_str(), 1);
    const auto t0 = std::chrono::steady_clock::now();
    CommandResult r = RunParmg("plugins --check --timeout " + std::to_string(kTimeoutS) + " " + options);
    if (seconds) *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ::unsetenv("PARMG_PLUGIN_PATH");
    return r;
  }
  const TempDir tmp_{"plugins_check"};
  const fs::path dir_ = tmp_.path();
};

TEST_F(CliPluginsCheck, CrashingAndHangingPluginsAreNamedTheGoodOnesPass) {
  double seconds = 0.0;
  const CommandResult r = Check("--json", &seconds);
  EXPECT_EQ(r.exit_code, 1) << r.err;    // not a crash of parmg itself (139 or 3)
  EXPECT_LT(seconds, 10.0 * kTimeoutS);  // the hung child was killed after the timeout, not left to run
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["schema"], "parmg.plugins/1");
  EXPECT_EQ(j["check"]["timeout_s"], kTimeoutS);
  std::map<std::string, nlohmann::json> by_path;
  for (const auto& p : j["plugins"]) by_path[p["path"].get<std::string>()] = p;
  const auto in_dir = [&](const std::string& model) {
    return by_path.at((dir_ / ("libparmg_" + model + ".so")).string());
  };
  ASSERT_EQ(by_path.size(), 9U) << r.out;  // the six above and the three in-tree ones next to the executable

  const auto good = in_dir("radar_ism");
  EXPECT_EQ(good["name"], "radar_ism");
  EXPECT_EQ(good["check"]["status"], "passed") << good;
  EXPECT_TRUE(good["check"]["findings"].empty());
  EXPECT_GT(good["check"]["scans"].get<int>(), 200);
  for (const auto& [path, p] : by_path) {
    if (p["origin"] == "next to the executable") {
      EXPECT_EQ(p["check"]["status"], "passed") << path;
    }
  }

  const auto segv = in_dir("segfault_evidence");
  EXPECT_EQ(segv["name"], "segfault_evidence");
  EXPECT_EQ(segv["check"]["status"], "crashed") << segv;
  EXPECT_EQ(segv["check"]["stage"], "contract");
#ifndef __SANITIZE_ADDRESS__  // AddressSanitizer turns the signal into its report and exit code 1
  EXPECT_EQ(segv["check"]["signal"], "SIGSEGV") << segv;
#endif

  const auto hang = in_dir("hang_evidence");
  EXPECT_EQ(hang["name"], "hang_evidence");
  EXPECT_EQ(hang["check"]["status"], "hung") << hang;
  EXPECT_EQ(hang["check"]["stage"], "contract");
  EXPECT_EQ(hang["check"]["killed_after_s"], kTimeoutS);

  const auto nan = in_dir("nan_evidence");
  EXPECT_EQ(nan["check"]["status"], "failed") << nan;
  ASSERT_FALSE(nan["check"]["findings"].empty());
  EXPECT_EQ(nan["check"]["findings"][0].get<std::string>().rfind("finite: ", 0), 0U) << nan;

  // Crashing while it is loaded, before it has a name: named by its file.
  const auto on_load = in_dir("crash_on_load");
  EXPECT_TRUE(on_load["name"].is_null());
  EXPECT_EQ(on_load["check"]["status"], "crashed") << on_load;
  EXPECT_EQ(on_load["check"]["stage"], "load");

  const auto abi = in_dir("bad_abi");
  EXPECT_EQ(abi["check"]["status"], "failed");
  EXPECT_EQ(abi["check"]["stage"], "load");
  EXPECT_NE(abi["error"].get<std::string>().find("plugin ABI version 999"), std::string::npos) << abi;

  EXPECT_EQ(j["check"]["passed"], 4);  // radar_ism twice (on the path, in tree), umrr_ism, power_row
  EXPECT_EQ(j["check"]["failed"], 5);
}

TEST_F(CliPluginsCheck, TheTextNamesEveryFailure) {
  const CommandResult r = Check("");
  EXPECT_EQ(r.exit_code, 1) << r.err;
#ifndef __SANITIZE_ADDRESS__
  EXPECT_NE(r.out.find("CRASHED: SIGSEGV (Segmentation fault) in the contract kit"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("CRASHED: SIGSEGV (Segmentation fault) while loading the library"), std::string::npos) << r.out;
#endif
  EXPECT_NE(r.out.find("HUNG: killed after " + std::to_string(kTimeoutS) + " s in the contract kit"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("contract check: 4 passed, 5 failed"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("parmg: error: 5 of 9 plugin libraries failed the check: libparmg_bad_abi.so (failed), "
                       "libparmg_crash_on_load.so (crashed), hang_evidence (hung), nan_evidence (failed), "
                       "segfault_evidence (crashed)"),
            std::string::npos)
      << r.err;
}

TEST_F(CliPluginsCheck, AllGoodIsExitZero) {
  for (const auto& e : fs::directory_iterator(dir_))
    if (e.path().filename() != "libparmg_radar_ism.so") fs::remove(e.path());
  const CommandResult r = Check("--json");
  EXPECT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["check"]["failed"], 0);
  // The copy on the path comes first; the one next to the executable is shadowed by it.
  for (const auto& p : j["plugins"]) {
    EXPECT_EQ(p["check"]["status"], "passed") << p;
    if (p["origin"] == "next to the executable" && p["name"] == "radar_ism") {
      EXPECT_EQ(p["shadowed_by"], (dir_ / "libparmg_radar_ism.so").string());
    }
  }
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
