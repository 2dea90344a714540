// SPDX-License-Identifier: BSD-3-Clause
// `parmg bench` as a user runs it: a small run, the JSON document, bad options.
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

}  // namespace
}  // namespace parmg::test
