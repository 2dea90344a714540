// SPDX-License-Identifier: BSD-3-Clause
// Helpers for the engine tests: the reference model through the plugin ABI, poses, detections.
#pragma once

#include <cmath>
#include <initializer_list>
#include <map>
#include <memory>
#include <string>
#include <utility>

#include "parmg/core/rules.hpp"
#include "parmg/mapping/mapper.hpp"
#include "parmg/model/plugin_loader.hpp"

namespace parmg::test {

/// The reference radar ISM, loaded from its plugin exactly as the application does.
inline std::shared_ptr<const SensorModel> RadarIsm(
    std::initializer_list<std::pair<const char*, std::vector<double>>> numbers = {},
    std::initializer_list<std::pair<const char*, std::string>> strings = {}) {
  ModelParams params("params");
  for (const auto& [k, v] : numbers) params.SetNumbers(k, v);
  for (const auto& [k, v] : strings) params.SetString(k, v);
  return CreateModel(LoadPluginByName("radar_ism"), params);
}

/// A model with a constant, round-numbered accuracy and a wide field of view, for hand-computed cases.
inline std::shared_ptr<const SensorModel> SimpleIsm(double sigma_range_m, double sigma_azimuth_deg,
                                                    double penetration = 1.0, double half_fov_deg = 80.0) {
  return RadarIsm({{"sigma_range_near_m", {sigma_range_m}},
                   {"sigma_azimuth_near_at_deg", {0.0}},
                   {"sigma_azimuth_near_deg", {sigma_azimuth_deg}},
                   {"near_half_fov_deg", {half_fov_deg}},
                   {"near_range_at_deg", {0.0}},
                   {"near_range_m", {100.0}},
                   {"far_half_fov_deg", {1.0}},
                   {"far_range_m", {100.0}},
                   {"penetration", {penetration}}});
}

inline Eigen::Isometry3d Pose2D(double x, double y, double yaw_rad, double z = 0.0) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(x, y, z);
  pose.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

/// A valid static detection at (range, azimuth) in the sensor frame.
inline RadarDetection Polar(double range_m, double azimuth_rad, float rcs_dbsm = 0.0F) {
  RadarDetection d;
  d.x_m = static_cast<float>(range_m * std::cos(azimuth_rad));
  d.y_m = static_cast<float>(range_m * std::sin(azimuth_rad));
  d.rcs_dbsm = rcs_dbsm;
  d.dyn_prop = 1;
  d.ambig_state = 3;
  d.invalid_state = 0;
  d.pdh0 = 1;
  return d;
}

inline RadarScan Scan(const std::string& sensor, std::int64_t stamp_us, std::vector<RadarDetection> detections) {
  RadarScan scan;
  scan.sensor = sensor;
  scan.stamp_us = stamp_us;
  scan.detections = std::move(detections);
  return scan;
}

/// A mapper config with the reference view on the ego origin and no range gate to speak of.
inline MapperConfig TestConfig(double resolution_m, double edge_m) {
  MapperConfig c;
  c.resolution_m = resolution_m;
  c.edge_m = edge_m;
  c.reference_view_in_ego = Eigen::Vector3d::Zero();
  c.filter.max_range_m = 200.0;
  return c;
}

/// Log-odds of world point (x, y) as the ego view combines the layers; 0 outside the window.
inline float LogOddsAt(const Mapper& mapper, double x_m, double y_m) {
  const ScrollingLayers& l = mapper.layers();
  const auto gx = static_cast<std::int64_t>(std::floor(x_m / l.resolution_m()));
  const auto gy = static_cast<std::int64_t>(std::floor(y_m / l.resolution_m()));
  if (!l.Contains(gx, gy)) return 0.0F;
  const std::size_t slot = l.Slot(gx, gy);
  const float s = l.static_layer()[slot], d = l.dynamic_layer()[slot];
  return d > s && d > 0.0F ? d : s;  // the output rule of the ego view
}

inline float StaticAt(const Mapper& mapper, double x_m, double y_m) {
  const ScrollingLayers& l = mapper.layers();
  const auto gx = static_cast<std::int64_t>(std::floor(x_m / l.resolution_m()));
  const auto gy = static_cast<std::int64_t>(std::floor(y_m / l.resolution_m()));
  return l.Contains(gx, gy) ? l.static_layer()[l.Slot(gx, gy)] : 0.0F;
}

inline float DynamicAt(const Mapper& mapper, double x_m, double y_m) {
  const ScrollingLayers& l = mapper.layers();
  const auto gx = static_cast<std::int64_t>(std::floor(x_m / l.resolution_m()));
  const auto gy = static_cast<std::int64_t>(std::floor(y_m / l.resolution_m()));
  return l.Contains(gx, gy) ? l.dynamic_layer()[l.Slot(gx, gy)] : 0.0F;
}

}  // namespace parmg::test
