// SPDX-License-Identifier: BSD-3-Clause
// `parmg fuse`: a fused dataroot from a simulated one, the two sync rules, and bad input.
#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "files.hpp"
#include "temp_dir.hpp"

namespace parmg::test {
namespace {

namespace fs = std::filesystem;

ino_t Inode(const fs::path& p) {
  struct stat s {};
  return ::stat(p.c_str(), &s) == 0 ? s.st_ino : 0;
}

std::vector<fs::path> Files(const fs::path& root) {
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) files.push_back(e.path().lexically_relative(root));
  }
  std::sort(files.begin(), files.end());
  return files;
}

// One simulated root for every test of the suite (two 3 s scenes, 60 LiDAR sweeps each).
class CliFuse : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim_dir_ = new TempDir("cli_fuse_sim");
    const CommandResult r =
        RunParmg("simulate --out " + ShellQuote((sim_dir_->path() / "sim").string()) + " --scenes 2 --duration 3");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete sim_dir_;
    sim_dir_ = nullptr;
  }
  static fs::path Sim() { return sim_dir_->path() / "sim"; }
  std::string Q(const fs::path& p) const { return ShellQuote(p.string()); }
  static std::vector<fs::path> LidarFiles(const fs::path& root) {
    std::vector<fs::path> out;
    for (const fs::path& f : Files(root)) {
      if (f.string().find("LIDAR_TOP") != std::string::npos) out.push_back(f);
    }
    return out;
  }
  const TempDir tmp_{"cli_fuse"};
  const fs::path dir_ = tmp_.path();
  static TempDir* sim_dir_;
};
TempDir* CliFuse::sim_dir_ = nullptr;

std::vector<fs::path> FusionPictures(const fs::path& root) {
  std::vector<fs::path> pngs;
  for (const fs::path& f : Files(root / "parmg_fusion")) {
    if (f.extension() == ".png") pngs.push_back(f);
  }
  return pngs;
}

TEST_F(CliFuse, EveryLidarSweepGetsTheMapAndEverythingElseIsShared) {
  const CommandResult r = RunParmg("fuse " + Q(Sim()) + " --out " + Q(dir_ / "fused") + " --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("fused 2 of 2 scene(s), 120 LiDAR sweeps"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("scene scene-0002: 60 LiDAR sweeps fused"), std::string::npos) << r.err;
  // Every input file is there; LIDAR_TOP's are new files, the rest the input's own.
  std::vector<fs::path> out_files = Files(dir_ / "fused");
  const std::vector<fs::path> in_files = Files(Sim());
  for (const fs::path& f : in_files) {
    ASSERT_TRUE(std::binary_search(out_files.begin(), out_files.end(), f)) << f;
    const bool lidar = f.string().find("LIDAR_TOP") != std::string::npos;
    EXPECT_EQ(Inode(dir_ / "fused" / f) == Inode(Sim() / f), !lidar) << f;
  }
  // fusion.json, the two alignment.csv and each scene's middle key frame as a PNG.
  EXPECT_EQ(out_files.size(), in_files.size() + 5);
  ASSERT_EQ(FusionPictures(dir_ / "fused").size(), 2U);
  const std::vector<fs::path> lidar = LidarFiles(Sim());
  ASSERT_EQ(lidar.size(), 120U);
  std::size_t with_radar = 0;
  for (const fs::path& f : lidar) {
    const std::string before = Slurp(Sim() / f);
    const std::string after = Slurp(dir_ / "fused" / f);
    ASSERT_EQ(after.size() % 20, 0U) << f;
    ASSERT_GE(after.size(), before.size()) << f;
    EXPECT_EQ(after.compare(0, before.size(), before), 0) << f << ": the LiDAR's points come first, unchanged";
    with_radar += after.size() > before.size() ? 1 : 0;
  }
  EXPECT_GE(with_radar, 118U);  // all but the sweeps before the first radar scan
  const nlohmann::json fusion = nlohmann::json::parse(Slurp(dir_ / "fused" / "parmg_fusion" / "fusion.json"));
  EXPECT_EQ(fusion["schema"], "parmg.fusion/1");
  EXPECT_EQ(fusion["sync"], "causal");
  ASSERT_EQ(fusion["scenes"].size(), 2U);
  EXPECT_EQ(fusion["scenes"][1]["lidar_sweeps"], 60);
  // What was measured is under "timings" (which tools/compare-outputs leaves aside), and only there.
  EXPECT_GT(fusion["scenes"][1]["timings"]["stages_s"]["map_points"].get<double>(), 0.0);
  EXPECT_GT(fusion["scenes"][1]["timings"]["sweeps_per_s"].get<double>(), 0.0);
  EXPECT_GT(fusion["timings"]["total_s"].get<double>(), 0.0);
  for (const auto& [key, value] : fusion["scenes"][1].items()) {
    EXPECT_FALSE(key.size() > 2 && key.compare(key.size() - 2, 2, "_s") == 0) << key << ": a time outside timings";
  }
  EXPECT_EQ(fusion["config"]["grid"]["resolution_m"], 0.15);
  EXPECT_TRUE(fusion["failed"].empty());
  EXPECT_EQ(ReadCsv(dir_ / "fused" / "parmg_fusion" / "scene-0001" / "alignment.csv").size(), 60U);

  // An output given with a trailing separator is the same folder.
  const CommandResult slash = RunParmg("fuse " + Q(Sim()) + " --out " + Q(dir_ / "slash") + "/ --bev none");
  ASSERT_EQ(slash.exit_code, 0) << slash.err;
  EXPECT_TRUE(fs::is_regular_file(dir_ / "slash" / "parmg_fusion" / "fusion.json"));
  fs::remove_all(dir_ / "slash");

  // Again, one scene at a time, over the old output: the same bytes.
  const CommandResult again = RunParmg("fuse " + Q(Sim()) + " --out " + Q(dir_ / "fused"));
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const CommandResult fresh = RunParmg("fuse " + Q(Sim()) + " --out " + Q(dir_ / "fresh"));
  ASSERT_EQ(fresh.exit_code, 0) << fresh.err;
  for (const fs::path& f : lidar) ASSERT_EQ(Slurp(dir_ / "fused" / f), Slurp(dir_ / "fresh" / f)) << f;
  // Nothing but the output was left beside it.
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir_)) names.insert(e.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"fused", "fresh"}));
}

// The thesis's rule is off by the vehicle's motion between the LiDAR sweep and the nearest radar
// sample (a RADAR_FRONT scan, 13 Hz): at most half the largest gap between them, times the
// vehicle's speed. The thesis's worst case: 38 ms, 0.64 m at 60 km/h.
TEST_F(CliFuse, TheNearestRuleIsOffByTheMotionSinceTheNearestScan) {
  const CommandResult r =
      RunParmg("fuse " + Q(Sim()) + " --out " + Q(dir_ / "near") + " --sync nearest --scene scene-0001");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json sd = nlohmann::json::parse(Slurp(Sim() / "v1.0-mini" / "sample_data.json"));
  std::vector<std::int64_t> radar;
  for (const auto& row : sd) {
    if (row["filename"].get<std::string>().find("RADAR_FRONT__") != std::string::npos)
      radar.push_back(row["timestamp"]);
  }
  std::sort(radar.begin(), radar.end());
  std::int64_t gap = 0;
  for (std::size_t i = 1; i < radar.size(); ++i) {
    if (radar[i] - radar[i - 1] < 1000000) gap = std::max(gap, radar[i] - radar[i - 1]);  // not across scenes
  }
  const auto rows = ReadCsv(dir_ / "near" / "parmg_fusion" / "scene-0001" / "alignment.csv");
  ASSERT_EQ(rows.size(), 60U);
  double worst = 0.0;
  for (const auto& row : rows) {
    const double dt_ms = std::stod(row.at("nearest_dt_ms"));
    // Between two radar samples: within half the gap (before the first one: up to it).
    const std::int64_t lidar_us = std::stoll(row.at("timestamp_us"));
    const auto after = std::upper_bound(radar.begin(), radar.end(), lidar_us);
    if (after != radar.begin() && after != radar.end() && *after - *(after - 1) < 1000000) {
      EXPECT_LE(std::abs(dt_ms), static_cast<double>(gap) / 2000.0 + 1e-3) << row.at("lidar_token");
    }
    // The simulated vehicle cruises at 8 m/s at most (docs/simulator.md).
    EXPECT_LE(std::stod(row.at("nearest_offset_m")), 8.0 * std::abs(dt_ms) / 1000.0 + 1e-3) << row.at("lidar_token");
    // The causal map is drawn at the LiDAR's pose; the vehicle moved this far since its newest scan.
    if (!row.at("causal_age_ms").empty()) {
      EXPECT_LE(std::stod(row.at("causal_offset_m")), 8.0 * std::stod(row.at("causal_age_ms")) / 1000.0 + 1e-3);
    }
    EXPECT_EQ(row.at("nearest_channel"), "RADAR_FRONT");
    worst = std::max(worst, std::stod(row.at("nearest_offset_m")));
  }
  // 13 Hz against 20 Hz: within 38.5 ms (half a 77 ms radar cycle), the thesis's figure 5.11.
  EXPECT_GT(gap, 70000);
  EXPECT_LT(gap, 85000);
  EXPECT_GT(worst, 0.0);
  // The radar points differ from the causal rule's where the vehicle moved; the LiDAR's do not.
  ASSERT_EQ(RunParmg("fuse " + Q(Sim()) + " --out " + Q(dir_ / "causal") + " --scene scene-0001").exit_code, 0);
  std::size_t differ = 0;
  for (const fs::path& f : LidarFiles(dir_ / "near")) {
    differ += Slurp(dir_ / "near" / f) != Slurp(dir_ / "causal" / f) ? 1 : 0;
  }
  EXPECT_GT(differ, 30U);
  // The unfused scene's sweeps are the input's own.
  const auto fusion = nlohmann::json::parse(Slurp(dir_ / "near" / "parmg_fusion" / "fusion.json"));
  ASSERT_EQ(fusion["scenes"].size(), 1U);
  const nlohmann::json samples = nlohmann::json::parse(Slurp(Sim() / "v1.0-mini" / "sample.json"));
  const nlohmann::json scenes = nlohmann::json::parse(Slurp(Sim() / "v1.0-mini" / "scene.json"));
  std::set<std::string> scene2_samples;
  for (const auto& s : samples) {
    if (s["scene_token"] == scenes[1]["token"]) scene2_samples.insert(s["token"]);
  }
  std::size_t own = 0;
  for (const auto& row : sd) {
    const std::string f = row["filename"];
    if (f.find("LIDAR_TOP") == std::string::npos || scene2_samples.count(row["sample_token"]) == 0) continue;
    EXPECT_EQ(Inode(dir_ / "near" / f), Inode(Sim() / f)) << f;
    ++own;
  }
  EXPECT_EQ(own, 60U);
}

// Fusion reads whatever LiDAR the root holds: a foggy root gives the foggy LR-fused set, the fog's
// points first (their intensities attenuated, no longer whole numbers) and the map's after them.
TEST_F(CliFuse, AFoggyRootGivesTheFoggyFusedSet) {
  ASSERT_EQ(RunParmg("fog " + Q(Sim()) + " --out " + Q(dir_ / "foggy") + " --beta 0.1 --bev none").exit_code, 0);
  const CommandResult r =
      RunParmg("fuse " + Q(dir_ / "foggy" / "beta_0.1") + " --out " + Q(dir_ / "ff") + " --bev none");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(FusionPictures(dir_ / "ff").empty());
  std::size_t fewer = 0;
  for (const fs::path& f : LidarFiles(Sim())) {
    const std::string clear = Slurp(Sim() / f);
    const std::string foggy = Slurp(dir_ / "foggy" / "beta_0.1" / f);
    const std::string fused = Slurp(dir_ / "ff" / f);
    ASSERT_GE(fused.size(), foggy.size()) << f;
    EXPECT_EQ(fused.compare(0, foggy.size(), foggy), 0) << f;
    fewer += foggy.size() < clear.size() ? 1 : 0;
  }
  EXPECT_EQ(fewer, 120U);  // the fog took points from every sweep
  // The radar sees through the fog: the same map, so the same number of points as the clear set's.
  ASSERT_EQ(RunParmg("fuse " + Q(Sim()) + " --out " + Q(dir_ / "clear") + " --bev none").exit_code, 0);
  const auto foggy_rows = ReadCsv(dir_ / "ff" / "parmg_fusion" / "scene-0001" / "alignment.csv");
  const auto clear_rows = ReadCsv(dir_ / "clear" / "parmg_fusion" / "scene-0001" / "alignment.csv");
  ASSERT_EQ(foggy_rows.size(), clear_rows.size());
  for (std::size_t i = 0; i < foggy_rows.size(); ++i) {
    EXPECT_EQ(foggy_rows[i].at("radar_points"), clear_rows[i].at("radar_points"));
    EXPECT_LT(std::stoi(foggy_rows[i].at("lidar_points")), std::stoi(clear_rows[i].at("lidar_points")));
  }
}

TEST_F(CliFuse, BadInputIsOneLineAndWritesNothing) {
  const auto expect_refused = [&](const std::string& args, const std::string& needle, const fs::path& not_made) {
    const CommandResult r = RunParmg("fuse " + args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
    EXPECT_FALSE(fs::exists(not_made)) << args;
  };
  const fs::path out = dir_ / "out";
  // A root without LiDAR.
  ASSERT_EQ(RunParmg("simulate --out " + Q(dir_ / "radar_only") + " --scenes 1 --duration 1 --no-lidar").exit_code, 0);
  expect_refused(Q(dir_ / "radar_only") + " --out " + Q(out),
                 "radar_only: no LIDAR_TOP sweep in scene scene-0001: nothing to fuse", out);
  // An output inside the input, or holding it.
  expect_refused(Q(Sim()) + " --out " + Q(Sim() / "fused"), "lies inside the input", Sim() / "fused");
  expect_refused(Q(Sim()) + " --out " + Q(Sim().parent_path()), "holds the input", out);
  // A folder of someone else's.
  fs::create_directories(dir_ / "mine");
  std::ofstream(dir_ / "mine" / "notes.txt") << "keep";
  expect_refused(Q(Sim()) + " --out " + Q(dir_ / "mine"), "is not an output of this command", out);
  EXPECT_EQ(Slurp(dir_ / "mine" / "notes.txt"), "keep");
  // Bad values.
  expect_refused(Q(Sim()) + " --out " + Q(out) + " --band 0.6,0.5", "--band 0.6,0.5", out);
  expect_refused(Q(Sim()) + " --out " + Q(out) + " --downsample 0", "--downsample 0", out);
  expect_refused(Q(Sim()) + " --out " + Q(out) + " --resolution -1", "--resolution -1", out);
  expect_refused(Q(Sim()) + " --out " + Q(out) + " --scene scene-9", "no scene named 'scene-9'", out);
  expect_refused(Q(Sim()) + " --out " + Q(out) + " --bev some", "--bev some: must be none, middle", out);
  expect_refused(Q(Sim()) + " --out " + Q(out) + " --scene scene-0001 --scene scene-0001",
                 "--scene scene-0001: given twice", out);
  // CLI11's own check (its message, then its hint to run --help).
  const CommandResult sync = RunParmg("fuse " + Q(Sim()) + " --out " + Q(out) + " --sync soon");
  EXPECT_NE(sync.exit_code, 0);
  EXPECT_NE(sync.err.find("--sync: soon not in {causal,nearest}"), std::string::npos) << sync.err;
  EXPECT_FALSE(fs::exists(out));
  // A fused root is no input (its sweeps hold radar points already).
  ASSERT_EQ(RunParmg("fuse " + Q(Sim()) + " --out " + Q(dir_ / "f1") + " --scene scene-0001").exit_code, 0);
  expect_refused(Q(dir_ / "f1") + " --out " + Q(out), "is a fused root already", out);
}

// A truncated sweep fails its scene, and so does a missing one, each named; the failed scenes'
// LIDAR_TOP files are left out rather than shipped unfused.
TEST_F(CliFuse, ABrokenSweepFailsItsSceneOnly) {
  const fs::path copy = dir_ / "copy";
  fs::copy(Sim(), copy, fs::copy_options::recursive);
  const nlohmann::json sd = nlohmann::json::parse(Slurp(copy / "v1.0-mini" / "sample_data.json"));
  const nlohmann::json scenes = nlohmann::json::parse(Slurp(copy / "v1.0-mini" / "scene.json"));
  const nlohmann::json samples = nlohmann::json::parse(Slurp(copy / "v1.0-mini" / "sample.json"));
  std::map<std::string, std::string> scene_of_sample;
  for (const auto& s : samples) scene_of_sample[s["token"]] = s["scene_token"];
  std::string broken;
  std::vector<std::string> scene2_lidar;
  for (const auto& row : sd) {
    const std::string f = row["filename"];
    if (f.find("LIDAR_TOP") == std::string::npos) continue;
    if (scene_of_sample[row["sample_token"]] == scenes[1]["token"]) {
      scene2_lidar.push_back(f);
      if (broken.empty() && scene2_lidar.size() == 10) broken = f;
    }
  }
  ASSERT_FALSE(broken.empty());
  fs::resize_file(copy / broken, fs::file_size(copy / broken) - 7);
  const CommandResult r = RunParmg("fuse " + Q(copy) + " --out " + Q(dir_ / "out") + " --jobs 2");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("parmg: error: scene scene-0002: " + (dir_ / "copy" / broken).string() + ": "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("not a whole number of 20-byte points"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("fused 1 of 2 scene(s)"), std::string::npos) << r.out;
  for (const std::string& f : scene2_lidar) EXPECT_FALSE(fs::exists(dir_ / "out" / f)) << f;
  EXPECT_FALSE(fs::exists(dir_ / "out" / "parmg_fusion" / "scene-0002"));
  nlohmann::json fusion = nlohmann::json::parse(Slurp(dir_ / "out" / "parmg_fusion" / "fusion.json"));
  ASSERT_EQ(fusion["failed"].size(), 1U);
  EXPECT_EQ(fusion["failed"][0]["scene"], "scene-0002");
  // The healthy scene is fused as a run without the broken one fuses it.
  ASSERT_EQ(RunParmg("fuse " + Q(Sim()) + " --out " + Q(dir_ / "clean") + " --scene scene-0001").exit_code, 0);
  std::size_t same = 0;
  for (const auto& row : sd) {
    const std::string f = row["filename"];
    if (f.find("LIDAR_TOP") == std::string::npos || scene_of_sample[row["sample_token"]] != scenes[0]["token"])
      continue;
    EXPECT_EQ(Slurp(dir_ / "out" / f), Slurp(dir_ / "clean" / f)) << f;
    ++same;
  }
  EXPECT_EQ(same, 60U);

  // And a sweep of the first scene gone as well: both scenes fail, each naming its file; the
  // shared files are there all the same.
  std::string gone;
  for (const auto& row : sd) {
    const std::string f = row["filename"];
    if (f.find("LIDAR_TOP") != std::string::npos && scene_of_sample[row["sample_token"]] == scenes[0]["token"])
      gone = f;
  }
  fs::remove(copy / gone);
  const CommandResult both = RunParmg("fuse " + Q(copy) + " --out " + Q(dir_ / "out"));
  EXPECT_EQ(both.exit_code, 1);
  EXPECT_NE(both.err.find("parmg: error: scene scene-0001: " + (copy / gone).string() + ": cannot open LiDAR sweep"),
            std::string::npos)
      << both.err;
  EXPECT_NE(both.out.find("fused 0 of 2 scene(s)"), std::string::npos) << both.out;
  fusion = nlohmann::json::parse(Slurp(dir_ / "out" / "parmg_fusion" / "fusion.json"));
  ASSERT_EQ(fusion["failed"].size(), 2U);
  EXPECT_EQ(Inode(dir_ / "out" / "v1.0-mini" / "scene.json"), Inode(copy / "v1.0-mini" / "scene.json"));
  for (const auto& row : sd) {
    const std::string f = row["filename"];
    if (f.find("LIDAR_TOP") != std::string::npos) {
      EXPECT_FALSE(fs::exists(dir_ / "out" / f)) << f;
    }
  }

  // Fixed, one scene fused on its own: the other is left as the input has it.
  fs::copy_file(Sim() / gone, copy / gone);
  const CommandResult one = RunParmg("fuse " + Q(copy) + " --out " + Q(dir_ / "out") + " --scene scene-0001");
  EXPECT_EQ(one.exit_code, 0) << one.err;
  EXPECT_NE(one.out.find("fused 1 of 1 scene(s)"), std::string::npos) << one.out;
  EXPECT_EQ(Inode(dir_ / "out" / broken), Inode(copy / broken));
}

}  // namespace
}  // namespace parmg::test
