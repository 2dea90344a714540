// SPDX-License-Identifier: BSD-3-Clause
// `parmg study`: the chapter-5 analyses on the demo's simulated scene, and bad input.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "cli_support.hpp"
#include "files.hpp"
#include "temp_dir.hpp"

namespace parmg::test {
namespace {

namespace fs = std::filesystem;

using Rows = CsvRows;

class CliStudy : public ::testing::Test {
 protected:
  std::string Q(const fs::path& p) const { return ShellQuote(p.string()); }
  const TempDir tmp_{"cli_study"};
  const fs::path dir_ = tmp_.path();
};

TEST_F(CliStudy, WritesEveryAnalysisAsCsvPlotAndReportSection) {
  const fs::path d = dir_ / "study";
  // --out with a trailing separator names the same folder (the staging goes beside it, not in it).
  const CommandResult r =
      RunParmg("study --out " + ShellQuote(d.string() + "/") + " --duration 3 --resolutions 0.5,1 --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("studied 1 scene(s) at 2 resolution(s)"), std::string::npos) << r.out;
  for (const char* f :
       {"report.md", "cell_states.csv", "cell_states_summary.csv", "sparsity_entropy.csv", "sparsity_summary.csv",
        "entropy_summary.csv", "agreement.csv", "runtime.csv", "scaling.csv", "accuracy.csv", "agreement_summary.csv",
        "plots/cell_states.gp", "maps/1/scene-0001/metrics.csv", "maps/0.5/scene-0001/summary.json",
        "dataset/v1.0-mini/scene.json"}) {
    EXPECT_TRUE(fs::is_regular_file(d / f)) << f;
  }
  for (const char* png :
       {"cell_states.png", "sparsity.png", "entropy.png", "agreement.png", "runtime.png", "accuracy.png"}) {
    const std::string bytes = Slurp(d / png);
    ASSERT_GT(bytes.size(), 5000U) << png;
    EXPECT_EQ(bytes.substr(1, 3), "PNG") << png;
  }
  // The figures trace to the maps' own metrics.csv: the information gain is the mean occupied
  // cells over the mean raw-detection cells of every scan.
  for (const std::string res : {"1", "0.5"}) {
    const Rows scans = ReadCsv(d / "maps" / res / "scene-0001" / "metrics.csv");
    ASSERT_GT(scans.size(), 100U);
    double occupied = 0.0, raw = 0.0;
    for (const auto& s : scans) {
      occupied += std::stod(s.at("occupied"));
      raw += std::stod(s.at("raw_occupied"));
    }
    const Rows summary = ReadCsv(d / "cell_states_summary.csv");
    const auto row =
        std::find_if(summary.begin(), summary.end(), [&](const auto& x) { return x.at("resolution_m") == res; });
    ASSERT_NE(row, summary.end()) << res;
    EXPECT_NEAR(std::stod(row->at("information_gain")), occupied / raw, 1e-3) << res;
    EXPECT_EQ(ReadCsv(d / "cell_states.csv").size(), 2 * scans.size());
  }
  // The finest map agrees with itself at every key frame; the coarser one less than perfectly.
  const Rows agreement = ReadCsv(d / "agreement_summary.csv");
  ASSERT_EQ(agreement.size(), 2U);
  EXPECT_EQ(agreement[0].at("resolution_m"), "1");
  EXPECT_EQ(agreement[1].at("resolution_m"), "0.5");
  EXPECT_EQ(agreement[1].at("frames"), "6");  // the key frames of 3 s at 2 Hz
  EXPECT_DOUBLE_EQ(std::stod(agreement[1].at("ssim_min")), 1.0);
  EXPECT_LT(std::stod(agreement[0].at("ssim_mean")), 1.0);
  EXPECT_GT(std::stod(agreement[0].at("ssim_mean")), 0.3);
  const Rows frames = ReadCsv(d / "agreement.csv");
  ASSERT_EQ(frames.size(), 12U);
  for (const auto& a : frames) {
    EXPECT_GE(std::stod(a.at("piqe")), 0.0);
    EXPECT_LE(std::stod(a.at("piqe")), 100.0);
  }
  // Scaling: one and two workers at each resolution.
  EXPECT_EQ(ReadCsv(d / "scaling.csv").size(), 4U);
  // The report has a table row per figure, the thesis's value beside ours.
  const std::string report = Slurp(d / "report.md");
  for (const char* needle :
       {"| information gain | 1 m | 1.8 |", "| information gain | 0.5 m | 15.3 |", "| raw entropy | 1 m | 0.9812 |",
        "| SSIM against the finest (0.5 m) | 1 m | > 0.85 (the 0.25 m maps, mostly) |",
        "![cell states](cell_states.png)", "## 6. Accuracy", "| time per map | 0.5 m |"}) {
    EXPECT_NE(report.find(needle), std::string::npos) << needle;
  }
  // Nothing but the study folder was left beside it.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_F(CliStudy, OnlyTheScenesWithAGroundTruthAreScored) {
  const fs::path root = dir_ / "root";
  ASSERT_EQ(RunParmg("simulate --out " + Q(root) + " --scenes 2 --duration 2 --no-lidar").exit_code, 0);
  fs::remove_all(root / "parmg_ground_truth" / "scene-0002");
  const fs::path d = dir_ / "study";
  const CommandResult r = RunParmg("study " + Q(root) + " --out " + Q(d) + " --resolutions 1,0.5 --jobs 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Rows accuracy = ReadCsv(d / "accuracy.csv");
  ASSERT_EQ(accuracy.size(), 2U);  // scene-0001 at each resolution
  for (const auto& row : accuracy) EXPECT_EQ(row.at("scene"), "scene-0001");
  const std::string report = Slurp(d / "report.md");
  EXPECT_NE(report.find("| 1 m (scene-0001) |"), std::string::npos);
  EXPECT_EQ(report.find("(scene-0002) |"), std::string::npos);
}

TEST_F(CliStudy, BadInputIsOneLineAndWritesNothing) {
  const fs::path out = dir_ / "study";
  for (const auto& [args, needle] : std::vector<std::pair<std::string, std::string>>{
           {"--resolutions ''", "--resolutions : an empty list"},
           {"--resolutions 0", "--resolutions 0: 0 is not a positive cell size"},
           {"--resolutions 1,-0.5", "-0.5 is not a positive cell size"},
           {"--resolutions 1,a", "'a' is not a number of metres"},
           {"--resolutions 1,1", "1 is given twice"},
           {"--resolutions 1,", "an empty item after the last comma"},
           {"--resolutions 20", "a 100 m view would be 6 cells wide"},
           {"--duration 0", "--duration 0: must lie in [1, 600] s"},
           {"--set grid.no_such_key=1", "grid.no_such_key"}}) {
    const CommandResult r = RunParmg("study --out " + Q(out) + " " + args);
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  // Without gnuplot on PATH: named, with how to install it.
  const CommandResult r = RunParmgAfter("PATH=/nonexistent ", "study --out " + Q(out) + " --duration 1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("gnuplot: not found on PATH"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("apt-get install gnuplot-nox"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // A dataroot that is not one.
  const CommandResult root = RunParmg("study " + Q(dir_ / "nothing") + " --out " + Q(out));
  EXPECT_EQ(root.exit_code, 1);
  EXPECT_NE(root.err.find("no nuScenes tables"), std::string::npos) << root.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace parmg::test
