// SPDX-License-Identifier: BSD-3-Clause
// `parmg fog`: the foggy dataroots' layout, byte-identical reruns, and bad input.
#include <sys/stat.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>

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

// Every regular file under 'root' (relative path -> bytes).
std::map<std::string, std::string> Tree(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) files[e.path().lexically_relative(root).string()] = Slurp(e.path());
  }
  return files;
}

std::vector<fs::path> FilesUnder(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

class CliFog : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // Two 2 s scenes with LiDAR, and one without: shared by the tests of this process.
    sim_ = new TempDir("cli_fog_sim");
    const CommandResult a =
        RunParmg("simulate --out " + ShellQuote((sim_->path() / "d").string()) + " --duration 2 --scenes 2 --seed 4");
    ASSERT_EQ(a.exit_code, 0) << a.err;
    const CommandResult b =
        RunParmg("simulate --out " + ShellQuote((sim_->path() / "radar_only").string()) + " --duration 1 --no-lidar");
    ASSERT_EQ(b.exit_code, 0) << b.err;
  }
  static void TearDownTestSuite() {
    delete sim_;
    sim_ = nullptr;
  }
  static std::string Q(const fs::path& p) { return ShellQuote(p.string()); }
  static fs::path Input() { return sim_->path() / "d"; }

  static TempDir* sim_;
  const TempDir tmp_{"cli_fog"};
  const fs::path dir_ = tmp_.path();
};
TempDir* CliFog::sim_ = nullptr;

TEST_F(CliFog, WritesADatarootPerBetaWithRadarSharedAndLidarFogged) {
  const fs::path out = dir_ / "foggy";
  const CommandResult r = RunParmg("fog " + Q(Input()) + " --out " + Q(out) + " --beta 0.05,0.1 --scene scene-0001");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("fogged 40 LiDAR sweeps of 1 scene(s) at 2 densities (raw intensities, seed 1)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.err.find("scene-0001: 40 LiDAR sweeps fogged"), std::string::npos) << r.err;
  const std::vector<fs::path> lidar = FilesUnder(Input() / "samples" / "LIDAR_TOP");
  const std::vector<fs::path> radar = FilesUnder(Input() / "sweeps" / "RADAR_FRONT");
  ASSERT_FALSE(lidar.empty());
  ASSERT_FALSE(radar.empty());
  for (const char* beta : {"beta_0.05", "beta_0.1"}) {
    const fs::path root = out / beta;
    // Tables and radar: hard links to the input's files.
    EXPECT_EQ(Inode(root / "v1.0-mini" / "sample_data.json"), Inode(Input() / "v1.0-mini" / "sample_data.json"));
    for (const fs::path& f : radar) EXPECT_EQ(Inode(root / "sweeps" / "RADAR_FRONT" / f.filename()), Inode(f)) << f;
    // LiDAR: rewritten, for the chosen scene only; the other scene's is left out.
    std::size_t fogged = 0, left_out = 0;
    for (const char* folder : {"samples", "sweeps"}) {
      for (const fs::path& f : FilesUnder(Input() / folder / "LIDAR_TOP")) {
        const fs::path g = root / folder / "LIDAR_TOP" / f.filename();
        if (f.filename().string().find("-0001__") != std::string::npos) {
          ASSERT_TRUE(fs::is_regular_file(g)) << g;
          EXPECT_NE(Inode(g), Inode(f));
          EXPECT_NE(Slurp(g), Slurp(f));
          EXPECT_EQ(fs::file_size(g) % 20, 0U);
          ++fogged;
        } else {
          EXPECT_FALSE(fs::exists(g)) << g;
          ++left_out;
        }
      }
    }
    EXPECT_EQ(fogged, 40U);
    EXPECT_EQ(left_out, 40U);
  }
  // The denser fog keeps fewer points, file by file on the whole.
  std::uint64_t thin = 0, dense = 0;
  for (const fs::path& f : lidar) {
    if (f.filename().string().find("-0001__") == std::string::npos) continue;
    thin += fs::file_size(out / "beta_0.05" / "samples" / "LIDAR_TOP" / f.filename());
    dense += fs::file_size(out / "beta_0.1" / "samples" / "LIDAR_TOP" / f.filename());
  }
  EXPECT_LT(dense, thin);

  const nlohmann::json summary = nlohmann::json::parse(Slurp(out / "parmg_fog.json"));
  EXPECT_EQ(summary["intensity"], "raw");
  EXPECT_EQ(summary["lidar_files"], 40);
  ASSERT_EQ(summary["betas"].size(), 2U);
  EXPECT_EQ(summary["betas"][0]["folder"], "beta_0.05");
  EXPECT_DOUBLE_EQ(summary["betas"][1]["thesis_visibility_m"].get<double>(), 25.0);
  const auto& s = summary["betas"][1];
  EXPECT_EQ(s["points_in"].get<std::uint64_t>(),
            s["radar_passed"].get<std::uint64_t>() + s["dropped_near"].get<std::uint64_t>() +
                s["kept_attenuated"].get<std::uint64_t>() + s["lost"].get<std::uint64_t>() +
                s["cloud_scatter"].get<std::uint64_t>());
  ASSERT_EQ(summary["pictures"].size(), 1U);
  EXPECT_GT(fs::file_size(out / summary["pictures"][0].get<std::string>()), 10000U);
  // Nothing left beside the output but the output.
  for (const auto& e : fs::directory_iterator(dir_)) EXPECT_EQ(e.path().filename(), "foggy");
}

TEST_F(CliFog, TheSameSeedWritesTheSameBytesWhateverTheJobs) {
  const std::string args = " --beta 0.067,0.1 --seed 11 --bev none";
  ASSERT_EQ(RunParmg("fog " + Q(Input()) + " --out " + Q(dir_ / "a") + args).exit_code, 0);
  ASSERT_EQ(RunParmg("fog " + Q(Input()) + " --out " + Q(dir_ / "b") + args + " --jobs 2").exit_code, 0);
  const auto a = Tree(dir_ / "a"), b = Tree(dir_ / "b");
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(a.size(), 160U);
  for (const auto& [name, bytes] : a) EXPECT_TRUE(b.count(name) > 0 && b.at(name) == bytes) << name;
  // A rerun into the same folder replaces it; another seed writes other LiDAR bytes (only).
  const CommandResult again =
      RunParmg("fog " + Q(Input()) + " --out " + Q(dir_ / "b") + " --beta 0.067,0.1 --seed 12 --bev none");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const auto c = Tree(dir_ / "b");
  std::size_t differ = 0;
  for (const auto& [name, bytes] : a) {
    ASSERT_EQ(c.count(name), 1U) << name;
    if (c.at(name) != bytes) {
      ++differ;
      EXPECT_TRUE(name.find("LIDAR_TOP") != std::string::npos || name == "parmg_fog.json") << name;
    }
  }
  EXPECT_EQ(differ, 2 * 80 + 1U);  // every LiDAR file at both betas, and the summary
}

TEST_F(CliFog, BadInputIsOneLineAndWritesNothing) {
  const fs::path out = dir_ / "out";
  const auto expect_error = [&](const std::string& args, const std::string& needle) {
    const CommandResult r = RunParmg(args);
    EXPECT_EQ(r.exit_code, 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << args << ": " << r.err;  // one line
    EXPECT_FALSE(fs::exists(out)) << args;
    for (const auto& e : fs::directory_iterator(dir_)) ADD_FAILURE() << args << " left " << e.path();
  };
  const std::string fog = "fog " + Q(Input()) + " --out " + Q(out);
  expect_error(fog + " --beta 0", "--beta 0: 0: a fog density must be > 0");
  expect_error(fog + " --beta 0.05,-0.1", "-0.1: a fog density must be > 0");
  expect_error(fog + " --beta 0.05,fog", "'fog' is not a number");
  expect_error(fog + " --beta nan", "'nan' is not a number");
  expect_error(fog + " --beta ''", "an empty list");
  expect_error(fog + " --beta 0.05,0.05", "0.05 is given twice");
  expect_error(fog + " --intensity percent", "--intensity percent: must be raw");
  expect_error(fog + " --bev some", "--bev some: must be none");
  expect_error(fog + " --scene scene-0009", "no scene named 'scene-0009'");
  expect_error("fog " + Q(sim_->path() / "radar_only") + " --out " + Q(out), "no LIDAR_TOP sweeps in any scene");
  expect_error("fog " + Q(Input()) + " --out " + Q(Input() / "foggy"), "lies inside the input");
  EXPECT_FALSE(fs::exists(Input() / "foggy"));
  expect_error("fog " + Q(dir_ / "nothing") + " --out " + Q(out), "no such dataroot");
  // (A bad or missing sweep fails its scene only: ABrokenOrMissingSweepFailsItsSceneOnly.)

  // A folder that is not an earlier output is not replaced.
  fs::create_directories(dir_ / "mine");
  std::ofstream(dir_ / "mine" / "keep.txt") << "x";
  const CommandResult mine = RunParmg("fog " + Q(Input()) + " --out " + Q(dir_ / "mine"));
  EXPECT_EQ(mine.exit_code, 1);
  EXPECT_NE(mine.err.find("no parmg_fog.json"), std::string::npos) << mine.err;
  EXPECT_TRUE(fs::exists(dir_ / "mine" / "keep.txt"));
}

// The LiDAR files (samples and sweeps) of a scene of the simulated root, relative to it.
std::vector<std::string> SceneLidar(const fs::path& root, const std::string& scene_number) {
  std::vector<std::string> files;
  for (const char* folder : {"samples", "sweeps"}) {
    for (const fs::path& f : FilesUnder(root / folder / "LIDAR_TOP")) {
      if (f.filename().string().find("-" + scene_number + "__") != std::string::npos)
        files.push_back((fs::path(folder) / "LIDAR_TOP" / f.filename()).string());
    }
  }
  return files;
}

// A truncated sweep fails its scene, and so does a missing one, each named; the failed scene's
// LIDAR_TOP files are left out of every beta root, the good scene is fogged as in a clean run, and
// the output is published (exit 1), listing the failure.
TEST_F(CliFog, ABrokenOrMissingSweepFailsItsSceneOnly) {
  const std::string args = " --beta 0.05,0.1 --seed 3";
  // The good scene alone, from the clean root: what it must come out as.
  const fs::path clean = dir_ / "clean";
  const CommandResult c = RunParmg("fog " + Q(Input()) + " --out " + Q(clean) + args + " --scene scene-0001");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const nlohmann::json clean_summary = nlohmann::json::parse(Slurp(clean / "parmg_fog.json"));
  const std::vector<std::string> good = SceneLidar(Input(), "0001"), bad = SceneLidar(Input(), "0002");
  ASSERT_EQ(good.size(), 40U);
  ASSERT_EQ(bad.size(), 40U);
  // A sweep in the middle of scene-0002: files before it are written first, then removed.
  std::vector<std::string> bad_sweeps;
  for (const std::string& f : bad) {
    if (f.rfind("sweeps/", 0) == 0) bad_sweeps.push_back(f);
  }
  ASSERT_GT(bad_sweeps.size(), 20U);

  const fs::path copy = dir_ / "copy";
  fs::copy(Input(), copy, fs::copy_options::recursive);
  const auto check = [&](const std::string& broken, const std::string& jobs, const std::string& why) {
    SCOPED_TRACE(broken + " " + why);
    const fs::path out = dir_ / "out";
    const CommandResult r = RunParmg("fog " + Q(copy) + " --out " + Q(out) + args + " --jobs " + jobs);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    // One line naming the scene, the file and what is wrong with it.
    const std::size_t at = r.err.find("parmg: error: scene scene-0002: " + (copy / broken).string() + ": ");
    ASSERT_NE(at, std::string::npos) << r.err;
    const std::string line = r.err.substr(at, r.err.find('\n', at) - at);
    EXPECT_NE(line.find(why), std::string::npos) << line;
    EXPECT_NE(r.err.find("scene-0001: 40 LiDAR sweeps fogged at 2 densities"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("scene-0002: 40 LiDAR sweeps fogged"), std::string::npos) << r.err;
    EXPECT_NE(r.out.find("fogged 40 LiDAR sweeps of 1 scene(s) at 2 densities"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("; 1 of 2 scene(s) failed: their LIDAR_TOP files are left out"), std::string::npos) << r.out;
    for (const char* beta : {"beta_0.05", "beta_0.1"}) {
      // The good scene: as fogged on its own from the clean root, byte for byte.
      for (const std::string& f : good) {
        ASSERT_TRUE(fs::is_regular_file(out / beta / f)) << beta << "/" << f;
        EXPECT_EQ(Slurp(out / beta / f), Slurp(clean / beta / f)) << beta << "/" << f;
      }
      // The bad scene: none of its LiDAR, not even what was fogged before the bad file.
      for (const std::string& f : bad) EXPECT_FALSE(fs::exists(out / beta / f)) << beta << "/" << f;
      // Nothing else in the LiDAR folders (no temporary files).
      for (const char* folder : {"samples", "sweeps"}) {
        for (const fs::path& f : FilesUnder(out / beta / folder / "LIDAR_TOP")) {
          EXPECT_NE(f.filename().string().find("-0001__"), std::string::npos) << f;
        }
      }
      // Its radar and tables are shared all the same.
      EXPECT_EQ(Inode(out / beta / "v1.0-mini" / "scene.json"), Inode(copy / "v1.0-mini" / "scene.json"));
    }
    const nlohmann::json summary = nlohmann::json::parse(Slurp(out / "parmg_fog.json"));
    EXPECT_EQ(summary["scenes"], nlohmann::json::array({"scene-0001"}));
    ASSERT_EQ(summary["failed"].size(), 1U);
    EXPECT_EQ(summary["failed"][0]["scene"], "scene-0002");
    EXPECT_EQ("parmg: error: scene scene-0002: " + summary["failed"][0]["error"].get<std::string>(), line);
    EXPECT_EQ(summary["lidar_files"], 40);
    // The statistics are the good scene's only: those of the run on it alone.
    EXPECT_EQ(summary["betas"], clean_summary["betas"]);
    EXPECT_EQ(summary["key_frames"], clean_summary["key_frames"]);
    // Pictures of the good scene only.
    EXPECT_EQ(summary["pictures"], clean_summary["pictures"]);
    ASSERT_EQ(FilesUnder(out / "parmg_fog").size(), 1U);
    // Nothing left beside the output (no staging folder).
    std::set<std::string> left;
    for (const auto& e : fs::directory_iterator(dir_)) left.insert(e.path().filename().string());
    EXPECT_EQ(left, (std::set<std::string>{"clean", "copy", "out"}));
  };

  // Truncated, two jobs.
  const std::string broken = bad_sweeps[bad_sweeps.size() / 2];
  const std::string intact = Slurp(copy / broken);
  fs::resize_file(copy / broken, intact.size() - 7);
  check(broken, "2", "not a whole number of 20-byte points");
  // Not finite, two jobs (a rerun replaces the output).
  {
    std::string nan = intact;
    const float value = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(&nan[20 * 5 + 4], &value, sizeof value);  // point 5's y
    std::ofstream(copy / broken, std::ios::binary | std::ios::trunc) << nan;
  }
  check(broken, "2", "point 5 field y is NaN");
  // Missing, one job.
  std::ofstream(copy / broken, std::ios::binary | std::ios::trunc) << intact;
  const std::string missing = bad_sweeps[3];
  fs::remove(copy / missing);
  check(missing, "1", "cannot open LiDAR sweep");

  // Both scenes bad: the output is published all the same (as parmg fuse does), with no LiDAR.
  fs::resize_file(copy / good.back(), fs::file_size(copy / good.back()) - 1);
  const CommandResult all = RunParmg("fog " + Q(copy) + " --out " + Q(dir_ / "out") + args + " --jobs 2");
  EXPECT_EQ(all.exit_code, 1) << all.err;
  EXPECT_NE(all.err.find("parmg: error: scene scene-0001: " + (copy / good.back()).string() + ": "), std::string::npos)
      << all.err;
  EXPECT_NE(all.out.find("fogged 0 LiDAR sweeps of 0 scene(s)"), std::string::npos) << all.out;
  EXPECT_NE(all.out.find("; 2 of 2 scene(s) failed"), std::string::npos) << all.out;
  const nlohmann::json summary = nlohmann::json::parse(Slurp(dir_ / "out" / "parmg_fog.json"));
  EXPECT_TRUE(summary["scenes"].empty());
  ASSERT_EQ(summary["failed"].size(), 2U);
  EXPECT_EQ(summary["failed"][0]["scene"], "scene-0001");
  EXPECT_EQ(summary["failed"][1]["scene"], "scene-0002");
  EXPECT_TRUE(summary["pictures"].empty());
  for (const char* beta : {"beta_0.05", "beta_0.1"}) {
    for (const char* folder : {"samples", "sweeps"}) {
      EXPECT_TRUE(FilesUnder(dir_ / "out" / beta / folder / "LIDAR_TOP").empty()) << beta << "/" << folder;
    }
  }
}

}  // namespace
}  // namespace parmg::test
