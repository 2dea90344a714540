// SPDX-License-Identifier: BSD-3-Clause
#include "synthetic_load.hpp"

#include <cmath>
#include <random>

namespace parmg::bench {

std::vector<LoadFrame> MakeLoad(const std::vector<SensorMount>& mounts, const LoadSpec& spec) {
  std::mt19937 rng(spec.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double cycle_s = 1.0 / 13.0;
  const int per_radar = spec.detections_per_frame / std::max<int>(1, static_cast<int>(mounts.size()));
  std::vector<LoadFrame> frames(static_cast<std::size_t>(spec.frames));
  for (int f = 0; f < spec.frames; ++f) {
    for (std::size_t s = 0; s < mounts.size(); ++s) {
      const double t = f * cycle_s + static_cast<double>(s) * 0.015;  // independent phases, 15 ms apart
      const double yaw = spec.yaw_rate_radps * t;
      const double radius = spec.speed_mps / spec.yaw_rate_radps;
      LoadScan ls;
      ls.world_from_ego = Eigen::Isometry3d::Identity();
      ls.world_from_ego.translation() = Eigen::Vector3d(radius * std::sin(yaw), radius * (1.0 - std::cos(yaw)), 0.0);
      ls.world_from_ego.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      ls.ego_from_sensor = mounts[s].ego_from_sensor;
      ls.scan.sensor = mounts[s].name;
      ls.scan.stamp_us = static_cast<std::int64_t>(std::llround(t * 1e6));
      for (int i = 0; i < per_radar; ++i) {
        const double a = (2.0 * unit(rng) - 1.0) * spec.half_fov_deg * M_PI / 180.0;
        const double abs_deg = std::abs(a) * 180.0 / M_PI;
        const double coverage = abs_deg <= 45.0 ? 70.0 : 70.0 - (abs_deg - 45.0) / 15.0 * 50.0;
        const double r = 2.0 + unit(rng) * (std::min(spec.max_range_m, 0.95 * coverage) - 2.0);
        RadarDetection d;
        d.x_m = static_cast<float>(r * std::cos(a));
        d.y_m = static_cast<float>(r * std::sin(a));
        d.rcs_dbsm = static_cast<float>(-5.0 + 25.0 * unit(rng));
        d.dyn_prop = 1;
        d.ambig_state = 3;
        d.invalid_state = 0;
        d.pdh0 = 1;
        d.id = static_cast<std::int16_t>(i);
        if (unit(rng) < spec.dynamic_fraction) {
          d.vx_comp_mps = 4.0F;
          d.dyn_prop = 0;
        }
        ls.scan.detections.push_back(d);
      }
      frames[static_cast<std::size_t>(f)].scans.push_back(std::move(ls));
    }
  }
  return frames;
}

}  // namespace parmg::bench
