// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/sim/street_scene.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace parmg::sim {
namespace {

// The road centre line, sampled every kStep metres of arc length.
struct Path {
  static constexpr double kStep = 0.1;
  std::vector<Eigen::Vector3d> points;          // x, y, yaw
  std::vector<std::pair<double, double>> arcs;  // [s0, s1] of the turns
  std::vector<std::pair<double, double>> straights;

  [[nodiscard]] double length() const { return static_cast<double>(points.size() - 1) * kStep; }
  [[nodiscard]] Eigen::Vector3d At(double s) const {
    s = std::clamp(s, 0.0, length());
    const double f = s / kStep;
    const auto k = std::min(static_cast<std::size_t>(f), points.size() - 2);
    const double w = f - static_cast<double>(k);
    const Eigen::Vector3d& a = points[k];
    const Eigen::Vector3d& b = points[k + 1];
    return {a.x() + w * (b.x() - a.x()), a.y() + w * (b.y() - a.y()),
            a.z() + w * std::remainder(b.z() - a.z(), 2 * M_PI)};
  }
  // A point at lateral offset d (left positive) from the centre line at s, and the heading.
  [[nodiscard]] Eigen::Vector3d Offset(double s, double d) const {
    const Eigen::Vector3d p = At(s);
    return {p.x() - d * std::sin(p.z()), p.y() + d * std::cos(p.z()), p.z()};
  }
  [[nodiscard]] double DistanceTo(const Eigen::Vector2d& q) const {
    double best = 1e18;
    for (std::size_t k = 0; k < points.size(); k += 5) best = std::min(best, (points[k].head<2>() - q).squaredNorm());
    return std::sqrt(best);
  }
  [[nodiscard]] bool InTurn(double s, double margin) const {
    for (const auto& [a, b] : arcs)
      if (s > a - margin && s < b + margin) return true;
    return false;
  }
};

Path MakePath(std::mt19937_64& rng, double min_length, double radius) {
  std::uniform_real_distribution<double> first(45.0, 80.0), later(70.0, 140.0), side(0.0, 1.0);
  Path path;
  double x = 0.0, y = 0.0, yaw = 0.0;
  path.points.emplace_back(x, y, yaw);
  auto straight = [&](double length) {
    const double s0 = path.length();
    const int n = static_cast<int>(std::lround(length / Path::kStep));
    for (int i = 0; i < n; ++i) {
      x += Path::kStep * std::cos(yaw);
      y += Path::kStep * std::sin(yaw);
      path.points.emplace_back(x, y, yaw);
    }
    path.straights.emplace_back(s0, path.length());
  };
  auto turn = [&](double sign) {
    const double s0 = path.length();
    const int n = static_cast<int>(std::lround(radius * M_PI / 2.0 / Path::kStep));
    const double dyaw = sign * (M_PI / 2.0) / n;
    for (int i = 0; i < n; ++i) {
      yaw += dyaw;
      x += Path::kStep * std::cos(yaw - dyaw / 2);
      y += Path::kStep * std::sin(yaw - dyaw / 2);
      path.points.emplace_back(x, y, yaw);
    }
    path.arcs.emplace_back(s0, path.length());
  };
  straight(first(rng));
  double last_sign = 0.0;
  while (path.length() < min_length) {
    double sign = side(rng) < 0.5 ? 1.0 : -1.0;
    if (sign == last_sign && side(rng) < 0.7) sign = -sign;  // mostly zig-zag: stays a street grid
    last_sign = sign;
    turn(sign);
    straight(later(rng));
  }
  return path;
}

// Integrates a vehicle along the path from s0 (direction +1 or -1) with a speed cap per position.
Trajectory Drive(const Path& path, double s0, double direction, double lateral, double v0, double cruise,
                 const StreetConfig& cfg, double stop_at_s, double duration_s) {
  Trajectory traj;
  const double dt = traj.step_s;
  double s = s0, v = v0, stopped_for = -1.0;
  const int steps = static_cast<int>(std::ceil(duration_s / dt)) + 1;
  traj.states.reserve(static_cast<std::size_t>(steps));
  double prev_yaw = 0.0;
  for (int k = 0; k < steps; ++k) {
    const Eigen::Vector3d p = path.Offset(s, lateral);
    PlanarState st;
    st.t_s = k * dt;
    st.x_m = p.x();
    st.y_m = p.y();
    st.yaw_rad = std::remainder(p.z() + (direction < 0 ? M_PI : 0.0), 2 * M_PI);
    st.speed_mps = v;
    st.yaw_rate_rps = k == 0 ? 0.0 : std::remainder(st.yaw_rad - prev_yaw, 2 * M_PI) / dt;
    prev_yaw = st.yaw_rad;
    traj.states.push_back(st);
    // Speed for the next step.
    double cap = path.InTurn(s, 4.0) ? cfg.turn_speed_mps : cruise;
    if (stop_at_s >= 0.0 && stopped_for < cfg.stop_duration_s) {
      const double to_go = direction * (stop_at_s - s);
      if (to_go <= 0.05 && v < 0.2) {
        stopped_for = std::max(stopped_for, 0.0) + dt;
        cap = 0.0;
      } else {
        cap = std::min(cap, std::sqrt(2.0 * cfg.decel_mps2 * std::max(0.0, to_go)));
      }
    }
    v += std::clamp(cap - v, -cfg.decel_mps2 * dt, cfg.accel_mps2 * dt);
    v = std::max(0.0, v);
    s += direction * v * dt;
    if (s < 0.0 || s > path.length()) v = 0.0;
  }
  return traj;
}

}  // namespace

World MakeStreetWorld(std::uint64_t seed, const StreetConfig& cfg) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ULL + 1);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto uniform = [&](double a, double b) { return a + (b - a) * u01(rng); };
  const double duration = std::max(cfg.duration_s, 0.1);
  const Path path = MakePath(rng, duration * cfg.cruise_speed_mps + 160.0, cfg.turn_radius_m);
  World world;

  // The ego: starts 25 m in (the street continues behind it); stops before its first turn, maybe.
  const double ego_s0 = 25.0;
  const double stop_s = u01(rng) < cfg.stop_probability && !path.arcs.empty() ? path.arcs.front().first - 6.0 : -1.0;
  const double ego_lane = -cfg.lane_width_m / 2.0;
  const double ego_v0 = uniform(3.0, 6.0);
  world.ego = Drive(path, ego_s0, 1.0, ego_lane, ego_v0, cfg.cruise_speed_mps, cfg, stop_s, duration);

  // The street grid: every straight of the drive, continued 150 m past both ends (crossings, and
  // streets that go on beyond where the radars' far scan reaches).
  struct Street {
    Eigen::Vector2d a, dir;
    double length;
  };
  std::vector<Street> streets;
  const double extension = 150.0;
  for (const auto& [s0, s1] : path.straights) {
    const Eigen::Vector3d p0 = path.At(s0);
    const Eigen::Vector2d dir(std::cos(p0.z()), std::sin(p0.z()));
    streets.push_back(Street{p0.head<2>() - extension * dir, dir, s1 - s0 + 2 * extension});
  }
  auto street_distance = [&](const Eigen::Vector2d& q) {
    double best = path.DistanceTo(q);
    for (const Street& st : streets) {
      const double along = std::clamp((q - st.a).dot(st.dir), 0.0, st.length);
      best = std::min(best, (q - (st.a + along * st.dir)).norm());
    }
    return best;
  };
  auto at = [](const Street& st, double along, double lateral) {
    const Eigen::Vector2d n(-st.dir.y(), st.dir.x());
    return Eigen::Vector3d((st.a + along * st.dir + lateral * n).x(), (st.a + along * st.dir + lateral * n).y(),
                           std::atan2(st.dir.y(), st.dir.x()));
  };
  auto overlaps = [&](const Box& b) {
    Eigen::Vector2d mine[4], theirs[4];
    b.Corners(mine);
    for (const Box& o : world.statics) {
      if ((o.center - b.center).norm() >
          std::hypot(o.half_length_m, o.half_width_m) + std::hypot(b.half_length_m, b.half_width_m))
        continue;
      o.Corners(theirs);
      if (o.Contains(b.center) || b.Contains(o.center)) return true;
      for (int k = 0; k < 4; ++k)
        if (o.Contains(mine[k]) || b.Contains(theirs[k])) return true;
    }
    return false;
  };
  // How busy this scene's street is.
  const double parked_density = uniform(0.35, 0.95);
  const double alley_max = uniform(4.0, 14.0);
  const double block_presence = uniform(0.55, 1.0);  // the rest are open lots
  world.radar_richness = uniform(0.6, 1.7);

  // Building blocks with alleys on both sides of every street.
  for (const Street& st : streets) {
    for (const double side : {1.0, -1.0}) {
      for (double s = uniform(0.0, 6.0); s < st.length;) {
        const double length = uniform(12.0, 35.0), depth = uniform(8.0, 16.0);
        const double front = cfg.facade_offset_m + uniform(0.0, 2.0);
        const Eigen::Vector3d c = at(st, s + length / 2.0, side * (front + depth / 2.0));
        Box b;
        b.center = c.head<2>();
        b.yaw_rad = c.z();
        b.half_length_m = length / 2.0;
        b.half_width_m = depth / 2.0;
        b.z_max_m = uniform(8.0, 25.0);
        b.cls = ObjectClass::kBuilding;
        b.rcs_dbsm = 14.0;
        Eigen::Vector2d corners[4];
        b.Corners(corners);
        bool clear = street_distance(b.center) > cfg.facade_offset_m;
        for (const auto& q : corners) clear = clear && street_distance(q) > cfg.facade_offset_m - 0.5;
        if (clear && u01(rng) < block_presence && !overlaps(b)) world.statics.push_back(b);
        s += length + uniform(2.0, alley_max);
      }
    }
  }
  // The kerb: parked cars, except along one guardrail stretch; street lights.
  const Street& gr_street = streets[std::min<std::size_t>(1, streets.size() - 1)];
  const double gr_side = u01(rng) < 0.5 ? 1.0 : -1.0;
  const double gr_s0 = extension + 10.0, gr_s1 = gr_s0 + uniform(30.0, 60.0);
  for (const Street& st : streets) {
    for (const double side : {1.0, -1.0}) {
      for (double s = uniform(2.0, 8.0); s < st.length - 3.0;) {
        const bool guardrail_here = &st == &gr_street && side == gr_side && s > gr_s0 - 5.0 && s < gr_s1 + 2.0;
        if (!guardrail_here && u01(rng) < parked_density) {
          const Eigen::Vector3d c = at(st, s + 2.25, side * (cfg.parked_offset_m + uniform(-0.15, 0.15)));
          Box b;
          b.center = c.head<2>();
          b.yaw_rad = c.z() + (u01(rng) < 0.5 ? 0.0 : M_PI) + uniform(-0.04, 0.04);
          b.half_length_m = uniform(2.0, 2.45);
          b.half_width_m = uniform(0.85, 0.95);
          b.z_max_m = uniform(1.45, 1.8);
          b.cls = ObjectClass::kParkedCar;
          b.rcs_dbsm = 8.0;
          if (street_distance(b.center) > cfg.parked_offset_m - 0.4 && !overlaps(b)) {
            b.instance = static_cast<std::int32_t>(world.instances.size());
            world.statics.push_back(b);
            Instance inst;
            inst.cls = b.cls;
            inst.box = b;
            world.instances.push_back(inst);
          }
        }
        s += uniform(5.2, 8.0);
      }
      for (double s = uniform(5.0, 15.0); s < st.length; s += uniform(18.0, 30.0)) {
        const Eigen::Vector3d c = at(st, s, side * cfg.pole_offset_m);
        Box b;
        b.center = c.head<2>();
        b.half_length_m = b.half_width_m = 0.15;
        b.z_max_m = 6.0;
        b.cls = ObjectClass::kPole;
        b.rcs_dbsm = 6.0;
        if (street_distance(b.center) > cfg.pole_offset_m - 0.5 && !overlaps(b)) world.statics.push_back(b);
      }
    }
  }
  {
    const Eigen::Vector3d c = at(gr_street, (gr_s0 + gr_s1) / 2.0, gr_side * (cfg.parked_offset_m + 0.3));
    Box b;
    b.center = c.head<2>();
    b.yaw_rad = c.z();
    b.half_length_m = (gr_s1 - gr_s0) / 2.0;
    b.half_width_m = 0.1;
    b.z_min_m = 0.3;
    b.z_max_m = 0.8;
    b.cls = ObjectClass::kGuardrail;
    b.rcs_dbsm = 4.0;
    if (!overlaps(b)) world.statics.push_back(b);
  }

  // Traffic: one car following the ego, cars ahead (faster, they pull away) and oncoming cars.
  auto add_car = [&](Trajectory traj) {
    Instance inst;
    inst.cls = ObjectClass::kCar;
    inst.moving = true;
    inst.box.half_length_m = uniform(2.0, 2.4);
    inst.box.half_width_m = uniform(0.85, 0.95);
    inst.box.z_max_m = uniform(1.45, 1.8);
    inst.box.cls = ObjectClass::kCar;
    inst.box.rcs_dbsm = 8.0;
    // The trajectory is of the rear axle like the ego's; the box centre is 1.3 m ahead of it.
    for (PlanarState& st : traj.states) {
      st.x_m += 1.3 * std::cos(st.yaw_rad);
      st.y_m += 1.3 * std::sin(st.yaw_rad);
    }
    inst.trajectory = std::move(traj);
    world.instances.push_back(std::move(inst));
  };
  const double follow_gap = uniform(9.0, 16.0);
  add_car(Drive(path, ego_s0 - follow_gap, 1.0, ego_lane, ego_v0, cfg.cruise_speed_mps, cfg,
                stop_s >= 0 ? stop_s - follow_gap : -1.0, duration));
  for (int k = 0; k < cfg.moving_cars; ++k) {
    if (k % 3 == 0) {
      add_car(Drive(path, ego_s0 + uniform(18.0, 70.0), 1.0, ego_lane, uniform(6.0, 9.0),
                    cfg.cruise_speed_mps + uniform(1.0, 3.0), cfg, -1.0, duration));
    } else {
      add_car(Drive(path, uniform(ego_s0 + 10.0, std::min(path.length(), ego_s0 + 40.0 + duration * 10.0)), -1.0,
                    -ego_lane, uniform(6.0, 9.0), uniform(7.0, 10.0), cfg, -1.0, duration));
    }
  }
  // Pedestrians: along the sidewalks, and one crossing the street ahead of the ego.
  auto add_pedestrian = [&](Trajectory traj) {
    Instance inst;
    inst.cls = ObjectClass::kPedestrian;
    inst.moving = true;
    inst.box.half_length_m = 0.3;
    inst.box.half_width_m = 0.3;
    inst.box.z_max_m = uniform(1.6, 1.9);
    inst.box.cls = ObjectClass::kPedestrian;
    inst.box.rcs_dbsm = -4.0;
    inst.trajectory = std::move(traj);
    world.instances.push_back(std::move(inst));
  };
  StreetConfig walk = cfg;
  for (int k = 0; k < cfg.pedestrians; ++k) {
    const double speed = uniform(1.1, 1.6);
    walk.turn_speed_mps = speed;
    const double side = u01(rng) < 0.5 ? 1.0 : -1.0;
    add_pedestrian(Drive(path, uniform(ego_s0 - 10.0, ego_s0 + 30.0 + duration * 6.0), u01(rng) < 0.5 ? 1.0 : -1.0,
                         side * (cfg.sidewalk_offset_m + uniform(-0.6, 0.6)), speed, speed, walk, -1.0, duration));
  }
  {
    // Crosses from the right sidewalk to the left one, starting when the ego is still ~40 m away.
    Trajectory traj;
    const double s_cross = ego_s0 + uniform(35.0, 55.0);
    const Eigen::Vector3d a = path.Offset(s_cross, -cfg.sidewalk_offset_m);
    const Eigen::Vector3d b = path.Offset(s_cross, cfg.sidewalk_offset_m);
    const double speed = uniform(1.2, 1.5), t_start = uniform(0.0, 3.0);
    const Eigen::Vector2d dir = (b - a).head<2>().normalized();
    const double length = (b - a).head<2>().norm();
    const int steps = static_cast<int>(std::ceil(duration / traj.step_s)) + 1;
    for (int k = 0; k < steps; ++k) {
      const double t = k * traj.step_s;
      const double along = std::clamp((t - t_start) * speed, 0.0, length);
      const bool walking = t >= t_start && along < length;
      PlanarState st;
      st.t_s = t;
      st.x_m = a.x() + dir.x() * along;
      st.y_m = a.y() + dir.y() * along;
      st.yaw_rad = std::atan2(dir.y(), dir.x());
      st.speed_mps = walking ? speed : 0.0;
      traj.states.push_back(st);
    }
    add_pedestrian(std::move(traj));
  }
  // Surfaces differ: each object's RCS spreads around its class's.
  std::normal_distribution<double> spread(0.0, 3.0);
  for (Box& b : world.statics) b.rcs_dbsm += spread(rng);
  for (Instance& inst : world.instances) inst.box.rcs_dbsm += spread(rng);
  return world;
}

}  // namespace parmg::sim
