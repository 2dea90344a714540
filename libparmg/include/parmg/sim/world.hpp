// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace parmg::sim {

/// What a simulated object is; decides its radar cross-section, how it occludes and its
/// nuScenes category.
enum class ObjectClass : std::uint8_t { kBuilding, kParkedCar, kPole, kGuardrail, kCar, kPedestrian };

/// nuScenes category name of a class ("vehicle.car", "human.pedestrian.adult", ...).
const char* CategoryName(ObjectClass c);
/// Vehicles let radar through underneath (multipath under the body); buildings and guardrails do not.
bool IsVehicle(ObjectClass c);

/// An upright box in the world frame (x, y on the ground, z up): everything in the simulated
/// world is one. Walls are long thin boxes, poles small square ones.
struct Box {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double yaw_rad = 0.0;
  double half_length_m = 0.5;  ///< Along the box's heading.
  double half_width_m = 0.5;
  double z_min_m = 0.0;
  double z_max_m = 1.0;
  ObjectClass cls = ObjectClass::kBuilding;
  double rcs_dbsm = 0.0;       ///< Mean RCS of one scattering centre on it.
  std::int32_t instance = -1;  ///< Index into World::instances, -1 for untracked statics.

  /// Whether a ground point lies inside the footprint.
  [[nodiscard]] bool Contains(const Eigen::Vector2d& p) const;
  /// The four footprint corners, counter-clockwise.
  void Corners(Eigen::Vector2d out[4]) const;
};

/// Where a ray (origin o, unit direction d) enters and leaves a footprint: o + t d, t in
/// [t_in, t_out]; false if it misses or the box lies behind. t_in is 0 when o is inside.
bool RayFootprint(const Eigen::Vector2d& o, const Eigen::Vector2d& d, const Box& box, double& t_in, double& t_out);

/// The azimuths [a0, a1] (radians, a0 <= a1, around the direction of the box's centre) between
/// which the footprint's corners lie seen from 'origin' (outside the box): the box's angular extent.
void AngularExtent(const Box& box, const Eigen::Vector2d& origin, double& a0, double& a1);

/// A planar pose on a time line.
struct PlanarState {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
  double speed_mps = 0.0;
  double yaw_rate_rps = 0.0;
};

/// A trajectory sampled at a fixed step; poses between samples are interpolated linearly.
struct Trajectory {
  double step_s = 0.01;
  std::vector<PlanarState> states;  ///< states[k].t_s = k * step_s

  [[nodiscard]] PlanarState At(double t_s) const;
  [[nodiscard]] double duration_s() const { return states.empty() ? 0.0 : states.back().t_s; }
};

/// A moving or parked object that nuScenes would annotate.
struct Instance {
  ObjectClass cls = ObjectClass::kCar;
  Box box;  ///< Shape; its pose is replaced by the trajectory's when moving.
  bool moving = false;
  Trajectory trajectory;  ///< Only when moving.
  [[nodiscard]] Box BoxAt(double t_s) const;
  /// World velocity at t (zero for parked ones).
  [[nodiscard]] Eigen::Vector2d VelocityAt(double t_s) const;
};

/// The simulated world of one scene.
struct World {
  std::vector<Box> statics;         ///< Buildings, parked cars, poles, guardrails (never move).
  std::vector<Instance> instances;  ///< Annotated objects; parked cars also appear in statics.
  Trajectory ego;                   ///< The ego vehicle's rear axle.
  double ego_length_m = 4.08;       ///< Renault Zoe; the box around the ego is left out of sensing.
  double ego_width_m = 1.73;
  double ego_rear_overhang_m = 0.75;
  /// How many scattering centres this scene's surfaces show a radar (1 = the radar config's
  /// spacing): streets differ, and so do the point counts of their sweeps.
  double radar_richness = 1.0;

  /// Every box at time t: statics, then the moving instances (with their instance index).
  void BoxesAt(double t_s, std::vector<Box>& out) const;
};

}  // namespace parmg::sim
