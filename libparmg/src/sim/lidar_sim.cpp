// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/sim/lidar_sim.hpp"

#include <algorithm>
#include <cmath>

namespace parmg::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

double Intensity(ObjectClass c) {
  switch (c) {
    case ObjectClass::kBuilding:
      return 35.0;
    case ObjectClass::kParkedCar:
    case ObjectClass::kCar:
      return 60.0;
    case ObjectClass::kPole:
      return 80.0;
    case ObjectClass::kGuardrail:
      return 90.0;
    case ObjectClass::kPedestrian:
      return 25.0;
  }
  return 10.0;
}

struct Hit {
  double t_in, t_out;
  std::size_t box;
};

}  // namespace

void SimulateLidarSweep(const LidarSimConfig& cfg, const std::vector<Box>& boxes,
                        const Eigen::Isometry3d& world_from_sensor, const Box& ego, std::mt19937_64& rng,
                        std::vector<float>& out, std::vector<std::int32_t>& hit_box) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  out.clear();
  hit_box.clear();
  const Eigen::Vector3d origin = world_from_sensor.translation();
  const Eigen::Vector2d o = origin.head<2>();
  const double h = origin.z();
  const Eigen::Isometry3d sensor_from_world = world_from_sensor.inverse();

  // Boxes in reach, with their azimuth extent.
  struct Near {
    std::size_t box;
    double a0, a1;
  };
  std::vector<Near> near;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const Box& b = boxes[i];
    const double radius = std::hypot(b.half_length_m, b.half_width_m);
    const double dc = (b.center - o).norm();
    if (dc - radius > cfg.max_range_m) continue;
    if (dc <= radius + 0.01) {
      near.push_back(Near{i, -M_PI, 3 * M_PI});
      continue;
    }
    double a0 = 0, a1 = 0;
    AngularExtent(b, o, a0, a1);
    near.push_back(Near{i, a0, a1});
  }

  const int columns = static_cast<int>(std::lround(360.0 / cfg.azimuth_step_deg));
  const double yaw0 = std::atan2(world_from_sensor.linear()(1, 0), world_from_sensor.linear()(0, 0));
  std::vector<Hit> hits;
  for (int col = 0; col < columns; ++col) {
    const double az = yaw0 + col * cfg.azimuth_step_deg * kDeg;
    const Eigen::Vector2d d(std::cos(az), std::sin(az));
    hits.clear();
    for (const Near& n : near) {
      const double rel = std::remainder(az - n.a0, 2 * M_PI);
      if (n.a1 - n.a0 < 2 * M_PI && (rel < -1e-9 || rel > n.a1 - n.a0 + 1e-9)) continue;
      double t0 = 0, t1 = 0;
      if (RayFootprint(o, d, boxes[n.box], t0, t1)) hits.push_back(Hit{t0, t1, n.box});
    }
    std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.t_in < b.t_in; });
    double ego_t0 = 0, ego_t1 = 0;
    const bool over_ego = RayFootprint(o, d, ego, ego_t0, ego_t1);
    for (int ring = 0; ring < cfg.beams; ++ring) {
      const double elev =
          (cfg.elevation_min_deg + (cfg.elevation_max_deg - cfg.elevation_min_deg) * ring / (cfg.beams - 1)) * kDeg;
      const double slope = std::tan(elev);
      // The first surface along the ray: a box's side, top or bottom, or the ground.
      double t_hit = slope < 0.0 ? h / -slope : 1e18;
      std::int32_t which = -1;
      for (const Hit& hit : hits) {
        if (hit.t_in >= t_hit) break;
        const Box& b = boxes[hit.box];
        const double z0 = h + hit.t_in * slope, z1 = h + hit.t_out * slope;
        double t = -1.0;
        if (z0 >= b.z_min_m && z0 <= b.z_max_m) {
          t = hit.t_in;
        } else if (z0 > b.z_max_m && z1 <= b.z_max_m) {
          t = (b.z_max_m - h) / slope;
        } else if (z0 < b.z_min_m && z1 >= b.z_min_m) {
          t = (b.z_min_m - h) / slope;
        }
        if (t >= 0.0 && t < t_hit) {
          t_hit = t;
          which = static_cast<std::int32_t>(hit.box);
          break;
        }
      }
      if (over_ego && t_hit <= ego_t1) continue;
      const double range = t_hit / std::cos(elev);
      if (range < cfg.min_range_m || range > cfg.max_range_m || u01(rng) < cfg.dropout) continue;
      const double noisy = range + cfg.range_noise_m * gauss(rng);
      const double horizontal = noisy * std::cos(elev);
      const Eigen::Vector3d world(o.x() + horizontal * d.x(), o.y() + horizontal * d.y(), h + noisy * std::sin(elev));
      const Eigen::Vector3d p = sensor_from_world * world;
      const double base = which < 0 ? 12.0 : Intensity(boxes[static_cast<std::size_t>(which)].cls);
      const double intensity =
          std::clamp(std::round(base * (0.7 + 0.6 * u01(rng)) * std::exp(-range / 80.0)), 0.0, 255.0);
      out.push_back(static_cast<float>(p.x()));
      out.push_back(static_cast<float>(p.y()));
      out.push_back(static_cast<float>(p.z()));
      out.push_back(static_cast<float>(intensity));
      out.push_back(static_cast<float>(ring));
      hit_box.push_back(which);
    }
  }
}

}  // namespace parmg::sim
