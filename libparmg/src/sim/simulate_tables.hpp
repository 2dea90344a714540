// SPDX-License-Identifier: BSD-3-Clause
// Internal to parmg_sim: what the three parts of the dataset writer share. simulate.cpp checks
// the options, writes the tables common to all scenes and, last, every table; simulate_scene.cpp
// simulates one scene's sweeps and fills its log, calibration, sample, scene, sample_data and
// ego_pose rows; scene_truth.cpp adds its annotations and writes its ground truth.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "parmg/sim/simulate.hpp"

namespace parmg::sim::detail {

using Json = nlohmann::ordered_json;

std::uint64_t SplitMix(std::uint64_t x);

// A nuScenes-style 32-hex-digit token, a pure function of its parts.
std::string Token(std::uint64_t seed, const std::string& parts);

// The tokens of one scene: Token(seed, "<scene name>/<what>").
struct SceneTokens {
  std::uint64_t seed;
  std::string scene_name;
  std::string operator()(const std::string& what) const { return Token(seed, scene_name + "/" + what); }
};

inline Json Quaternion(const Eigen::Quaterniond& q) {
  return Json::array({q.w(), q.x(), q.y(), q.z()});
}
inline Json Vec3(const Eigen::Vector3d& v) {
  return Json::array({v.x(), v.y(), v.z()});
}

// A mount on the ego: position and yaw about z (degrees).
Eigen::Isometry3d Mount(double x, double y, double z, double yaw_deg);

// The tables shared by every scene, and those that grow per scene.
struct Tables {
  Json category = Json::array(), attribute = Json::array(), visibility = Json::array(), instance = Json::array();
  Json sensor = Json::array(), calibrated_sensor = Json::array(), ego_pose = Json::array(), log = Json::array();
  Json scene = Json::array(), sample = Json::array(), sample_data = Json::array(), sample_annotation = Json::array();
  Json map = Json::array();
  std::map<std::string, std::string> category_token, attribute_token, sensor_token;
};

struct SweepRecord {
  std::string channel;
  std::int64_t stamp_us;
  std::string token;
  std::string filename;  // relative to the dataroot, set once key frames are known
  bool key_frame = false;
  std::size_t sample = 0;  // index of the nearest sample
  Eigen::Isometry3d world_from_ego;
  std::vector<RadarDetection> radar;  // kept until written
  std::vector<ClusterTruth> truth;
  std::vector<float> lidar;
  std::vector<std::int32_t> lidar_hits;
  std::vector<Box> boxes;  // the world at this time (key-frame candidates only)
};

// Simulates scene k (its seed from options.seed and k), writes its sweeps and ground truth and
// adds its rows to 'tables'.
SimulatedScene SimulateScene(const SimulateOptions& opt, int k, Tables& tables);

// The sample_annotation and instance rows of a scene: every car and pedestrian within
// annotation_range_m of the ego at each sample, with the LiDAR and radar points of the key frames
// ('sweeps') on it. Returns the number of annotations.
std::size_t AddAnnotations(const SimulateOptions& opt, const World& world, std::int64_t t0,
                           const std::vector<std::int64_t>& sample_stamps,
                           const std::vector<std::string>& sample_tokens, const std::vector<SweepRecord>& sweeps,
                           const SceneTokens& token, Tables& tables);

// Writes the scene's ground truth: the static raster around the drive and the moving boxes at 20 Hz.
void WriteSceneGroundTruth(const SimulateOptions& opt, const World& world, std::int64_t t0, std::int64_t duration_us,
                           const SceneTokens& token, const std::string& scene_name);

}  // namespace parmg::sim::detail
