// SPDX-License-Identifier: BSD-3-Clause
// The nuScenes tables (libparmg/src/io/nuscenes_dataset.cpp). A minimal valid dataroot (two
// scenes, radar and LiDAR rows, the sweep files present); the first byte chooses which of the
// seven tables the rest of the input replaces, and whether a scene that is not there is asked for.
// Every scene is then listed and read.
#include <string>
#include <vector>

#include "fuzz_target.hpp"
#include "parmg/io/nuscenes_dataset.hpp"

namespace {

using parmg::fuzz::Skeleton;

// A sample_data row.
std::string SampleData(const std::string& token, const std::string& sample, const std::string& pose,
                       const std::string& calibration, const std::string& stamp, bool key, const std::string& file) {
  return "{\"token\": \"" + token + "\", \"sample_token\": \"" + sample + "\", \"ego_pose_token\": \"" + pose +
         "\", \"calibrated_sensor_token\": \"" + calibration + "\", \"timestamp\": " + stamp +
         ", \"fileformat\": \"pcd\", \"is_key_frame\": " + (key ? "true" : "false") + ", \"filename\": \"" + file +
         "\", \"prev\": \"\", \"next\": \"\"}";
}

const Skeleton& Dataroot() {
  const std::string front0 = "samples/RADAR_FRONT/fixture0__RADAR_FRONT__1500000000000000.pcd";
  const std::string left0 = "samples/RADAR_BACK_LEFT/fixture0__RADAR_BACK_LEFT__1500000000015000.pcd";
  const std::string front1 = "samples/RADAR_FRONT/fixture0__RADAR_FRONT__1500000000500000.pcd";
  const std::string turn0 = "samples/RADAR_FRONT/fixture1__RADAR_FRONT__1500000100000000.pcd";
  static const Skeleton skeleton(
      parmg::fuzz::ScratchDir("nuscenes_dataset"),
      {
          // The tables first: the selector indexes them.
          {"v1.0-mini/scene.json",
           "[{\"token\": \"scene0\", \"log_token\": \"log0\", \"nbr_samples\": 2, \"first_sample_token\": "
           "\"sample0_0\", \"last_sample_token\": \"sample0_1\", \"name\": \"scene-fixture\", \"description\": "
           "\"two radars\"},\n"
           " {\"token\": \"scene1\", \"log_token\": \"log0\", \"nbr_samples\": 1, \"name\": "
           "\"scene-fixture-turn\"}]\n"},
          {"v1.0-mini/sample.json",
           "[{\"token\": \"sample0_0\", \"timestamp\": 1500000000000000, \"scene_token\": \"scene0\"},\n"
           " {\"token\": \"sample0_1\", \"timestamp\": 1500000000500000, \"scene_token\": \"scene0\"},\n"
           " {\"token\": \"sample1_0\", \"timestamp\": 1500000100000000, \"scene_token\": \"scene1\"}]\n"},
          {"v1.0-mini/sample_data.json",
           "[" +
               SampleData("sd0_RADAR_FRONT_0", "sample0_0", "ego_sd0_RADAR_FRONT_0", "calib_RADAR_FRONT",
                          "1500000000000000", true, front0) +
               ",\n " +
               SampleData("sd0_RADAR_BACK_LEFT_0", "sample0_0", "ego_sd0_RADAR_BACK_LEFT_0", "calib_RADAR_BACK_LEFT",
                          "1500000000015000", true, left0) +
               ",\n " +
               SampleData("sd0_RADAR_FRONT_1", "sample0_1", "ego_sd0_RADAR_FRONT_1", "calib_RADAR_FRONT",
                          "1500000000500000", false, front1) +
               ",\n " +
               SampleData("sd0_LIDAR_TOP_0", "sample0_0", "ego_sd0_LIDAR_TOP_0", "calib_LIDAR_TOP", "1500000000010000",
                          true, "samples/LIDAR_TOP/missing.pcd.bin") +
               ",\n " +
               SampleData("sd1_RADAR_FRONT_0", "sample1_0", "ego_sd1_RADAR_FRONT_0", "calib_RADAR_FRONT",
                          "1500000100000000", true, turn0) +
               "]\n"},
          {"v1.0-mini/ego_pose.json",
           "[{\"token\": \"ego_sd0_RADAR_FRONT_0\", \"timestamp\": 1500000000000000, \"rotation\": [1.0, 0.0, 0.0, "
           "0.0], \"translation\": [0.0, 0.0, 0.0]},\n"
           " {\"token\": \"ego_sd0_RADAR_BACK_LEFT_0\", \"timestamp\": 1500000000015000, \"rotation\": [1.0, 0.0, "
           "0.0, 0.0], \"translation\": [0.06, 0.0, 0.0]},\n"
           " {\"token\": \"ego_sd0_RADAR_FRONT_1\", \"timestamp\": 1500000000500000, \"rotation\": "
           "[0.9987, 0.0, 0.0, 0.0523], \"translation\": [2.0, 0.1, 0.0]},\n"
           " {\"token\": \"ego_sd0_LIDAR_TOP_0\", \"timestamp\": 1500000000010000, \"rotation\": [1, 0, 0, 0], "
           "\"translation\": [0.04, 0, 0]},\n"
           " {\"token\": \"ego_sd1_RADAR_FRONT_0\", \"timestamp\": 1500000100000000, \"rotation\": [0.7071, 0, 0, "
           "0.7071], \"translation\": [100.0, -20.0, 0.0]}]\n"},
          {"v1.0-mini/calibrated_sensor.json",
           "[{\"token\": \"calib_RADAR_FRONT\", \"sensor_token\": \"sensor_RADAR_FRONT\", \"translation\": [3.412, "
           "0.0, 0.5], \"rotation\": [1.0, 0.0, 0.0, 0.0], \"camera_intrinsic\": []},\n"
           " {\"token\": \"calib_RADAR_BACK_LEFT\", \"sensor_token\": \"sensor_RADAR_BACK_LEFT\", \"translation\": "
           "[-0.562, 0.628, 0.53], \"rotation\": [0.052335956242943966, 0.0, 0.0, 0.9986295347545738], "
           "\"camera_intrinsic\": []},\n"
           " {\"token\": \"calib_LIDAR_TOP\", \"sensor_token\": \"sensor_LIDAR_TOP\", \"translation\": [0.9, 0.0, "
           "1.8], \"rotation\": [0.7071, 0, 0, -0.7071], \"camera_intrinsic\": []}]\n"},
          {"v1.0-mini/sensor.json",
           "[{\"token\": \"sensor_RADAR_FRONT\", \"channel\": \"RADAR_FRONT\", \"modality\": \"radar\"},\n"
           " {\"token\": \"sensor_RADAR_BACK_LEFT\", \"channel\": \"RADAR_BACK_LEFT\", \"modality\": \"radar\"},\n"
           " {\"token\": \"sensor_LIDAR_TOP\", \"channel\": \"LIDAR_TOP\", \"modality\": \"lidar\"}]\n"},
          {"v1.0-mini/log.json",
           "[{\"token\": \"log0\", \"logfile\": \"fixture\", \"vehicle\": \"n000\", \"date_captured\": "
           "\"2018-01-01\", \"location\": \"boston-seaport\"}]\n"},
          // The sweeps are only checked to be there; these are the names of the fixture's
          // (tests/fixtures/nuscenes_mini), so that its tables, as seeds, get as far.
          {front0, "not read"},
          {left0, "not read"},
          {front1, "not read"},
          {turn0, "not read"},
          {"samples/RADAR_BACK_LEFT/fixture0__RADAR_BACK_LEFT__1500000000515000.pcd", "not read"},
          {"samples/RADAR_BACK_LEFT/fixture1__RADAR_BACK_LEFT__1500000100015000.pcd", "not read"},
          {"samples/RADAR_BACK_LEFT/fixture1__RADAR_BACK_LEFT__1500000100515000.pcd", "not read"},
          {"samples/RADAR_BACK_RIGHT/fixture0__RADAR_BACK_RIGHT__1500000000030000.pcd", "not read"},
          {"samples/RADAR_BACK_RIGHT/fixture0__RADAR_BACK_RIGHT__1500000000530000.pcd", "not read"},
          {"samples/RADAR_BACK_RIGHT/fixture1__RADAR_BACK_RIGHT__1500000100030000.pcd", "not read"},
          {"samples/RADAR_BACK_RIGHT/fixture1__RADAR_BACK_RIGHT__1500000100530000.pcd", "not read"},
          {"samples/RADAR_FRONT/fixture1__RADAR_FRONT__1500000100500000.pcd", "not read"},
      });
  return skeleton;
}

constexpr std::size_t kTables = 7;

}  // namespace

PARMG_FUZZ_TARGET(nuscenes_dataset) {
  const Skeleton& dataroot = Dataroot();
  const std::uint8_t selector = input.TakeByte();
  const auto replaced = dataroot.Replace(selector % kTables, input.Rest());
  input.ErrorsStartWith(dataroot.root().string());
  const parmg::NuScenesDataset dataset(dataroot.root());
  const std::vector<std::string> names = dataset.SceneNames();
  for (std::size_t i = 0; i < names.size() && i < 4; ++i) {
    const parmg::NuScenesScene scene = dataset.Scene(names[i]);
    using parmg::fuzz::Require;
    for (std::size_t k = 0; k < scene.sweeps.size(); ++k) {
      const parmg::NuScenesSweep& s = scene.sweeps[k];
      Require(k == 0 || scene.sweeps[k - 1].stamp_us <= s.stamp_us, "sweeps in timestamp order");
      Require(s.channel.rfind("RADAR_", 0) == 0, "radar sweeps only");
      Require(s.world_from_ego.matrix().allFinite() && s.ego_from_sensor.matrix().allFinite(), "finite poses");
    }
  }
  if ((selector & 0x80) != 0) (void)dataset.Scene("scene-not-there");
}
