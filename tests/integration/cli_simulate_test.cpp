// SPDX-License-Identifier: BSD-3-Clause
// `parmg simulate`, `parmg map` scored against the simulator's ground truth, and `parmg demo`.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "files.hpp"
#include "temp_dir.hpp"

namespace parmg::test {
namespace {

namespace fs = std::filesystem;

class CliSimulate : public ::testing::Test {
 protected:
  std::string Q(const fs::path& p) const { return ShellQuote(p.string()); }
  const TempDir tmp_{"cli_sim"};
  const fs::path dir_ = tmp_.path();
};

TEST_F(CliSimulate, WritesADatasetAndRefusesToOverwriteIt) {
  const CommandResult r = RunParmg("simulate --out " + Q(dir_ / "d") + " --duration 2 --scenes 2 --no-lidar");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote 2 scene(s)"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("scene-0002: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("kept per fused frame"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_regular_file(dir_ / "d" / "v1.0-mini" / "scene.json"));
  EXPECT_TRUE(fs::is_regular_file(dir_ / "d" / "parmg_ground_truth" / "scene-0002" / "static.pgm"));
  EXPECT_TRUE(fs::is_empty(dir_ / "d" / "samples" / "RADAR_FRONT") == false);
  EXPECT_FALSE(fs::exists(dir_ / "d" / "samples" / "LIDAR_TOP"));

  const CommandResult again = RunParmg("simulate --out " + Q(dir_ / "d") + " --duration 2");
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.err.find("scene.json"), std::string::npos) << again.err;
  EXPECT_NE(again.err.find("--force"), std::string::npos) << again.err;
  EXPECT_EQ(RunParmg("simulate --out " + Q(dir_ / "d") + " --duration 2 --no-lidar --force").exit_code, 0);
}

TEST_F(CliSimulate, BadOptionsAreOneLineErrors) {
  for (const auto& [args, needle] : std::vector<std::pair<std::string, std::string>>{
           {"--duration -1", "--duration -1"},
           {"--duration nan", "--duration nan"},
           {"--duration 0.04", "--duration 0.04: must be a number of seconds in [1, 3600]"},
           {"--scenes 0", "--scenes 0"},
           {"--scenes 5000", "--scenes 5000"}}) {
    const CommandResult r = RunParmg("simulate --out " + Q(dir_ / "x") + " " + args);
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
  }
  std::ofstream(dir_ / "file") << "x";
  const CommandResult file = RunParmg("simulate --out " + Q(dir_ / "file") + " --duration 1");
  EXPECT_EQ(file.exit_code, 1);
  EXPECT_NE(file.err.find("not a folder"), std::string::npos) << file.err;
  std::ofstream(dir_ / "foo.yaml") << "sensors:\n  - {name: FOO, translation: [1, 0, 0.5], yaw_deg: 0}\n";
  const CommandResult foo = RunParmg("simulate --out " + Q(dir_ / "z") + " --config " + Q(dir_ / "foo.yaml"));
  EXPECT_EQ(foo.exit_code, 1);
  EXPECT_NE(foo.err.find("sensor 'FOO': a simulated radar needs a nuScenes channel name"), std::string::npos)
      << foo.err;
  EXPECT_FALSE(fs::exists(dir_ / "z" / "v1.0-mini" / "scene.json"));
  const CommandResult config = RunParmg("simulate --out " + Q(dir_ / "y") + " --config " + Q(dir_ / "none.yaml"));
  EXPECT_EQ(config.exit_code, 1);
  EXPECT_NE(config.err.find("none.yaml"), std::string::npos) << config.err;
}

TEST_F(CliSimulate, MapScoresEveryKeyFrameAgainstTheGroundTruth) {
  // Seed 201: neither among the seeds the default was tuned on (1-8) nor those it is reported on.
  ASSERT_EQ(RunParmg("simulate --out " + Q(dir_ / "d") + " --duration 12 --no-lidar --seed 201").exit_code, 0);
  auto map = [&](const std::string& name, const std::string& extra) {
    const CommandResult r = RunParmg("map " + Q(dir_ / "d") + " --out " + Q(dir_ / name) + " " + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    std::ifstream in(dir_ / name / "scene-0001" / "summary.json");
    return nlohmann::json::parse(in);
  };
  const auto def = map("default", "");
  const auto thesis = map("thesis", "--config thesis");
  ASSERT_TRUE(def["accuracy"].is_object());
  EXPECT_EQ(def["accuracy"]["frames_scored"], 24);  // 2 Hz key frames over 12 s
  const char* scores[] = {
      "occupied_precision", "occupied_recall", "occupied_f1", "free_precision", "free_recall", "leaked_free",
      "coverage",           "iou_occupied",    "iou_free",    "miou",           "roc_auc"};
  for (const auto* s : {&def, &thesis}) {
    const auto& f = (*s)["accuracy"]["final"];
    for (const char* key : scores) {
      ASSERT_TRUE(f[key].is_number()) << key;
      EXPECT_GE(f[key].get<double>(), 0.0) << key;
      EXPECT_LE(f[key].get<double>(), 1.0) << key;
    }
    EXPECT_GT(f["visible_surface"].get<int>(), 100);  // a street has facades and cars in view
    EXPECT_GT(f["visible_free"].get<int>(), f["visible_surface"].get<int>());
  }
  // What docs/radar-ism.md reports over 8 held-out scenes (AUC +0.27, F1 +0.39, free precision
  // +0.015, each many standard deviations of a scene): the default beats the thesis's model on all three.
  for (const char* key : {"roc_auc", "occupied_f1", "free_precision"}) {
    EXPECT_GT(def["accuracy"]["mean_over_frames"][key].get<double>(),
              thesis["accuracy"]["mean_over_frames"][key].get<double>())
        << key;
  }
  // metrics.csv: every score on the emitted rows, empty elsewhere.
  std::ifstream csv(dir_ / "default" / "scene-0001" / "metrics.csv");
  std::string line;
  std::getline(csv, line);
  std::string header = ",emitted";
  for (const char* key : scores) header += std::string(",gt_") + key;
  EXPECT_NE(line.find(header + ",update_ms"), std::string::npos) << line;
  int emitted = 0, blank = 0;
  while (std::getline(csv, line)) {
    if (line.find(",0,,,,,,,,,,,") != std::string::npos) {
      ++blank;
    } else {
      ++emitted;
    }
  }
  EXPECT_EQ(emitted, 24);
  EXPECT_GT(blank, 300);
  EXPECT_TRUE(fs::exists(dir_ / "default" / "scene-0001" / "final_visible_truth.png"));
}

// --reference lidar: each scene scored against its own LIDAR_TOP sweeps (docs/map-outputs.md). A
// sweep that cannot be read fails its scene only, naming the file; a root without LiDAR is mapped
// and not scored, and summary.json says why; a sequence directory has no LIDAR_TOP to use.
TEST_F(CliSimulate, MapScoresAgainstTheScenesOwnLidar) {
  ASSERT_EQ(RunParmg("simulate --out " + Q(dir_ / "d") + " --duration 3 --scenes 2 --seed 202").exit_code, 0);
  const fs::path broken =
      dir_ / "d" / "sweeps" / "LIDAR_TOP" / "parmgsim-seed202-0002__LIDAR_TOP__1700001000000000.pcd.bin";
  ASSERT_TRUE(fs::is_regular_file(broken));
  std::ofstream(broken, std::ios::binary | std::ios::trunc) << "seven b";  // not a multiple of 20 bytes
  const CommandResult r = RunParmg("map " + Q(dir_ / "d") + " --out " + Q(dir_ / "m") + " --reference lidar");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(broken.filename().string()), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "m" / "scene-0002" / "summary.json"));
  std::ifstream in(dir_ / "m" / "scene-0001" / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  EXPECT_EQ(s["accuracy"]["reference"], "lidar");
  EXPECT_EQ(s["accuracy"]["lidar_sweeps"], 60);  // 20 Hz over the 3 s
  EXPECT_EQ(s["accuracy"]["frames_scored"], 6);
  for (const char* key : {"occupied_precision", "occupied_recall", "free_precision", "free_recall", "roc_auc"}) {
    const double v = s["accuracy"]["mean_over_frames"][key].get<double>();
    EXPECT_GT(v, 0.0) << key;
    EXPECT_LE(v, 1.0) << key;
  }
  EXPECT_GT(s["accuracy"]["final"]["visible_surface"].get<int>(), 100);

  ASSERT_EQ(RunParmg("simulate --out " + Q(dir_ / "n") + " --duration 2 --no-lidar --seed 202").exit_code, 0);
  const CommandResult none = RunParmg("map " + Q(dir_ / "n") + " --out " + Q(dir_ / "nm") + " --reference lidar");
  EXPECT_EQ(none.exit_code, 0) << none.err;
  EXPECT_NE(none.err.find("scene-0001: the scene has no LIDAR_TOP sweep: mapped, not scored"), std::string::npos)
      << none.err;
  std::ifstream in2(dir_ / "nm" / "scene-0001" / "summary.json");
  const nlohmann::json n = nlohmann::json::parse(in2);
  EXPECT_EQ(n["accuracy"]["not_scored"], "the scene has no LIDAR_TOP sweep: mapped, not scored");

  // The tables list LiDAR sweeps whose files are gone: mapped, not scored.
  fs::remove_all(dir_ / "d" / "samples" / "LIDAR_TOP");
  fs::remove_all(dir_ / "d" / "sweeps" / "LIDAR_TOP");
  const CommandResult gone =
      RunParmg("map " + Q(dir_ / "d") + " --scene scene-0001 --out " + Q(dir_ / "gm") + " --reference lidar");
  EXPECT_EQ(gone.exit_code, 0) << gone.err;
  EXPECT_NE(gone.err.find("none of the scene's 60 LIDAR_TOP sweep files is on disk"), std::string::npos) << gone.err;

  const CommandResult seq = RunParmg("map " + Q(fs::path(PARMG_FIXTURES_DIR) / "sequence_street") + " --out " +
                                     Q(dir_ / "sq") + " --reference lidar");
  EXPECT_EQ(seq.exit_code, 1);
  EXPECT_NE(seq.err.find("--reference lidar needs a nuScenes dataroot"), std::string::npos) << seq.err;
}

// parmg calibrate fits the model to the root's own LiDAR and writes a config that extends the base;
// a root without LiDAR, or a fit that does not converge, exits 1 and writes nothing.
TEST_F(CliSimulate, CalibrateFitsTheModelToTheLidarAndWritesNothingOnFailure) {
  ASSERT_EQ(RunParmg("simulate --out " + Q(dir_ / "d") + " --duration 3 --scenes 2 --seed 203").exit_code, 0);
  const fs::path model = dir_ / "fitted.yaml";
  const CommandResult r = RunParmg("calibrate " + Q(dir_ / "d") + " --out " + Q(model) +
                                   " --param detection_probability:0.1:0.6 --max-evaluations 40");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("reported scenes (1)"), std::string::npos) << r.out;
  const std::string text = Slurp(model);
  EXPECT_NE(text.find("extends: "), std::string::npos) << text;
  EXPECT_NE(text.find("# fitted on: scene-0001"), std::string::npos) << text;
  const auto at = text.find("detection_probability: ");
  ASSERT_NE(at, std::string::npos) << text;
  const double pd = std::stod(text.substr(at + 23));
  EXPECT_GT(pd, 0.1);
  EXPECT_LT(pd, 0.6);
  // The fitted model is a config parmg map takes.
  const CommandResult map = RunParmg("map " + Q(dir_ / "d") + " --scene scene-0002 --out " + Q(dir_ / "m") +
                                     " --config " + Q(model) + " --reference lidar");
  EXPECT_EQ(map.exit_code, 0) << map.err;

  const CommandResult stuck =
      RunParmg("calibrate " + Q(dir_ / "d") + " --out " + Q(dir_ / "stuck.yaml") + " --max-evaluations 3");
  EXPECT_EQ(stuck.exit_code, 1);
  EXPECT_NE(stuck.err.find("did not converge within 3 evaluations"), std::string::npos) << stuck.err;
  EXPECT_FALSE(fs::exists(dir_ / "stuck.yaml"));

  ASSERT_EQ(RunParmg("simulate --out " + Q(dir_ / "n") + " --duration 2 --no-lidar --seed 203").exit_code, 0);
  const CommandResult none = RunParmg("calibrate " + Q(dir_ / "n") + " --out " + Q(dir_ / "none.yaml"));
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.err.find("no scene has LIDAR_TOP sweeps"), std::string::npos) << none.err;
  EXPECT_FALSE(fs::exists(dir_ / "none.yaml"));
}

TEST_F(CliSimulate, GroundTruthThatMissesTheSceneOrAnUnscorableSceneIsAnError) {
  ASSERT_EQ(RunParmg("simulate --out " + Q(dir_ / "d") + " --duration 2 --no-lidar").exit_code, 0);
  const fs::path gt = dir_ / "d" / "parmg_ground_truth" / "scene-0001";
  // The raster moved 10 km away: it does not cover where the radars look.
  const std::string yaml = Slurp(gt / "static.yaml");
  const std::size_t origin = yaml.find("origin: [");
  ASSERT_NE(origin, std::string::npos);
  std::ofstream(gt / "static.yaml") << yaml.substr(0, origin) << "origin: [10000.0, 10000.0, 0.0]\n"
                                    << yaml.substr(yaml.find('\n', origin) + 1);
  CommandResult r = RunParmg("map " + Q(dir_ / "d") + " --out " + Q(dir_ / "far"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("static.yaml: the ground truth covers"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("does not cover the scene"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "far" / "scene-0001" / "summary.json"));
  EXPECT_FALSE(fs::exists(dir_ / "far" / "scene-0001" / "metrics.csv"));
  std::ofstream(gt / "static.yaml") << yaml;
  // No key frame at all: nothing to score.
  const fs::path table = dir_ / "d" / "v1.0-mini" / "sample_data.json";
  nlohmann::json sd;
  {
    std::ifstream in(table);
    sd = nlohmann::json::parse(in);
  }
  for (auto& record : sd) record["is_key_frame"] = false;
  std::ofstream(table) << sd.dump();
  r = RunParmg("map " + Q(dir_ / "d") + " --out " + Q(dir_ / "nokey"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("scene-0001: no frame to score against"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "nokey" / "scene-0001" / "summary.json"));
}

TEST_F(CliSimulate, DemoWritesMapsAnimationMetricsAndExports) {
  const CommandResult r = RunParmg("demo --out " + Q(dir_ / "demo") + " --duration 4 --no-lidar");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* row :
       {"points per fused frame, kept (all ranges)", "sparsity (share of unknown cells)", "entropy [bit per cell]",
        "occupied precision (within 1 cell)", "ROC AUC (unknown at 0.5)", "mIoU", "ms per fused five-radar frame"}) {
    EXPECT_NE(r.out.find(row), std::string::npos) << row << "\n" << r.out;
  }
  const fs::path d = dir_ / "demo";
  for (const char* f : {"metrics.csv", "summary.json", "final.png", "final.pcd", "final.bt", "final.ot",
                        "final.gridmap.gz", "demo.mp4", "line_of_sight/summary.json", "thesis/summary.json",
                        "compare.png", "final_visible_truth.png", "dataset/v1.0-mini/scene.json"}) {
    EXPECT_TRUE(fs::is_regular_file(d / f)) << f;
  }
  std::size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(d / "frames")) pngs += e.path().extension() == ".png";
  EXPECT_EQ(pngs, 8U);  // one per key frame: 2 Hz over 4 s
  const std::string mp4 = Slurp(d / "demo.mp4");
  ASSERT_GT(mp4.size(), 1000U);
  EXPECT_EQ(mp4.substr(4, 4), "ftyp");  // an ISO base media (MP4) file
  std::ifstream in(d / "summary.json");
  const auto summary = nlohmann::json::parse(in);
  EXPECT_DOUBLE_EQ(summary["grid"]["resolution_m"].get<double>(), 0.25);
  EXPECT_TRUE(summary["accuracy"].is_object());
  // A rerun replaces the demo's own dataset instead of refusing it.
  EXPECT_EQ(RunParmg("demo --out " + Q(d) + " --duration 2 --no-lidar --resolution 0.5").exit_code, 0);
  const CommandResult bad = RunParmg("demo --out " + Q(d) + " --resolution 0");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("--resolution 0"), std::string::npos) << bad.err;
}

// With LiDAR (the default): the scene fused as parmg fuse fuses it, a fused key frame and the same
// key frame's LiDAR under the thesis's four fog densities.
TEST_F(CliSimulate, DemoFusesTheRadarMapIntoTheLidarAndFogsAKeyFrame) {
  const CommandResult r = RunParmg("demo --out " + Q(dir_ / "demo") + " --duration 2 --resolution 0.5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("LiDAR (thesis 5.4): 40 LIDAR_TOP sweeps fused with the radar map"), std::string::npos) << r.out;
  const fs::path d = dir_ / "demo";
  for (const char* f : {"fused_frame.png", "foggy_frames.png", "fused/parmg_fusion/fusion.json",
                        "fused/parmg_fusion/scene-0001/alignment.csv", "fused/v1.0-mini/sample_data.json"}) {
    EXPECT_TRUE(fs::is_regular_file(d / f)) << f;
  }
  const auto fusion = nlohmann::json::parse(Slurp(d / "fused" / "parmg_fusion" / "fusion.json"));
  EXPECT_EQ(fusion["scenes"][0]["lidar_sweeps"], 40);
  // "a -> b / c / d / e points": fewer points survive denser fog.
  const std::size_t at = r.out.find("/m: ");
  ASSERT_NE(at, std::string::npos) << r.out;
  std::stringstream counts(r.out.substr(at + 4));
  long clear = 0, b1 = 0, b2 = 0, b3 = 0, b4 = 0;
  std::string arrow, slash;
  counts >> clear >> arrow >> b1 >> slash >> b2 >> slash >> b3 >> slash >> b4;
  EXPECT_GT(clear, 10000) << r.out;
  EXPECT_LT(b1, clear);
  EXPECT_LE(b4, b1) << r.out;
}

}  // namespace
}  // namespace parmg::test
