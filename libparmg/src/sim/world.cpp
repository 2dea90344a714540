// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace parmg::sim {

const char* CategoryName(ObjectClass c) {
  switch (c) {
    case ObjectClass::kBuilding:
      return "static.building";
    case ObjectClass::kParkedCar:
    case ObjectClass::kCar:
      return "vehicle.car";
    case ObjectClass::kPole:
      return "static.pole";
    case ObjectClass::kGuardrail:
      return "movable_object.barrier";
    case ObjectClass::kPedestrian:
      return "human.pedestrian.adult";
  }
  return "unknown";
}

bool IsVehicle(ObjectClass c) {
  return c == ObjectClass::kParkedCar || c == ObjectClass::kCar;
}

bool Box::Contains(const Eigen::Vector2d& p) const {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const Eigen::Vector2d q = p - center;
  const double u = c * q.x() + s * q.y();
  const double v = -s * q.x() + c * q.y();
  return std::abs(u) <= half_length_m && std::abs(v) <= half_width_m;
}

void Box::Corners(Eigen::Vector2d out[4]) const {
  const Eigen::Vector2d a(std::cos(yaw_rad), std::sin(yaw_rad));
  const Eigen::Vector2d b(-a.y(), a.x());
  out[0] = center + a * half_length_m - b * half_width_m;
  out[1] = center + a * half_length_m + b * half_width_m;
  out[2] = center - a * half_length_m + b * half_width_m;
  out[3] = center - a * half_length_m - b * half_width_m;
}

bool RayFootprint(const Eigen::Vector2d& o, const Eigen::Vector2d& d, const Box& box, double& t_in, double& t_out) {
  // Slabs in the box frame.
  const double c = std::cos(box.yaw_rad), s = std::sin(box.yaw_rad);
  const Eigen::Vector2d q = o - box.center;
  const double ou = c * q.x() + s * q.y(), ov = -s * q.x() + c * q.y();
  const double du = c * d.x() + s * d.y(), dv = -s * d.x() + c * d.y();
  double lo = 0.0, hi = std::numeric_limits<double>::infinity();
  const double origin[2] = {ou, ov}, dir[2] = {du, dv}, half[2] = {box.half_length_m, box.half_width_m};
  for (int k = 0; k < 2; ++k) {
    if (std::abs(dir[k]) < 1e-12) {
      if (std::abs(origin[k]) > half[k]) return false;
      continue;
    }
    double t0 = (-half[k] - origin[k]) / dir[k], t1 = (half[k] - origin[k]) / dir[k];
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
    if (lo > hi) return false;
  }
  t_in = lo;
  t_out = hi;
  return true;
}

void AngularExtent(const Box& box, const Eigen::Vector2d& origin, double& a0, double& a1) {
  Eigen::Vector2d corners[4];
  box.Corners(corners);
  const double ac = std::atan2(box.center.y() - origin.y(), box.center.x() - origin.x());
  double lo = 0, hi = 0;
  for (const auto& c : corners) {
    const double a = std::remainder(std::atan2(c.y() - origin.y(), c.x() - origin.x()) - ac, 2 * M_PI);
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  a0 = ac + lo;
  a1 = ac + hi;
}

PlanarState Trajectory::At(double t_s) const {
  if (states.empty()) return {};
  if (t_s <= 0.0) return states.front();
  const double f = t_s / step_s;
  const auto k = static_cast<std::size_t>(f);
  if (k + 1 >= states.size()) return states.back();
  const double w = f - static_cast<double>(k);
  const PlanarState& a = states[k];
  const PlanarState& b = states[k + 1];
  PlanarState out;
  out.t_s = t_s;
  out.x_m = a.x_m + w * (b.x_m - a.x_m);
  out.y_m = a.y_m + w * (b.y_m - a.y_m);
  out.yaw_rad = a.yaw_rad + w * std::remainder(b.yaw_rad - a.yaw_rad, 2.0 * M_PI);
  out.speed_mps = a.speed_mps + w * (b.speed_mps - a.speed_mps);
  out.yaw_rate_rps = a.yaw_rate_rps + w * (b.yaw_rate_rps - a.yaw_rate_rps);
  return out;
}

Box Instance::BoxAt(double t_s) const {
  if (!moving) return box;
  const PlanarState s = trajectory.At(t_s);
  Box b = box;
  b.center = {s.x_m, s.y_m};
  b.yaw_rad = s.yaw_rad;
  return b;
}

Eigen::Vector2d Instance::VelocityAt(double t_s) const {
  if (!moving) return Eigen::Vector2d::Zero();
  const PlanarState s = trajectory.At(t_s);
  return s.speed_mps * Eigen::Vector2d(std::cos(s.yaw_rad), std::sin(s.yaw_rad));
}

void World::BoxesAt(double t_s, std::vector<Box>& out) const {
  out.clear();
  out.insert(out.end(), statics.begin(), statics.end());
  for (std::size_t i = 0; i < instances.size(); ++i) {
    if (!instances[i].moving) continue;
    Box b = instances[i].BoxAt(t_s);
    b.instance = static_cast<std::int32_t>(i);
    out.push_back(b);
  }
}

}  // namespace parmg::sim
