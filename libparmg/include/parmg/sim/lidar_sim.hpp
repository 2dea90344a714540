// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "parmg/sim/world.hpp"

namespace parmg::sim {

/// A 32-beam spinning LiDAR like the Velodyne HDL-32E of nuScenes' LIDAR_TOP.
struct LidarSimConfig {
  double rate_hz = 20.0;  ///< nuScenes LIDAR_TOP
  int beams = 32;
  double elevation_min_deg = -30.67;  ///< HDL-32E: +10.67 ... -30.67°, 1.33° apart
  double elevation_max_deg = 10.67;
  double azimuth_step_deg = 0.33;  ///< ~1090 firings per turn at 20 Hz
  double min_range_m = 1.0;
  double max_range_m = 70.0;
  double range_noise_m = 0.02;
  double dropout = 0.03;  ///< returns lost at random
};

/// One sweep: points in the sensor frame as nuScenes stores them (float32 x, y, z, intensity,
/// ring index), appended to 'out' five floats per point; 'hit_box' gets the index of the box each
/// point hit (-1 for the ground). Rays that would hit the ego vehicle (its footprint, given in
/// the world frame) return nothing.
void SimulateLidarSweep(const LidarSimConfig& config, const std::vector<Box>& boxes,
                        const Eigen::Isometry3d& world_from_sensor, const Box& ego_footprint, std::mt19937_64& rng,
                        std::vector<float>& out, std::vector<std::int32_t>& hit_box);

}  // namespace parmg::sim
