// SPDX-License-Identifier: BSD-3-Clause
// `parmg map` end to end on the two input formats, checking what the outputs hold.
#include <cmath>
#include <cstring>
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

const fs::path kFixtures = PARMG_FIXTURES_DIR;

// The float32 grid of an .npy file we wrote (header already checked by the unit tests).
std::vector<float> LoadNpy(const fs::path& path, std::int64_t& size) {
  const std::string bytes = Slurp(path);
  const auto header_len =
      static_cast<std::size_t>(static_cast<unsigned char>(bytes[8]) + 256 * static_cast<unsigned char>(bytes[9]));
  const std::string dict = bytes.substr(10, header_len);
  size = std::stoll(dict.substr(dict.find("'shape': (") + 10));
  std::vector<float> p(static_cast<std::size_t>(size * size));
  std::memcpy(p.data(), bytes.data() + 10 + header_len, p.size() * sizeof(float));
  return p;
}

class CliMap : public ::testing::Test {
 protected:
  const TempDir tmp_{"map", TempDir::Create::kNo};  // `parmg map --out` makes the folder
  const fs::path out_ = tmp_.path();
};

TEST_F(CliMap, SequenceDirectoryToMapsMetricsAndExports) {
  const CommandResult r = RunParmg("map " + ShellQuote((kFixtures / "sequence_street").string()) + " --out " +
                                   ShellQuote(out_.string()) + " --set grid.resolution_m=0.25");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mapped 1 of 1 scene(s)"), std::string::npos) << r.out;
  const fs::path scene = out_ / "street";
  // metrics.csv: a row per integrated scan (39 cycles of 2 radars) under the documented header.
  std::istringstream csv(Slurp(scene / "metrics.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line,
            "timestamp_us,sensor,points_in,points_kept,dynamic,occupied,empty,unknown,sparsity,entropy,raw_occupied,"
            "raw_sparsity,raw_entropy,emitted,gt_occupied_precision,gt_occupied_recall,gt_occupied_f1,"
            "gt_free_precision,gt_free_recall,gt_leaked_free,gt_coverage,gt_iou_occupied,gt_iou_free,gt_miou,gt_roc_"
            "auc,update_ms");
  int rows = 0, emitted = 0;
  double first_sparsity = 0, last_sparsity = 0;
  while (std::getline(csv, line)) {
    ++rows;
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    ASSERT_EQ(f.size(), 26U) << line;
    for (int k = 14; k < 25; ++k) EXPECT_TRUE(f[k].empty()) << line;  // no ground truth here
    EXPECT_EQ(std::stoll(f[5]) + std::stoll(f[6]) + std::stoll(f[7]), 401LL * 401LL);
    EXPECT_GT(std::stod(f[11]), std::stod(f[8]));  // raw detections are sparser than the map
    (rows == 1 ? first_sparsity : last_sparsity) = std::stod(f[8]);
    emitted += std::stoi(f[13]);
  }
  EXPECT_EQ(rows, 78);
  EXPECT_LT(last_sparsity, first_sparsity);  // the map fills in over time
  EXPECT_EQ(emitted, 6);                     // 2 Hz over 3 s
  // summary.json
  const nlohmann::json s = nlohmann::json::parse(Slurp(scene / "summary.json"));
  EXPECT_EQ(s["schema"], "parmg.map-summary/1");
  EXPECT_EQ(s["complete"], true);
  EXPECT_TRUE(s["accuracy"].is_null());  // no ground truth next to this input
  EXPECT_EQ(s["counts"]["scans"], 78);
  EXPECT_EQ(s["grid"]["size_cells"], 401);
  EXPECT_EQ(s["config"]["grid"]["resolution_m"], 0.25);
  EXPECT_EQ(s["input"]["format"], "sequence");
  // The final ego view: the wall 6 m to the left is occupied, the space before it free, behind unknown.
  std::int64_t n = 0;
  const std::vector<float> p = LoadNpy(scene / "final.npy", n);
  ASSERT_EQ(n, 401);
  auto at = [&](double ahead_m, double left_m) {
    const auto row = static_cast<std::int64_t>(std::lround(200 - ahead_m / 0.25));
    const auto col = static_cast<std::int64_t>(std::lround(200 - left_m / 0.25));
    return p[static_cast<std::size_t>(row * n + col)];
  };
  float wall = 0.0F;
  for (const double left : {5.75, 6.0, 6.25}) wall = std::max(wall, at(5.0, left));
  EXPECT_GT(wall, 0.55F);
  EXPECT_LT(at(5.0, 3.0), 0.45F);
  EXPECT_EQ(at(-40.0, 0.0), 0.5F);
  for (const char* file :
       {"final.png", "final.pgm", "final.yaml", "final.pcd", "final.bt", "final.ot", "final.gridmap.gz"}) {
    EXPECT_GT(fs::file_size(scene / file), 0U) << file;
  }
  EXPECT_TRUE(fs::exists(scene / "frames/0.png"));
  // No temporary file is left anywhere.
  for (const auto& e : fs::recursive_directory_iterator(out_)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  }
}

TEST_F(CliMap, RerunSkipsCompleteScenesAndForceRedoesThem) {
  const std::string args =
      "map " + ShellQuote((kFixtures / "nuscenes_mini").string()) + " --out " + ShellQuote(out_.string());
  ASSERT_EQ(RunParmg(args).exit_code, 0);
  const std::string first = Slurp(out_ / "scene-fixture/final.npy");
  const CommandResult again = RunParmg(args);
  EXPECT_EQ(again.exit_code, 0);
  EXPECT_NE(again.err.find("scene scene-fixture: done already with this fingerprint, skipped"), std::string::npos)
      << again.err;
  const CommandResult forced = RunParmg(args + " --force");
  EXPECT_EQ(forced.exit_code, 0);
  EXPECT_EQ(forced.err.find("skipped"), std::string::npos) << forced.err;
  EXPECT_EQ(Slurp(out_ / "scene-fixture/final.npy"), first);  // the same input gives the same bytes
}

TEST_F(CliMap, NuScenesDatarootMapsEveryRadarSweepAndEmitsKeyFrames) {
  const CommandResult r = RunParmg("map " + ShellQuote((kFixtures / "nuscenes_mini").string()) + " --out " +
                                   ShellQuote(out_.string()) + " --scene scene-fixture");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = nlohmann::json::parse(Slurp(out_ / "scene-fixture/summary.json"));
  EXPECT_EQ(s["counts"]["scans"], 6);
  EXPECT_EQ(s["counts"]["sensors"], 3);
  EXPECT_EQ(s["counts"]["points_in"], 6 * 125);
  EXPECT_EQ(s["counts"]["points_kept"], 2 * (42 + 25 + 18));  // the devkit filters and the 50 m gate
  EXPECT_EQ(s["counts"]["frames"], 2);
  EXPECT_TRUE(fs::exists(out_ / "scene-fixture/frames/1500000000000000.png"));
  EXPECT_TRUE(fs::exists(out_ / "scene-fixture/frames/1500000000500000.npy"));
  EXPECT_LT(s["final_metrics"]["sparsity"].get<double>(), s["final_raw_metrics"]["sparsity"].get<double>());
  // A preset by name, a cadence instead of key frames, 3D for every frame.
  const CommandResult r2 = RunParmg("map " + ShellQuote((kFixtures / "nuscenes_mini").string()) + " --out " +
                                    ShellQuote((out_ / "b").string()) +
                                    " --scene scene-fixture --config nuscenes --cadence 100 --frames-3d --force");
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  const nlohmann::json s2 = nlohmann::json::parse(Slurp(out_ / "b/scene-fixture/summary.json"));
  EXPECT_EQ(s2["counts"]["frames"], 6);  // at 100 Hz every sweep (15 ms apart at least) is a frame; key frames gave 2
  EXPECT_TRUE(fs::exists(out_ / "b/scene-fixture/frames/1500000000000000.bt"));
  EXPECT_TRUE(fs::exists(out_ / "b/scene-fixture/frames/1500000000000000.ot"));
  EXPECT_TRUE(fs::exists(out_ / "b/scene-fixture/frames/1500000000000000.pcd"));
}

TEST_F(CliMap, TheSameBytesWhateverTheJobs) {
  const std::string root = ShellQuote((kFixtures / "nuscenes_mini").string());
  ASSERT_EQ(RunParmg("map " + root + " --out " + ShellQuote((out_ / "one").string()) + " --jobs 1").exit_code, 0);
  const CommandResult two = RunParmg("map " + root + " --out " + ShellQuote((out_ / "two").string()) + " --jobs 2");
  ASSERT_EQ(two.exit_code, 0) << two.err;
  EXPECT_NE(two.out.find("mapped 2 of 2 scene(s)"), std::string::npos) << two.out;
  auto without_timing = [](const std::string& csv) {  // drop the last column (update_ms)
    std::istringstream in(csv);
    std::string line, out;
    while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
    return out;
  };
  for (const char* scene : {"scene-fixture", "scene-fixture-turn"}) {
    for (const char* file :
         {"final.npy", "final.pgm", "final.png", "final.pcd", "final.bt", "final.ot", "final.gridmap.gz"}) {
      EXPECT_EQ(Slurp(out_ / "one" / scene / file), Slurp(out_ / "two" / scene / file)) << scene << "/" << file;
    }
    EXPECT_EQ(without_timing(Slurp(out_ / "one" / scene / "metrics.csv")),
              without_timing(Slurp(out_ / "two" / scene / "metrics.csv")));
  }
  // The turning scene is a different map.
  EXPECT_NE(Slurp(out_ / "one/scene-fixture/final.npy"), Slurp(out_ / "one/scene-fixture-turn/final.npy"));
}

TEST_F(CliMap, BadInputIsNamedAndTheOtherScenesStillRun) {
  const std::string root = ShellQuote((kFixtures / "nuscenes_mini").string());
  CommandResult r =
      RunParmg("map " + root + " --out " + ShellQuote(out_.string()) + " --scene nope --scene scene-fixture");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("parmg: error: scene nope: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(closest: 'scene-fixture')"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(out_ / "scene-fixture/summary.json"));
  EXPECT_NE(r.out.find("mapped 1 of 2 scene(s)"), std::string::npos) << r.out;

  r = RunParmg("map " + root + " --out " + ShellQuote(out_.string()) + " --set grid.resolutoin_m=1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("grid.resolutoin_m: unknown key (did you mean 'grid.resolution_m'?)"), std::string::npos)
      << r.err;
  r = RunParmg("map " + root + " --out " + ShellQuote(out_.string()) + " --set grid.resolution_m");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("expected key=value"), std::string::npos) << r.err;
  r = RunParmg("map /nonexistent --out " + ShellQuote(out_.string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/nonexistent: no such file or folder"), std::string::npos) << r.err;
  r = RunParmg("map " + ShellQuote(kFixtures.string()) + " --out " + ShellQuote(out_.string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("neither a sequence directory"), std::string::npos) << r.err;
  r = RunParmg("map " + root + " --out /proc/parmg-cannot-write");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/proc/parmg-cannot-write"), std::string::npos) << r.err;
}

// A scene's name is its output folder's: a scene.json name with a path in it, hidden or dots only
// is that scene's error (naming scene.json), nothing is written outside --out, the others run.
TEST_F(CliMap, ASceneNameThatIsNoFolderNameFailsThatSceneOnly) {
  const TempDir data("map_names");
  for (const std::string bad : {"../escape", "a/b", ".hidden", ".."}) {
    const fs::path root = data / "root";
    fs::remove_all(root);
    fs::copy(kFixtures / "nuscenes_mini", root, fs::copy_options::recursive);
    const fs::path scenes = root / "v1.0-mini" / "scene.json";
    std::string json = Slurp(scenes);
    const std::string name = "\"scene-fixture\"";
    ASSERT_NE(json.find(name), std::string::npos);
    json.replace(json.find(name), name.size(), "\"" + bad + "\"");
    std::ofstream(scenes) << json;
    const fs::path out = data / "out" / "inner";
    fs::remove_all(data / "out");
    const CommandResult r = RunParmg("map " + ShellQuote(root.string()) + " --out " + ShellQuote(out.string()) +
                                     " --set grid.resolution_m=1");
    EXPECT_EQ(r.exit_code, 1) << bad;
    EXPECT_NE(r.err.find(scenes.string() + ": scene name '" + bad + "' cannot name an output folder"),
              std::string::npos)
        << bad << ": " << r.err;
    EXPECT_TRUE(fs::exists(out / "scene-fixture-turn" / "summary.json")) << bad;
    std::size_t entries = 0;  // only the good scene's folder, and nothing beside --out
    for (const auto& e : fs::directory_iterator(out)) entries += e.path().filename().string()[0] == '.' ? 0 : 1;
    EXPECT_EQ(entries, 1U) << bad;
    EXPECT_EQ(std::distance(fs::directory_iterator(data / "out"), fs::directory_iterator{}), 1) << bad;
  }
}

}  // namespace
}  // namespace parmg::test
