// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "parmg/core/radar_scan.hpp"
#include "parmg/io/config_file.hpp"

namespace parmg::bench {

/// One radar cycle of the load, with the pose of the vehicle at its own timestamp.
struct LoadScan {
  RadarScan scan;                    ///< Detections in the sensor frame.
  Eigen::Isometry3d world_from_ego;  ///< Vehicle pose at scan.stamp_us.
  Eigen::Isometry3d ego_from_sensor;
};

/// One fused frame: one cycle of every radar, each at its own phase.
struct LoadFrame {
  std::vector<LoadScan> scans;
};

/// What the load looks like.
struct LoadSpec {
  int frames = 100;
  int detections_per_frame = 200;  ///< Spread evenly over the radars.
  double max_range_m = 50.0;
  double half_fov_deg = 55.0;
  double speed_mps = 10.0;
  double yaw_rate_radps = 0.15;  ///< The vehicle turns all the time.
  double dynamic_fraction = 0.1;
  std::uint32_t seed = 1;
};

/// A deterministic synthetic load: the vehicle drives an arc at constant speed and yaw rate; each
/// radar reports detections spread over its field of view (uniform azimuth, uniform range within
/// the ARS 408 near coverage), RCS uniform in [-5, 20] dBsm, some of them moving.
std::vector<LoadFrame> MakeLoad(const std::vector<SensorMount>& mounts, const LoadSpec& spec);

}  // namespace parmg::bench
