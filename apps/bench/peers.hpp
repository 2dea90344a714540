// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <vector>

#include "synthetic_load.hpp"

namespace parmg::bench {

/// Per-frame integration times (seconds) of a peer mapper on the same load.
struct PeerTimes {
  std::vector<double> frame_s;
  std::size_t cells = 0;        ///< Size of the peer's map at the end (leaf nodes or grid cells).
  std::size_t known_cells = 0;  ///< Cells whose probability is not 0.5 at the end.
  std::size_t inserted = 0;     ///< Scans the peer accepted.
};

/// OctoMap: one OcTree at 'resolution_m'; each scan's detections inserted with insertPointCloud
/// from the sensor's origin (rays cast to every point, endpoints occupied).
PeerTimes RunOctoMap(const std::vector<LoadFrame>& load, double resolution_m, double max_range_m);

/// MRPT: one COccupancyGridMap2D at 'resolution_m' covering the drive; each scan inserted as a
/// CObservation2DRangeScan over the radar's field of view (one ray per 0.5°, a ray per detection).
PeerTimes RunMrpt(const std::vector<LoadFrame>& load, double resolution_m, double max_range_m);

}  // namespace parmg::bench
