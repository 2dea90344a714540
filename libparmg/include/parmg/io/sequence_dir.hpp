// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "parmg/core/radar_scan.hpp"

namespace parmg {

/// A radar of a sequence directory (`sequence.yaml`), mounted in the ego frame.
struct SequenceSensor {
  std::string name;
  Eigen::Isometry3d ego_from_sensor = Eigen::Isometry3d::Identity();
  std::string model;  ///< Sensor-model plugin name; empty: the config's model.
};

/// One radar cycle: the detections sharing (timestamp_us, sensor), and the ego pose interpolated
/// at that time.
struct SequenceScan {
  RadarScan scan;
  Eigen::Isometry3d world_from_ego = Eigen::Isometry3d::Identity();
};

/// A plain sequence directory (FORMATS.md): sequence.yaml, ego_poses.csv, detections.csv.
struct Sequence {
  std::string name;
  std::vector<SequenceSensor> sensors;
  std::vector<SequenceScan> scans;         ///< In timestamp order (ties by sensor order).
  std::vector<std::string> extra_columns;  ///< detections.csv columns beyond the known ones.
};

/// Reads a sequence directory. Ego poses are interpolated at each cycle's timestamp with MRPT's
/// CPose3DInterpolator (linear position, SLERP rotation). Quality columns that are absent take
/// values that pass the default filters (invalid_state 0, ambig_state 3, dyn_prop 1).
/// Throws InputError naming the file, line and column or key: a missing file or required column,
/// a value that is not a number, ego-pose timestamps that do not increase, a sensor not in
/// sequence.yaml, a cycle outside the pose range (no extrapolation), an unknown YAML key.
Sequence LoadSequenceDir(const std::filesystem::path& dir);

}  // namespace parmg
