// SPDX-License-Identifier: BSD-3-Clause
// `parmg inspect` and `parmg demo` run as a user would run them.
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "files.hpp"
#include "temp_dir.hpp"

namespace parmg::test {
namespace {

namespace fs = std::filesystem;

const fs::path kFixtures = fs::path(PARMG_FIXTURES_DIR) / "nuscenes_radar";

struct Sweep {
  fs::path path;
  const char* channel;
  std::int64_t stamp_us;
  int kept_quality;
  int kept_range;
};

const Sweep kSweeps[] = {
    {kFixtures / "RADAR_BACK_LEFT/n015-2018-07-25-16-15-50+0800__RADAR_BACK_LEFT__1532506682462345.pcd",
     "RADAR_BACK_LEFT", 1532506682462345, 70, 42},
    {kFixtures / "RADAR_BACK_RIGHT/n008-2018-08-01-15-34-25-0400__RADAR_BACK_RIGHT__1533152711219287.pcd",
     "RADAR_BACK_RIGHT", 1533152711219287, 69, 25},
    {kFixtures / "RADAR_FRONT/n008-2018-05-21-11-06-59-0400__RADAR_FRONT__1526915243042374.pcd", "RADAR_FRONT",
     1526915243042374, 56, 18},
};

TEST(CliInspect, JsonReportsTheFiguresOfEachRealSweep) {
  for (const Sweep& sweep : kSweeps) {
    const CommandResult r = RunParmg("inspect --json " + ShellQuote(sweep.path.string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["schema"], "parmg.inspect/1");
    EXPECT_EQ(j["file"], sweep.path.string());
    EXPECT_EQ(j["file_bytes"], 9471);
    EXPECT_EQ(j["nuscenes"]["channel"], sweep.channel);
    EXPECT_EQ(j["nuscenes"]["timestamp_us"], sweep.stamp_us);
    EXPECT_EQ(j["header"]["version"], "0.7");
    EXPECT_EQ(j["header"]["data"], "binary");
    EXPECT_EQ(j["header"]["points"], 125);
    EXPECT_EQ(j["header"]["header_bytes"], 370);
    EXPECT_EQ(j["header"]["point_step_bytes"], 43);
    EXPECT_EQ(j["header"]["fields"].size(), 18U);
    EXPECT_EQ(j["header"]["fields"][4], nlohmann::json({{"name", "id"}, {"size", 2}, {"type", "I"}, {"count", 1}}));
    EXPECT_EQ(j["trailing_bytes"], 3726);
    EXPECT_EQ(j["trailing_bytes_all_zero"], true);
    EXPECT_EQ(j["points"], 125);
    EXPECT_EQ(j["kept_by_quality_filters"], sweep.kept_quality);
    EXPECT_EQ(j["kept_by_quality_filters_and_range"], sweep.kept_range);
    EXPECT_EQ(j["filter"]["max_range_m"], 50.0);
    // Rejection reasons add up to what the filters dropped.
    int rejected = 0;
    for (const auto& [reason, count] : j["rejected"].items()) rejected += count.get<int>();
    EXPECT_EQ(rejected, 125 - sweep.kept_range);
    EXPECT_EQ(j["field_ranges"].size(), 18U);
    EXPECT_EQ(j["field_ranges"][2], nlohmann::json({{"name", "z"}, {"min", 0.0}, {"max", 0.0}}));
    EXPECT_EQ(j["first_point"]["id"], 0);
  }
}

TEST(CliInspect, JsonValuesOfTheFrontSweep) {
  const CommandResult r = RunParmg("inspect --json " + ShellQuote(kSweeps[2].path.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  // Shortest decimals of the float32 values, as a reader of the JSON expects them.
  EXPECT_EQ(j["first_point"]["x"], 2.2);
  EXPECT_EQ(j["first_point"]["y"], -2.5);
  EXPECT_EQ(j["first_point"]["rcs"], -4.5);
  EXPECT_EQ(j["first_point"]["invalid_state"], 10);
  EXPECT_EQ(j["first_point"]["vx_comp"], 0.0016725226);
  EXPECT_EQ(j["field_ranges"][0], nlohmann::json({{"name", "x"}, {"min", 2.2}, {"max", 220.2}}));
  EXPECT_EQ(j["field_ranges"][4], nlohmann::json({{"name", "id"}, {"min", 0}, {"max", 124}}));
}

TEST(CliInspect, FilterOptionsChangeTheCounts) {
  const std::string front = ShellQuote(kSweeps[2].path.string());
  nlohmann::json j =
      nlohmann::json::parse(RunParmg("inspect --json --no-quality-filters --max-range 1000 " + front).out);
  EXPECT_EQ(j["kept_by_quality_filters"], 125);
  EXPECT_EQ(j["kept_by_quality_filters_and_range"], 125);
  EXPECT_EQ(j["filter"]["quality_filters_enabled"], false);
  j = nlohmann::json::parse(RunParmg("inspect --json --ambig-states 0,1,2,3 --invalid-states 0 " + front).out);
  EXPECT_EQ(j["filter"]["ambig_states"], nlohmann::json({0, 1, 2, 3}));
  EXPECT_GE(j["kept_by_quality_filters"].get<int>(), 56);
}

TEST(CliInspect, TextReportForPeople) {
  const CommandResult r = RunParmg("inspect " + ShellQuote(kSweeps[0].path.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("channel RADAR_BACK_LEFT"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("POINTS 125"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("70 by the quality filters; 42 of them within 50 m"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("3726 bytes after the point block, all zero"), std::string::npos) << r.out;
}

TEST(CliInspect, BadInputIsOneLineNamingTheFileAndExitsNonZero) {
  const TempDir dir("cli_bad");
  fs::create_directories(dir / "folder.pcd");
  std::ofstream(dir / "empty.pcd").close();
  std::ofstream(dir / "cut.pcd", std::ios::binary) << Slurp(kSweeps[2].path).substr(0, 800);
  for (const auto& [name, phrase] :
       std::vector<std::pair<std::string, std::string>>{{"folder.pcd", "is a directory"},
                                                        {"empty.pcd", "is empty"},
                                                        {"cut.pcd", "needs 5375 data bytes"},
                                                        {"missing.pcd", "no such file"}}) {
    const std::string path = (dir / name).string();
    const CommandResult r = RunParmg("inspect --json " + ShellQuote(path));
    EXPECT_EQ(r.exit_code, 1) << name;
    EXPECT_EQ(r.out, "") << name;
    EXPECT_EQ(r.err.rfind("parmg: error: " + path + ": ", 0), 0U) << r.err;
    EXPECT_NE(r.err.find(phrase), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  // One bad file among good ones: the good ones are still reported, the exit code says one failed.
  const CommandResult r = RunParmg("inspect --json " + ShellQuote((dir / "empty.pcd").string()) + " " +
                                   ShellQuote(kSweeps[0].path.string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(nlohmann::json::parse(r.out)["points"], 125);
}

TEST(CliInspect, BadOptionsAreRejected) {
  const std::string front = ShellQuote(kSweeps[2].path.string());
  CommandResult r = RunParmg("inspect --max-range -5 " + front);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("filter.max_range_m"), std::string::npos) << r.err;
  r = RunParmg("inspect --dyn-props 1,999 " + front);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("999"), std::string::npos) << r.err;
  r = RunParmg("inspect");
  EXPECT_NE(r.exit_code, 0);
  r = RunParmg("frobnicate");
  EXPECT_NE(r.exit_code, 0);
}

}  // namespace
}  // namespace parmg::test
