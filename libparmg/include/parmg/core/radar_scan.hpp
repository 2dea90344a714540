// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace parmg {

/// One radar detection (cluster) in the sensor frame: x forward, y left, z up.
/// Field names follow the nuScenes radar PCD fields; units are in the names.
struct RadarDetection {
  float x_m = 0.0F;
  float y_m = 0.0F;
  float z_m = 0.0F;
  std::int8_t dyn_prop = 0;  ///< ARS 408 dynamic property (0 moving ... 7 stopped).
  std::int16_t id = 0;       ///< Cluster id within the cycle.
  float rcs_dbsm = 0.0F;     ///< Radar cross-section in dBsm.
  float vx_mps = 0.0F;       ///< Radial-speed-derived velocity, x, not ego-compensated.
  float vy_mps = 0.0F;
  float vx_comp_mps = 0.0F;  ///< Velocity compensated for ego motion, x.
  float vy_comp_mps = 0.0F;
  std::int8_t is_quality_valid = 0;
  std::int8_t ambig_state = 0;  ///< Doppler ambiguity state (3 = unambiguous).
  std::int8_t x_rms = 0;        ///< Coded standard deviation of x (ARS 408 table).
  std::int8_t y_rms = 0;
  std::int8_t invalid_state = 0;  ///< Cluster validity (0 = valid).
  std::int8_t pdh0 = 0;           ///< False-alarm probability class (1 <25 % ... 7 100 %).
  std::int8_t vx_rms = 0;
  std::int8_t vy_rms = 0;
};

/// One cycle of one radar: its detections, when they were taken and where the sensor was.
struct RadarScan {
  std::string sensor;         ///< Channel name, e.g. "RADAR_FRONT".
  std::int64_t stamp_us = 0;  ///< Cycle timestamp in microseconds.
  Eigen::Isometry3d world_from_sensor = Eigen::Isometry3d::Identity();
  std::vector<RadarDetection> detections;
};

}  // namespace parmg
