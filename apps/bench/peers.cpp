// SPDX-License-Identifier: BSD-3-Clause
// The incumbents on the same detections. Heavy headers (OctoMap, MRPT) stay in this file.
#include "peers.hpp"

#include <chrono>
#include <cmath>

#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/poses/CPose3D.h>
#include <octomap/OcTree.h>

namespace parmg::bench {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

PeerTimes RunOctoMap(const std::vector<LoadFrame>& load, double resolution_m, double max_range_m) {
  PeerTimes out;
  octomap::OcTree tree(resolution_m);
  octomap::Pointcloud cloud;
  for (const LoadFrame& frame : load) {
    const auto start = Clock::now();
    for (const LoadScan& s : frame.scans) {
      const Eigen::Isometry3d world_from_sensor = s.world_from_ego * s.ego_from_sensor;
      cloud.clear();
      for (const RadarDetection& d : s.scan.detections) {
        const Eigen::Vector3d p = world_from_sensor * Eigen::Vector3d(d.x_m, d.y_m, d.z_m);
        cloud.push_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
      }
      const Eigen::Vector3d o = world_from_sensor.translation();
      tree.insertPointCloud(
          cloud, octomap::point3d(static_cast<float>(o.x()), static_cast<float>(o.y()), static_cast<float>(o.z())),
          max_range_m);
    }
    out.frame_s.push_back(Seconds(start, Clock::now()));
  }
  out.cells = tree.getNumLeafNodes();
  out.known_cells = out.cells;
  out.inserted = load.size() * (load.empty() ? 0 : load.front().scans.size());
  return out;
}

PeerTimes RunMrpt(const std::vector<LoadFrame>& load, double resolution_m, double max_range_m) {
  PeerTimes out;
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (const LoadFrame& frame : load) {
    for (const LoadScan& s : frame.scans) {
      x0 = std::min(x0, s.world_from_ego.translation().x());
      x1 = std::max(x1, s.world_from_ego.translation().x());
      y0 = std::min(y0, s.world_from_ego.translation().y());
      y1 = std::max(y1, s.world_from_ego.translation().y());
    }
  }
  const double margin = max_range_m + 5.0;
  mrpt::maps::COccupancyGridMap2D grid(static_cast<float>(x0 - margin), static_cast<float>(x1 + margin),
                                       static_cast<float>(y0 - margin), static_cast<float>(y1 + margin),
                                       static_cast<float>(resolution_m));
  grid.insertionOptions.maxDistanceInsertion = static_cast<float>(max_range_m);
  grid.insertionOptions.considerInvalidRangesAsFreeSpace = false;

  constexpr double kRayStepDeg = 0.5;
  constexpr double kApertureDeg = 120.0;
  const auto rays = static_cast<std::size_t>(kApertureDeg / kRayStepDeg) + 1;
  mrpt::obs::CObservation2DRangeScan obs;
  obs.aperture = static_cast<float>(kApertureDeg * M_PI / 180.0);
  obs.rightToLeft = true;
  obs.maxRange = static_cast<float>(max_range_m);
  for (const LoadFrame& frame : load) {
    const auto start = Clock::now();
    for (const LoadScan& s : frame.scans) {
      obs.resizeScan(rays);
      for (std::size_t i = 0; i < rays; ++i) {
        obs.setScanRange(i, 0.0F);
        obs.setScanRangeValidity(i, false);
      }
      for (const RadarDetection& d : s.scan.detections) {
        const double a = std::atan2(d.y_m, d.x_m) * 180.0 / M_PI;
        const double index = std::round((a + kApertureDeg / 2.0) / kRayStepDeg);
        if (index < 0.0 || index >= static_cast<double>(rays)) continue;
        const auto i = static_cast<std::size_t>(index);
        const auto r = static_cast<float>(std::hypot(d.x_m, d.y_m));
        if (!obs.getScanRangeValidity(i) || r < obs.getScanRange(i)) {
          obs.setScanRange(i, r);
          obs.setScanRangeValidity(i, true);
        }
      }
      const Eigen::Isometry3d& m = s.ego_from_sensor;
      obs.sensorPose = mrpt::poses::CPose3D(m.translation().x(), m.translation().y(), m.translation().z(),
                                            std::atan2(m.linear()(1, 0), m.linear()(0, 0)), 0.0, 0.0);
      const Eigen::Isometry3d& e = s.world_from_ego;
      const mrpt::poses::CPose3D robot(e.translation().x(), e.translation().y(), 0.0,
                                       std::atan2(e.linear()(1, 0), e.linear()(0, 0)), 0.0, 0.0);
      if (grid.insertObservation(obs, robot)) ++out.inserted;
    }
    out.frame_s.push_back(Seconds(start, Clock::now()));
  }
  out.cells = static_cast<std::size_t>(grid.getSizeX()) * grid.getSizeY();
  for (unsigned y = 0; y < grid.getSizeY(); ++y) {
    for (unsigned x = 0; x < grid.getSizeX(); ++x) out.known_cells += grid.getCell(x, y) != 0.5F;
  }
  return out;
}

}  // namespace parmg::bench
