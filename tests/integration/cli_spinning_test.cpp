// SPDX-License-Identifier: BSD-3-Clause
// parmg map on a spinning-radar folder as it ships (three real Oxford scans), and a damaged one.
#include <filesystem>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "files.hpp"
#include "temp_dir.hpp"

namespace parmg::test {
namespace {

namespace fs = std::filesystem;

const fs::path kOxford = fs::path(PARMG_FIXTURES_DIR) / "oxford_polar_mini";

TEST(CliSpinning, AnOxfordFolderMapsEverySectorOfEverySweep) {
  const TempDir out("spinning", TempDir::Create::kNo);
  const CommandResult r =
      RunParmg("map " + ShellQuote(kOxford.string()) + " --config navtech --out " + ShellQuote(out.path().string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path scene = out / "oxford_polar_mini";
  const nlohmann::json s = nlohmann::json::parse(Slurp(scene / "summary.json"));
  // 400 azimuths of 0.9° a sweep in 16 sectors of 22.5°: every sector has 25, three sweeps.
  EXPECT_EQ(s["counts"]["scans"], 48);
  EXPECT_EQ(s["counts"]["sensors"], 16);
  EXPECT_GT(s["counts"]["points_in"].get<int>(), 0);
  // k-strongest keeps at most 12 peaks an azimuth: 3 · 400 · 12.
  EXPECT_LE(s["counts"]["points_in"].get<int>(), 3 * 400 * 12);
  std::istringstream csv(Slurp(scene / "metrics.csv"));
  std::string line;
  int rows = 0;
  std::getline(csv, line);
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 48);
  EXPECT_TRUE(fs::is_regular_file(scene / "final.npy"));
  EXPECT_TRUE(fs::is_regular_file(scene / "final.ot"));
}

TEST(CliSpinning, AFolderWithoutALidarStreamIsMappedAndNotScoredSayingWhy) {
  const TempDir out("spinning_lidar", TempDir::Create::kNo);
  const CommandResult r = RunParmg("map " + ShellQuote(kOxford.string()) +
                                   " --config navtech --reference lidar --out " + ShellQuote(out.path().string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("scene oxford_polar_mini: no LiDAR stream (velo_lidar.txt)"), std::string::npos) << r.err;
  const nlohmann::json s = nlohmann::json::parse(Slurp(out / "oxford_polar_mini" / "summary.json"));
  EXPECT_EQ(s["accuracy"]["reference"], "lidar");
  EXPECT_EQ(s["accuracy"]["not_scored"], "no LiDAR stream (velo_lidar.txt)");
}

TEST(CliSpinning, ReferenceRadarScoresAgainstTheScansOwnStrongReturns) {
  const TempDir out("spinning_radar_ref", TempDir::Create::kNo);
  const CommandResult r = RunParmg("map " + ShellQuote(kOxford.string()) +
                                   " --config navtech --reference radar --out " + ShellQuote(out.path().string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json a = nlohmann::json::parse(Slurp(out / "oxford_polar_mini" / "summary.json"))["accuracy"];
  EXPECT_EQ(a["reference"], "radar_scan");
  EXPECT_GT(a["frames_scored"].get<int>(), 0);
  // Every emitted frame is scored against a reference of its own sweep: surfaces and free cells exist.
  EXPECT_GT(a["final"]["visible_surface"].get<int>(), 0);
  EXPECT_GT(a["final"]["visible_free"].get<int>(), a["final"]["visible_surface"].get<int>());
  // Not a spinning-radar folder: refused before anything is mapped.
  const CommandResult bad = RunParmg("map " + ShellQuote((fs::path(PARMG_FIXTURES_DIR) / "sequence_street").string()) +
                                     " --reference radar --out " + ShellQuote((out / "bad").string()));
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--reference radar needs a spinning-radar folder"), std::string::npos) << bad.err;
}

TEST(CliSpinning, ADamagedScanFailsItsFolderNamingTheFileAndLeavesNothing) {
  const TempDir tmp("spinning_bad");
  const fs::path copy = tmp / "drive";
  fs::copy(kOxford, copy, fs::copy_options::recursive);
  const fs::path png = copy / "radar" / "1547131046606586.png";
  fs::resize_file(png, fs::file_size(png) / 2);
  const CommandResult r =
      RunParmg("map " + ShellQuote(copy.string()) + " --config navtech --out " + ShellQuote((tmp / "out").string()));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find(png.string() + ": not a readable PNG (truncated or damaged)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "out" / "drive" / "final.npy"));
}

}  // namespace
}  // namespace parmg::test
