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

// A straight street of the grid: from a along dir for length metres.
struct Street {
  Eigen::Vector2d a, dir;
  double length;
};

// A point at 'along' metres down a street and 'lateral' metres to its left, with the street's heading.
Eigen::Vector3d StreetPoint(const Street& st, double along, double lateral) {
  const Eigen::Vector2d n(-st.dir.y(), st.dir.x());
  return Eigen::Vector3d((st.a + along * st.dir + lateral * n).x(), (st.a + along * st.dir + lateral * n).y(),
                         std::atan2(st.dir.y(), st.dir.x()));
}

// Builds a street world step by step, every random draw from one generator in a fixed order: the
// drive, the ego, the street grid, buildings, the kerb, traffic, pedestrians, the RCS spread.
class StreetWorldBuilder {
 public:
  StreetWorldBuilder(std::uint64_t seed, const StreetConfig& cfg)
      : cfg_(cfg),
        rng_(seed * 0x9E3779B97F4A7C15ULL + 1),
        duration_(std::max(cfg.duration_s, 0.1)),
        path_(MakePath(rng_, duration_ * cfg.cruise_speed_mps + 160.0, cfg.turn_radius_m)) {}

  void AddEgo();
  void MakeStreets();
  void DrawBusyness();
  void AddBuildings();
  void AddKerb();
  void AddGuardrail();
  void AddTraffic();
  void AddPedestrians();
  void SpreadRcs();
  World Take() { return std::move(world_); }

 private:
  double Uniform(double a, double b) { return a + (b - a) * u01_(rng_); }
  [[nodiscard]] double StreetDistance(const Eigen::Vector2d& q) const;
  [[nodiscard]] bool Overlaps(const Box& b) const;
  void AddParkedCars(const Street& st, double side);
  void AddPoles(const Street& st, double side);
  void AddCar(Trajectory traj);
  void AddPedestrian(Trajectory traj);
  Trajectory CrossingTrajectory();

  static constexpr double kExtension = 150.0;  // how far the streets go on past the drive's straights
  const StreetConfig& cfg_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> u01_{0.0, 1.0};
  const double duration_;
  const Path path_;
  World world_;
  double ego_s0_ = 25.0, stop_s_ = -1.0, ego_lane_ = 0.0, ego_v0_ = 0.0;
  std::vector<Street> streets_;
  double parked_density_ = 0.0, alley_max_ = 0.0, block_presence_ = 0.0;
  const Street* gr_street_ = nullptr;  // the guardrail stretch: street, side, [s0, s1]
  double gr_side_ = 0.0, gr_s0_ = 0.0, gr_s1_ = 0.0;
};

// The ego: starts 25 m in (the street continues behind it); stops before its first turn, maybe.
void StreetWorldBuilder::AddEgo() {
  ego_s0_ = 25.0;
  stop_s_ = u01_(rng_) < cfg_.stop_probability && !path_.arcs.empty() ? path_.arcs.front().first - 6.0 : -1.0;
  ego_lane_ = -cfg_.lane_width_m / 2.0;
  ego_v0_ = Uniform(3.0, 6.0);
  world_.ego = Drive(path_, ego_s0_, 1.0, ego_lane_, ego_v0_, cfg_.cruise_speed_mps, cfg_, stop_s_, duration_);
}

// The street grid: every straight of the drive, continued 150 m past both ends (crossings, and
// streets that go on beyond where the radars' far scan reaches).
void StreetWorldBuilder::MakeStreets() {
  const double extension = kExtension;
  for (const auto& [s0, s1] : path_.straights) {
    const Eigen::Vector3d p0 = path_.At(s0);
    const Eigen::Vector2d dir(std::cos(p0.z()), std::sin(p0.z()));
    streets_.push_back(Street{p0.head<2>() - extension * dir, dir, s1 - s0 + 2 * extension});
  }
}

// Distance from q to the nearest street centre line (the drive's or the grid's).
double StreetWorldBuilder::StreetDistance(const Eigen::Vector2d& q) const {
  double best = path_.DistanceTo(q);
  for (const Street& st : streets_) {
    const double along = std::clamp((q - st.a).dot(st.dir), 0.0, st.length);
    best = std::min(best, (q - (st.a + along * st.dir)).norm());
  }
  return best;
}

// Whether b overlaps a static box already placed.
bool StreetWorldBuilder::Overlaps(const Box& b) const {
  Eigen::Vector2d mine[4], theirs[4];
  b.Corners(mine);
  for (const Box& o : world_.statics) {
    if ((o.center - b.center).norm() >
        std::hypot(o.half_length_m, o.half_width_m) + std::hypot(b.half_length_m, b.half_width_m))
      continue;
    o.Corners(theirs);
    if (o.Contains(b.center) || b.Contains(o.center)) return true;
    for (int k = 0; k < 4; ++k)
      if (o.Contains(mine[k]) || b.Contains(theirs[k])) return true;
  }
  return false;
}

// How busy this scene's street is.
void StreetWorldBuilder::DrawBusyness() {
  parked_density_ = Uniform(0.35, 0.95);
  alley_max_ = Uniform(4.0, 14.0);
  block_presence_ = Uniform(0.55, 1.0);  // the rest are open lots
  world_.radar_richness = Uniform(0.6, 1.7);
}

// Building blocks with alleys on both sides of every street.
void StreetWorldBuilder::AddBuildings() {
  for (const Street& st : streets_) {
    for (const double side : {1.0, -1.0}) {
      for (double s = Uniform(0.0, 6.0); s < st.length;) {
        const double length = Uniform(12.0, 35.0), depth = Uniform(8.0, 16.0);
        const double front = cfg_.facade_offset_m + Uniform(0.0, 2.0);
        const Eigen::Vector3d c = StreetPoint(st, s + length / 2.0, side * (front + depth / 2.0));
        Box b;
        b.center = c.head<2>();
        b.yaw_rad = c.z();
        b.half_length_m = length / 2.0;
        b.half_width_m = depth / 2.0;
        b.z_max_m = Uniform(8.0, 25.0);
        b.cls = ObjectClass::kBuilding;
        b.rcs_dbsm = 14.0;
        Eigen::Vector2d corners[4];
        b.Corners(corners);
        bool clear = StreetDistance(b.center) > cfg_.facade_offset_m;
        for (const auto& q : corners) clear = clear && StreetDistance(q) > cfg_.facade_offset_m - 0.5;
        if (clear && u01_(rng_) < block_presence_ && !Overlaps(b)) world_.statics.push_back(b);
        s += length + Uniform(2.0, alley_max_);
      }
    }
  }
}

// The kerb: parked cars, except along one guardrail stretch; street lights.
void StreetWorldBuilder::AddKerb() {
  gr_street_ = &streets_[std::min<std::size_t>(1, streets_.size() - 1)];
  gr_side_ = u01_(rng_) < 0.5 ? 1.0 : -1.0;
  gr_s0_ = kExtension + 10.0;
  gr_s1_ = gr_s0_ + Uniform(30.0, 60.0);
  for (const Street& st : streets_) {
    for (const double side : {1.0, -1.0}) {
      AddParkedCars(st, side);
      AddPoles(st, side);
    }
  }
}

// Parked cars along one side of a street (statics and instances), not at the guardrail.
void StreetWorldBuilder::AddParkedCars(const Street& st, double side) {
  for (double s = Uniform(2.0, 8.0); s < st.length - 3.0;) {
    const bool guardrail_here = &st == gr_street_ && side == gr_side_ && s > gr_s0_ - 5.0 && s < gr_s1_ + 2.0;
    if (!guardrail_here && u01_(rng_) < parked_density_) {
      const Eigen::Vector3d c = StreetPoint(st, s + 2.25, side * (cfg_.parked_offset_m + Uniform(-0.15, 0.15)));
      Box b;
      b.center = c.head<2>();
      b.yaw_rad = c.z() + (u01_(rng_) < 0.5 ? 0.0 : M_PI) + Uniform(-0.04, 0.04);
      b.half_length_m = Uniform(2.0, 2.45);
      b.half_width_m = Uniform(0.85, 0.95);
      b.z_max_m = Uniform(1.45, 1.8);
      b.cls = ObjectClass::kParkedCar;
      b.rcs_dbsm = 8.0;
      if (StreetDistance(b.center) > cfg_.parked_offset_m - 0.4 && !Overlaps(b)) {
        b.instance = static_cast<std::int32_t>(world_.instances.size());
        world_.statics.push_back(b);
        Instance inst;
        inst.cls = b.cls;
        inst.box = b;
        world_.instances.push_back(inst);
      }
    }
    s += Uniform(5.2, 8.0);
  }
}

// Street lights along one side of a street.
void StreetWorldBuilder::AddPoles(const Street& st, double side) {
  for (double s = Uniform(5.0, 15.0); s < st.length; s += Uniform(18.0, 30.0)) {
    const Eigen::Vector3d c = StreetPoint(st, s, side * cfg_.pole_offset_m);
    Box b;
    b.center = c.head<2>();
    b.half_length_m = b.half_width_m = 0.15;
    b.z_max_m = 6.0;
    b.cls = ObjectClass::kPole;
    b.rcs_dbsm = 6.0;
    if (StreetDistance(b.center) > cfg_.pole_offset_m - 0.5 && !Overlaps(b)) world_.statics.push_back(b);
  }
}

// The guardrail along its stretch of the kerb.
void StreetWorldBuilder::AddGuardrail() {
  const Eigen::Vector3d c = StreetPoint(*gr_street_, (gr_s0_ + gr_s1_) / 2.0, gr_side_ * (cfg_.parked_offset_m + 0.3));
  Box b;
  b.center = c.head<2>();
  b.yaw_rad = c.z();
  b.half_length_m = (gr_s1_ - gr_s0_) / 2.0;
  b.half_width_m = 0.1;
  b.z_min_m = 0.3;
  b.z_max_m = 0.8;
  b.cls = ObjectClass::kGuardrail;
  b.rcs_dbsm = 4.0;
  if (!Overlaps(b)) world_.statics.push_back(b);
}

// A moving car on a trajectory of its rear axle (its box drawn here).
void StreetWorldBuilder::AddCar(Trajectory traj) {
  Instance inst;
  inst.cls = ObjectClass::kCar;
  inst.moving = true;
  inst.box.half_length_m = Uniform(2.0, 2.4);
  inst.box.half_width_m = Uniform(0.85, 0.95);
  inst.box.z_max_m = Uniform(1.45, 1.8);
  inst.box.cls = ObjectClass::kCar;
  inst.box.rcs_dbsm = 8.0;
  // The trajectory is of the rear axle like the ego's; the box centre is 1.3 m ahead of it.
  for (PlanarState& st : traj.states) {
    st.x_m += 1.3 * std::cos(st.yaw_rad);
    st.y_m += 1.3 * std::sin(st.yaw_rad);
  }
  inst.trajectory = std::move(traj);
  world_.instances.push_back(std::move(inst));
}

// Traffic: one car following the ego, cars ahead (faster, they pull away) and oncoming cars.
void StreetWorldBuilder::AddTraffic() {
  const double follow_gap = Uniform(9.0, 16.0);
  AddCar(Drive(path_, ego_s0_ - follow_gap, 1.0, ego_lane_, ego_v0_, cfg_.cruise_speed_mps, cfg_,
               stop_s_ >= 0 ? stop_s_ - follow_gap : -1.0, duration_));
  for (int k = 0; k < cfg_.moving_cars; ++k) {
    if (k % 3 == 0) {
      AddCar(Drive(path_, ego_s0_ + Uniform(18.0, 70.0), 1.0, ego_lane_, Uniform(6.0, 9.0),
                   cfg_.cruise_speed_mps + Uniform(1.0, 3.0), cfg_, -1.0, duration_));
    } else {
      AddCar(Drive(path_, Uniform(ego_s0_ + 10.0, std::min(path_.length(), ego_s0_ + 40.0 + duration_ * 10.0)), -1.0,
                   -ego_lane_, Uniform(6.0, 9.0), Uniform(7.0, 10.0), cfg_, -1.0, duration_));
    }
  }
}

// A pedestrian on a trajectory (its height drawn here).
void StreetWorldBuilder::AddPedestrian(Trajectory traj) {
  Instance inst;
  inst.cls = ObjectClass::kPedestrian;
  inst.moving = true;
  inst.box.half_length_m = 0.3;
  inst.box.half_width_m = 0.3;
  inst.box.z_max_m = Uniform(1.6, 1.9);
  inst.box.cls = ObjectClass::kPedestrian;
  inst.box.rcs_dbsm = -4.0;
  inst.trajectory = std::move(traj);
  world_.instances.push_back(std::move(inst));
}

// Pedestrians: along the sidewalks, and one crossing the street ahead of the ego.
void StreetWorldBuilder::AddPedestrians() {
  StreetConfig walk = cfg_;
  for (int k = 0; k < cfg_.pedestrians; ++k) {
    const double speed = Uniform(1.1, 1.6);
    walk.turn_speed_mps = speed;
    const double side = u01_(rng_) < 0.5 ? 1.0 : -1.0;
    AddPedestrian(Drive(path_, Uniform(ego_s0_ - 10.0, ego_s0_ + 30.0 + duration_ * 6.0), u01_(rng_) < 0.5 ? 1.0 : -1.0,
                        side * (cfg_.sidewalk_offset_m + Uniform(-0.6, 0.6)), speed, speed, walk, -1.0, duration_));
  }
  AddPedestrian(CrossingTrajectory());
}

// Crosses from the right sidewalk to the left one, starting when the ego is still ~40 m away.
Trajectory StreetWorldBuilder::CrossingTrajectory() {
  Trajectory traj;
  const double s_cross = ego_s0_ + Uniform(35.0, 55.0);
  const Eigen::Vector3d a = path_.Offset(s_cross, -cfg_.sidewalk_offset_m);
  const Eigen::Vector3d b = path_.Offset(s_cross, cfg_.sidewalk_offset_m);
  const double speed = Uniform(1.2, 1.5), t_start = Uniform(0.0, 3.0);
  const Eigen::Vector2d dir = (b - a).head<2>().normalized();
  const double length = (b - a).head<2>().norm();
  const int steps = static_cast<int>(std::ceil(duration_ / traj.step_s)) + 1;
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
  return traj;
}

// Surfaces differ: each object's RCS spreads around its class's.
void StreetWorldBuilder::SpreadRcs() {
  std::normal_distribution<double> spread(0.0, 3.0);
  for (Box& b : world_.statics) b.rcs_dbsm += spread(rng_);
  for (Instance& inst : world_.instances) inst.box.rcs_dbsm += spread(rng_);
}

}  // namespace

World MakeStreetWorld(std::uint64_t seed, const StreetConfig& cfg) {
  StreetWorldBuilder builder(seed, cfg);
  builder.AddEgo();
  builder.MakeStreets();
  builder.DrawBusyness();
  builder.AddBuildings();
  builder.AddKerb();
  builder.AddGuardrail();
  builder.AddTraffic();
  builder.AddPedestrians();
  builder.SpreadRcs();
  return builder.Take();
}

}  // namespace parmg::sim
