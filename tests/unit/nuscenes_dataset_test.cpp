// SPDX-License-Identifier: BSD-3-Clause
// nuScenes tables: a small dataroot written by the test (real radar sweeps as its files).
#include "parmg/io/nuscenes_dataset.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "parmg/core/error.hpp"
#include "parmg/io/radar_pcd.hpp"
#include "temp_dir.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const fs::path kFront = fs::path(PARMG_FIXTURES_DIR) /
                        "nuscenes_radar/RADAR_FRONT/n008-2018-05-21-11-06-59-0400__RADAR_FRONT__1526915243042374.pcd";

class NuScenesTables : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(root_ / "v1.0-mini");
    tables_["log"] = Json::array(
        {{{"token", "log1"}, {"location", "boston-seaport"}}, {{"token", "log2"}, {"location", "singapore-onenorth"}}});
    tables_["scene"] =
        Json::array({{{"token", "sc1"}, {"name", "scene-0001"}, {"description", "turn"}, {"log_token", "log1"}},
                     {{"token", "sc2"}, {"name", "scene-0002"}, {"description", ""}, {"log_token", "log2"}}});
    tables_["sample"] = Json::array({{{"token", "s1"}, {"scene_token", "sc1"}, {"timestamp", 1000000}},
                                     {{"token", "s2"}, {"scene_token", "sc1"}, {"timestamp", 1500000}},
                                     {{"token", "s3"}, {"scene_token", "sc2"}, {"timestamp", 9000000}}});
    tables_["sensor"] = Json::array({{{"token", "se_f"}, {"channel", "RADAR_FRONT"}, {"modality", "radar"}},
                                     {{"token", "se_bl"}, {"channel", "RADAR_BACK_LEFT"}, {"modality", "radar"}},
                                     {{"token", "se_l"}, {"channel", "LIDAR_TOP"}, {"modality", "lidar"}}});
    tables_["calibrated_sensor"] = Json::array(
        {{{"token", "cs_f"}, {"sensor_token", "se_f"}, {"translation", {3.412, 0.0, 0.5}}, {"rotation", {1, 0, 0, 0}}},
         {{"token", "cs_bl"},
          {"sensor_token", "se_bl"},
          {"translation", {-0.562, 0.628, 0.53}},
          {"rotation", {std::cos(M_PI / 2), 0, 0, std::sin(M_PI / 2)}}},  // yaw 180°
         {{"token", "cs_l"}, {"sensor_token", "se_l"}, {"translation", {0.9, 0, 1.8}}, {"rotation", {1, 0, 0, 0}}}});
    Json poses = Json::array();
    Json data = Json::array();
    auto add = [&](const std::string& token, const std::string& sample, const std::string& cs, std::int64_t t, bool key,
                   const std::string& file, double x) {
      poses.push_back(
          {{"token", "ep_" + token}, {"translation", {x, 2.0, 0.0}}, {"rotation", {1, 0, 0, 0}}, {"timestamp", t}});
      data.push_back({{"token", token},
                      {"sample_token", sample},
                      {"ego_pose_token", "ep_" + token},
                      {"calibrated_sensor_token", cs},
                      {"timestamp", t},
                      {"is_key_frame", key},
                      {"filename", file},
                      {"fileformat", "pcd"},
                      {"prev", ""},
                      {"next", ""}});
      if (file.find(".pcd") != std::string::npos) {
        fs::create_directories((root_ / file).parent_path());
        fs::copy_file(kFront, root_ / file, fs::copy_options::overwrite_existing);
      }
    };
    add("sd1", "s1", "cs_f", 1000000, true, "samples/RADAR_FRONT/a__RADAR_FRONT__1000000.pcd", 10.0);
    add("sd2", "s1", "cs_f", 1076923, false, "sweeps/RADAR_FRONT/a__RADAR_FRONT__1076923.pcd", 11.0);
    add("sd3", "s2", "cs_f", 1500000, true, "samples/RADAR_FRONT/a__RADAR_FRONT__1500000.pcd", 15.0);
    add("sd4", "s1", "cs_bl", 1010000, true, "samples/RADAR_BACK_LEFT/a__RADAR_BACK_LEFT__1010000.pcd", 10.1);
    add("sd5", "s1", "cs_l", 1000500, true, "samples/LIDAR_TOP/a__LIDAR_TOP__1000500.pcd.bin", 10.0);
    add("sd6", "s3", "cs_f", 9000000, true, "samples/RADAR_FRONT/b__RADAR_FRONT__9000000.pcd", 90.0);
    tables_["ego_pose"] = poses;
    tables_["sample_data"] = data;
    WriteAll();
  }

  void WriteAll() {
    for (const auto& [name, table] : tables_) std::ofstream(root_ / "v1.0-mini" / (name + ".json")) << table.dump(1);
  }

  void ExpectError(const std::function<void()>& f, const std::string& phrase) {
    try {
      f();
      ADD_FAILURE() << "no error; expected '" << phrase << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    }
  }

  const test::TempDir tmp_{"nusc"};
  const fs::path root_ = tmp_.path();
  std::map<std::string, Json> tables_;
};

TEST_F(NuScenesTables, ScenesAndTheirRadarSweepsInTimeOrder) {
  const NuScenesDataset data(root_);
  EXPECT_EQ(data.SceneNames(), std::vector<std::string>({"scene-0001", "scene-0002"}));
  const NuScenesScene scene = data.Scene("scene-0001");
  EXPECT_EQ(scene.token, "sc1");
  EXPECT_EQ(scene.description, "turn");
  EXPECT_EQ(scene.log_location, "boston-seaport");
  ASSERT_EQ(scene.sweeps.size(), 4U);  // the LiDAR row and the other scene's sweep are not in it
  const std::vector<std::string> order = {"sd1", "sd4", "sd2", "sd3"};
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(scene.sweeps[i].token, order[i]);
  EXPECT_EQ(scene.sweeps[1].channel, "RADAR_BACK_LEFT");
  EXPECT_FALSE(scene.sweeps[2].key_frame);
  EXPECT_TRUE(scene.sweeps[3].key_frame);
  EXPECT_EQ(scene.sweeps[2].stamp_us, 1076923);
  EXPECT_DOUBLE_EQ(scene.sweeps[2].world_from_ego.translation().x(), 11.0);
  EXPECT_DOUBLE_EQ(scene.sweeps[0].ego_from_sensor.translation().x(), 3.412);
  // The back-left radar looks backwards: its x axis is the ego's -x.
  EXPECT_NEAR(scene.sweeps[1].ego_from_sensor.linear()(0, 0), -1.0, 1e-12);
  EXPECT_TRUE(scene.sweeps[0].file.is_absolute());
  EXPECT_EQ(ReadRadarPcd(scene.sweeps[2].file).detections.size(), 125U);
  EXPECT_EQ(data.Scene("scene-0002").sweeps.size(), 1U);
}

TEST_F(NuScenesTables, BadTablesNameTheFileKeyOrToken) {
  ExpectError([&] { (void)NuScenesDataset(root_).Scene("scene-001"); },
              "no scene named 'scene-001' (closest: 'scene-0001')");
  ExpectError([&] { NuScenesDataset data(root_, "v1.0-trainval"); }, "v1.0-trainval: no nuScenes tables");

  tables_["sample_data"][1]["ego_pose_token"] = "nope";
  WriteAll();
  ExpectError([&] { (void)NuScenesDataset(root_).Scene("scene-0001"); },
              "ego_pose.json: no row with token 'nope' (referenced by sample_data 'sd2')");
  SetUp();

  tables_["calibrated_sensor"][0].erase("rotation");
  WriteAll();
  ExpectError([&] { (void)NuScenesDataset(root_).Scene("scene-0001"); },
              "calibrated_sensor.json: row 'cs_f' has no field 'rotation'");
  SetUp();

  tables_["sample_data"][0]["timestamp"] = "soon";
  WriteAll();
  ExpectError([&] { (void)NuScenesDataset(root_).Scene("scene-0001"); },
              "row 'sd1' field 'timestamp' has the wrong type");
  SetUp();

  tables_["sample"].push_back(tables_["sample"][0]);
  WriteAll();
  ExpectError([&] { NuScenesDataset data(root_); }, "sample.json: token 's1' appears twice");
  SetUp();

  fs::remove(root_ / "v1.0-mini/log.json");
  ExpectError([&] { NuScenesDataset data(root_); }, "log.json: table not found");
  SetUp();

  std::ofstream(root_ / "v1.0-mini/scene.json") << "[{\"token\": \"sc1\",";
  ExpectError([&] { NuScenesDataset data(root_); }, "scene.json: not valid JSON");
  SetUp();

  // Found by tests/fuzz (nuscenes_dataset) or with it: nlohmann's exceptions escaped for a
  // description or location that is no text, and get<int64>() cast 1e300 (undefined), read
  // 1.5 as 1 and true as 1; an all-zero rotation became the identity.
  tables_["scene"][0]["description"] = 5;
  WriteAll();
  ExpectError([&] { (void)NuScenesDataset(root_).Scene("scene-0001"); },
              "scene.json: row 'sc1' field 'description' has the wrong type");
  SetUp();
  tables_["log"][0]["location"] = Json::array({"boston"});
  WriteAll();
  ExpectError([&] { (void)NuScenesDataset(root_).Scene("scene-0001"); },
              "log.json: row 'log1' field 'location' has the wrong type");
  SetUp();
  for (const Json& stamp : {Json(1e300), Json(1000000.5), Json(true), Json(18446744073709551615ULL)}) {
    tables_["sample_data"][0]["timestamp"] = stamp;
    WriteAll();
    ExpectError([&] { (void)NuScenesDataset(root_).Scene("scene-0001"); },
                "row 'sd1' field 'timestamp' has the wrong type");
  }
  SetUp();
  tables_["calibrated_sensor"][0]["rotation"] = {0, 0, 0, 0};
  WriteAll();
  ExpectError([&] { (void)NuScenesDataset(root_).Scene("scene-0001"); },
              "calibrated_sensor.json: row 'cs_f': rotation is not a unit quaternion");
  SetUp();
  tables_["calibrated_sensor"][0]["translation"] = {true, false, true};
  WriteAll();
  ExpectError([&] { (void)NuScenesDataset(root_).Scene("scene-0001"); },
              "calibrated_sensor.json: row 'cs_f' field 'translation' has the wrong type");
  SetUp();
  tables_["scene"][0]["log_token"] = "log\n1";  // one line in the message
  WriteAll();
  ExpectError([&] { (void)NuScenesDataset(root_).Scene("scene-0001"); }, "no row with token 'log\\n1'");
  SetUp();

  fs::remove(root_ / "sweeps/RADAR_FRONT/a__RADAR_FRONT__1076923.pcd");
  ExpectError([&] { (void)NuScenesDataset(root_).Scene("scene-0001"); },
              "a__RADAR_FRONT__1076923.pcd: radar sweep of sample_data 'sd2' not found");
}

}  // namespace
}  // namespace parmg
