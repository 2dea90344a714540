// SPDX-License-Identifier: BSD-3-Clause
// `parmg bench` as a user runs it: a small run, the JSON document, bad options.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"

namespace parmg::test {
namespace {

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
                            "coverage", "iou_occupied", "iou_free", "miou", "roc_auc"}) {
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

}  // namespace
}  // namespace parmg::test
