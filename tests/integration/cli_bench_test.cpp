// SPDX-License-Identifier: BSD-3-Clause
// `parmg bench` as a user runs it: a small run, the JSON document, bad options.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "files.hpp"
#include "temp_dir.hpp"

namespace parmg::test {
namespace {

namespace fs = std::filesystem;

TEST(CliBench, JsonDocumentOfASmallRunWithPeers) {
  const CommandResult r = RunParmg("bench --json --resolution 1.0 --frames 6");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["schema"], "parmg.bench/1");
  EXPECT_EQ(j["load"]["frames"], 6);
  EXPECT_EQ(j["load"]["radars"], 5);
  ASSERT_EQ(j["results"].size(), 1U);
  const nlohmann::json& res = j["results"][0];
  EXPECT_EQ(res["cells_per_side"], 101);
  EXPECT_DOUBLE_EQ(res["resolution_m"].get<double>(), 1.0);
  for (const char* key : {"integrate_ms", "ego_view_ms", "octomap_ms", "mrpt_ms"}) {
    EXPECT_GT(res[key]["median"].get<double>(), 0.0) << key;
    EXPECT_LE(res[key]["median"].get<double>(), res[key]["p90"].get<double>()) << key;
    EXPECT_LE(res[key]["p90"].get<double>(), res[key]["max"].get<double>()) << key;
  }
  EXPECT_GT(res["cells_touched_per_frame"]["median"].get<double>(), 1000.0);
  EXPECT_GT(res["peak_rss_mb"].get<double>(), 1.0);
  EXPECT_GT(res["octomap_over_parmg"].get<double>(), 0.0);
  // The mapped view knows something: the synthetic street is seen.
  EXPECT_GT(res["final_view"]["empty_fraction"].get<double>(), 0.05);
  EXPECT_GT(res["final_view"]["occupied_fraction"].get<double>(), 0.0);
}

TEST(CliBench, TextTableAndBadOptions) {
  CommandResult r = RunParmg("bench --resolution 1.0 --frames 3 --no-peers");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("integrate"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("   101 "), std::string::npos) << r.out;
  r = RunParmg("bench --frames 0");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--frames: must be at least 1"), std::string::npos) << r.err;
  for (const char* bad : {"-1", "0", "nan"}) {  // 0 is not "the default sweep"
    r = RunParmg(std::string("bench --frames 1 --no-peers --resolution ") + bad);
    EXPECT_EQ(r.exit_code, 1) << bad;
    EXPECT_NE(r.err.find("--resolution: must be a positive number"), std::string::npos) << bad << ": " << r.err;
    EXPECT_EQ(r.out, "") << bad;
  }
  r = RunParmg("bench --config /nonexistent.yaml --frames 1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/nonexistent.yaml: no such config file"), std::string::npos) << r.err;
}

TEST(CliBench, QualityComparesTheThreeConfigurationsOverScenes) {
  const CommandResult r = RunParmg("bench --quality --seeds 301-302 --duration 3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["schema"], "parmg.bench-quality/1");
  EXPECT_EQ(j["seeds"], nlohmann::json({301, 302}));
  ASSERT_EQ(j["configs"].size(), 3U);
  EXPECT_EQ(j["configs"][0]["name"], "thesis");
  EXPECT_EQ(j["configs"][1]["name"], "line_of_sight");
  EXPECT_EQ(j["configs"][2]["name"], "nuscenes");
  for (const auto& c : j["configs"]) {
    for (const char* key : {"occupied_precision", "occupied_recall", "occupied_f1", "free_precision", "free_recall",
                            "leaked_free", "coverage", "iou_occupied", "iou_free", "miou", "roc_auc"}) {
      const auto& s = c["scores"][key];
      ASSERT_EQ(s["per_scene"].size(), 2U) << key;
      EXPECT_EQ(s["scenes"], 2) << key;
      const double a = s["per_scene"][0].get<double>(), b = s["per_scene"][1].get<double>();
      EXPECT_NEAR(s["mean"].get<double>(), (a + b) / 2, 1e-12) << key;
      EXPECT_NEAR(s["sd"].get<double>(), std::abs(a - b) / std::sqrt(2.0), 1e-12) << key;  // n - 1 = 1
      EXPECT_GE(a, 0.0) << key;
      EXPECT_LE(a, 1.0) << key;
    }
  }
  // The text table names every configuration and score.
  const CommandResult text = RunParmg("bench --quality --seeds 303 --duration 2 --config thesis --config nuscenes");
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("roc_auc"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("thesis"), std::string::npos) << text.out;
}

TEST(CliBench, QualityBadInputIsOneLineAndNothingElse) {
  for (const auto& [args, needle] : std::vector<std::pair<std::string, std::string>>{
           {"--seeds 8-1", "--seeds 8-1: the range 8-1 runs backwards"},
           {"--seeds a-b", "--seeds a-b: expected whole numbers"},
           {"--seeds 1,,2", "--seeds 1,,2: expected whole numbers"},
           {"--seeds 1-3,2", "--seeds 1-3,2: seed 2 appears twice"},
           {"--config no_such_preset", "--config no_such_preset: no such config file"},
           {"--duration 0", "--duration 0: must lie in [1, 3600] s"}}) {
    const CommandResult r = RunParmg("bench --quality " + args);
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
    EXPECT_EQ(r.out, "") << args;
  }
  const CommandResult two = RunParmg("bench --config thesis --config nuscenes --frames 1");
  EXPECT_EQ(two.exit_code, 1);
  EXPECT_NE(two.err.find("one config for the timing bench"), std::string::npos) << two.err;
}

// bench --quality on a real input reports, per scene, the scores `parmg map --reference` writes in
// that scene's summary.json (issue 23: the same scores from every command), for each reference a
// root can have: the simulator's ground truth and the LiDAR on a simulated root whose scene-0002's
// LiDAR is taken away (listed as not scored, and left out of the mean), a spinning radar's own scans.
TEST(CliBench, QualityOnARealInputReportsWhatParmgMapScores) {
  const TempDir tmp("bench_quality_root");
  const fs::path root = tmp.path() / "root";
  ASSERT_EQ(RunParmg("simulate --out " + ShellQuote(root.string()) + " --scenes 2 --duration 3 --seed 41").exit_code,
            0);
  // scene-0002 loses its LiDAR files (the tables still list them): mapped by map, not scored.
  std::size_t removed = 0;
  for (const char* folder : {"samples/LIDAR_TOP", "sweeps/LIDAR_TOP"}) {
    for (const auto& e : fs::directory_iterator(root / folder)) {
      if (e.path().filename().string().find("-0002__") == std::string::npos) continue;
      fs::remove(e.path());
      ++removed;
    }
  }
  ASSERT_GT(removed, 0U) << "the simulator names LiDAR files after their scene's log (parmgsim-seed41-0002__)";
  const std::string root_q = ShellQuote(root.string());
  for (const char* reference : {"truth", "lidar"}) {
    SCOPED_TRACE(reference);
    const CommandResult q = RunParmg("bench --quality --dataroot " + root_q + " --reference " + reference +
                                     " --config nuscenes --config thesis --resolution 0.5 --json");
    ASSERT_EQ(q.exit_code, 0) << q.err;
    const nlohmann::json j = nlohmann::json::parse(q.out);
    EXPECT_EQ(j["reference"], std::string(reference) == "truth" ? "ground_truth" : "lidar");
    EXPECT_EQ(j["input"], root.string());
    EXPECT_FALSE(j.contains("seeds"));
    ASSERT_EQ(j["scenes"].size(), 2U);
    EXPECT_EQ(j["scenes"][0]["scene"], "scene-0001");
    EXPECT_TRUE(j["scenes"][0]["not_scored"].is_null());
    const bool lidar = std::string(reference) == "lidar";
    EXPECT_EQ(j["scenes"][1]["not_scored"].is_null(), !lidar) << j["scenes"][1];
    for (std::size_t c = 0; c < 2; ++c) {
      const std::string config = j["configs"][c]["name"];
      const fs::path out = tmp.path() / (config + "-" + reference);
      const CommandResult m = RunParmg("map " + root_q + " --out " + ShellQuote(out.string()) + " --config " + config +
                                       " --set grid.resolution_m=0.5 --reference " + reference);
      ASSERT_EQ(m.exit_code, 0) << m.err;
      const nlohmann::json a = nlohmann::json::parse(Slurp(out / "scene-0001" / "summary.json"))["accuracy"];
      for (const auto& [score, value] : j["configs"][c]["scores"].items()) {
        const nlohmann::json& per_scene = value["per_scene"];
        ASSERT_TRUE(a["mean_over_frames"].contains(score)) << score;
        if (a["mean_over_frames"][score].is_null()) {
          EXPECT_TRUE(per_scene[0].is_null()) << config << " " << score;
        } else {
          EXPECT_NEAR(per_scene[0].get<double>(), a["mean_over_frames"][score].get<double>(), 5e-7)
              << config << " " << score;  // summary.json holds six digits
        }
        EXPECT_EQ(per_scene[1].is_null(), lidar) << config << " " << score;
        EXPECT_EQ(value["scenes"], lidar ? 1 : 2) << config << " " << score;
      }
    }
  }
}

// Each configuration reads the folder with its own detection: navtech's k strongest bins and
// navtech_power's every bin, each scored as its own `parmg map` run scores it.
TEST(CliBench, QualityOnASpinningRadarScoresAgainstItsScans) {
  const fs::path oxford = fs::path(PARMG_FIXTURES_DIR) / "oxford_polar_mini";
  const TempDir tmp("bench_quality_radar");
  const CommandResult q = RunParmg("bench --quality --dataroot " + ShellQuote(oxford.string()) +
                                   " --reference radar --config navtech --config navtech_power --json");
  ASSERT_EQ(q.exit_code, 0) << q.err;
  const nlohmann::json j = nlohmann::json::parse(q.out);
  EXPECT_EQ(j["reference"], "radar_scan");
  ASSERT_EQ(j["configs"].size(), 2U);
  for (std::size_t c = 0; c < 2; ++c) {
    const std::string config = j["configs"][c]["name"];
    const fs::path out = tmp.path() / config;
    const CommandResult m =
        RunParmg("map " + ShellQuote(oxford.string()) + " --config " + config +
                 " --reference radar --set grid.resolution_m=0.25 --out " + ShellQuote(out.string()));
    ASSERT_EQ(m.exit_code, 0) << m.err;
    const nlohmann::json a =
        nlohmann::json::parse(Slurp(out / "oxford_polar_mini" / "summary.json"))["accuracy"]["mean_over_frames"];
    for (const char* score : {"roc_auc", "free_recall", "occupied_precision"}) {
      EXPECT_NEAR(j["configs"][c]["scores"][score]["per_scene"][0].get<double>(), a[score].get<double>(), 5e-7)
          << config << " " << score;
    }
  }
  // The two read the folder differently, so they score differently.
  EXPECT_NE(j["configs"][0]["scores"]["free_recall"]["mean"], j["configs"][1]["scores"]["free_recall"]["mean"]);
}

TEST(CliBench, QualityOnARealInputBadInputIsOneLine) {
  const std::string mini = ShellQuote((fs::path(PARMG_FIXTURES_DIR) / "nuscenes_mini").string());
  const std::string street = ShellQuote((fs::path(PARMG_FIXTURES_DIR) / "sequence_street").string());
  for (const auto& [args, needle] : std::vector<std::pair<std::string, std::string>>{
           {"--dataroot " + mini + " --reference lidar", "no scene has a reference to score against"},
           {"--dataroot " + mini + " --seeds 1-2", "--seeds: simulated scenes only, not with --dataroot"},
           {"--dataroot " + mini + " --duration 5", "--duration: simulated scenes only"},
           {"--scene scene-0001", "--scene: only with --dataroot"},
           {"--reference radar", "--reference radar: needs --dataroot"},
           {"--dataroot " + street + " --reference radar", "--reference radar needs a spinning-radar folder"},
           {"--dataroot /nonexistent", "/nonexistent: no such file or folder"}}) {
    const CommandResult r = RunParmg("bench --quality " + args);
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(r.out, "") << args;
  }
}

// The end-to-end bench on two tiny scenes with two jobs: what it reports adds up, the runs
// without and with the ground truth differ where they must, and its scratch folder goes.
TEST(CliBench, PipelineMapsTheSimulatedScenesAndAccountsForTheirTime) {
  const TempDir tmp("bench_pipeline");
  const std::string env = "export TMPDIR=" + ShellQuote(tmp.path().string()) + "; ";
  const CommandResult r =
      RunParmgAfter(env, "bench --pipeline --duration 2 --scenes 2 --jobs 2 --resolution 0.5 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["schema"], "parmg.bench-pipeline/1");
  EXPECT_EQ(j["jobs"], 2);
  EXPECT_EQ(j["view_cells"], 201);  // 100 m at 0.5 m
  // Two scenes of 2 s of five 13 Hz radars.
  const auto scans = j["scene"]["scans"].get<double>();
  EXPECT_GE(scans, 2 * 5 * 26);
  EXPECT_LE(scans, 2 * 5 * 27);
  for (const char* run : {"map", "map_scored"}) {
    const nlohmann::json& m = j[run];
    EXPECT_EQ(m["scans"].get<double>(), scans) << run;
    double stages = 0.0;
    for (const auto& [stage, seconds] : m["stages_s"].items()) {
      EXPECT_GE(seconds.get<double>(), 0.0) << run << " " << stage;
      EXPECT_NEAR(m["stages_ms_per_scan"][stage].get<double>(), seconds.get<double>() * 1e3 / scans, 1e-9);
      stages += seconds.get<double>();
    }
    // The stages are the scenes' whole time, give or take the clock reads after the last one.
    EXPECT_NEAR(stages, m["scenes_s"].get<double>(), 0.01) << run;
    EXPECT_NEAR(m["scans_per_s"].get<double>(), scans / m["wall_s"].get<double>(), 1e-6) << run;
    EXPECT_GE(m["peak_rss_mb"].get<double>(), j["process_baseline_rss_mb"].get<double>()) << run;
    EXPECT_GT(m["stages_s"]["integrate"].get<double>(), 0.0) << run;
    EXPECT_GT(m["stages_s"]["metrics"].get<double>(), 0.0) << run;
    EXPECT_GT(m["stages_s"]["outputs"].get<double>(), 0.0) << run;
  }
  // Without the ground truth nothing is ray-cast or scored; with it, both.
  EXPECT_EQ(j["map"]["stages_s"]["truth"].get<double>(), 0.0);
  EXPECT_EQ(j["map"]["stages_s"]["scoring"].get<double>(), 0.0);
  EXPECT_GT(j["map_scored"]["stages_s"]["truth"].get<double>(), 0.0);
  EXPECT_GT(j["map_scored"]["stages_s"]["scoring"].get<double>(), 0.0);
  EXPECT_NEAR(j["engine"]["scans_per_s"].get<double>(), scans / j["engine"]["integrate_s"].get<double>(), 1e-6);
  for (const char* peer : {"octomap", "mrpt"}) {
    EXPECT_GT(j[peer]["insert_s"].get<double>(), 0.0) << peer;
    EXPECT_GT(j[peer]["known_cells"].get<double>(), 0.0) << peer;
  }
  EXPECT_TRUE(std::filesystem::is_empty(tmp.path())) << "the bench left its scratch folder";
}

TEST(CliBench, PipelineBadOptionsAreOneLineAndWriteNothing) {
  const TempDir tmp("bench_pipeline_bad");
  const std::string env = "export TMPDIR=" + ShellQuote(tmp.path().string()) + "; ";
  for (const auto& [args, needle] : std::vector<std::pair<std::string, std::string>>{
           {"--duration 0", "--duration: must lie in [1, 600] s for --pipeline"},
           {"--scenes 0", "--scenes: 1 to 100 for --pipeline"},
           {"--resolution -1", "--resolution: must be a positive number"},
           {"--quality", "--quality, --pipeline and --lidar: one bench at a time"},
           {"--set grid.no_such_key=1", "grid.no_such_key"},
           {"--config no_such_preset", "--config no_such_preset: no such config file"}}) {
    const CommandResult r = RunParmgAfter(env, "bench --pipeline " + args);
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
    EXPECT_EQ(r.out, "") << args;
  }
  EXPECT_TRUE(std::filesystem::is_empty(tmp.path()));
}

// The LiDAR bench: fusion by stage on a short simulated scene, as JSON.
TEST(CliBench, LidarPrintsSweepsPerSecondByStage) {
  const TempDir tmp("bench_lidar");
  const std::string env = "export TMPDIR=" + ShellQuote(tmp.path().string()) + "; ";
  const CommandResult r = RunParmgAfter(env, "bench --lidar --duration 2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["schema"], "parmg.bench-lidar/1");
  EXPECT_EQ(doc["scene"]["lidar_sweeps"], 40);  // 2 s at 20 Hz
  EXPECT_GT(doc["scene"]["lidar_points_mean"].get<double>(), 10000.0);
  EXPECT_GT(doc["fusion"]["sweeps_per_s"].get<double>(), 0.0);
  double stages = 0.0;
  for (const auto& [name, ms] : doc["fusion"]["stages_ms_per_sweep"].items()) stages += ms.get<double>();
  // The stages add up to the scene's time a sweep.
  EXPECT_NEAR(stages, 1e3 / doc["fusion"]["scene_sweeps_per_s"].get<double>(), 1e-3);
  EXPECT_EQ(doc["fog"]["frames"], 40);
  EXPECT_GT(doc["fog"]["frames_per_s"].get<double>(), 0.0);
  EXPECT_LE(doc["fog"]["stages_ms_per_frame"]["fog"].get<double>(), doc["fog"]["total_ms_per_frame"].get<double>());
  EXPECT_TRUE(std::filesystem::is_empty(tmp.path())) << "the bench left its scratch folder";
  for (const auto& [args, needle] : std::vector<std::pair<std::string, std::string>>{
           {"--duration 0", "--duration: must lie in [1, 600] s for --lidar"},
           {"--resolution -1", "--resolution -1: must be a positive number"},
           {"--pipeline", "one bench at a time"}}) {
    const CommandResult bad = RunParmgAfter(env, "bench --lidar " + args);
    EXPECT_EQ(bad.exit_code, 1) << args;
    EXPECT_NE(bad.err.find(needle), std::string::npos) << args << ": " << bad.err;
    EXPECT_EQ(bad.out, "") << args;
  }
}

}  // namespace
}  // namespace parmg::test
