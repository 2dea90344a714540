// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdint>

#include "parmg/sim/world.hpp"

namespace parmg::sim {

/// How a simulated street scene is laid out. Distances are from the road's centre line; the
/// defaults are an urban street like the Boston Seaport and Singapore One-North logs of nuScenes.
struct StreetConfig {
  double duration_s = 20.0;       ///< nuScenes scenes are 20 s
  double cruise_speed_mps = 8.0;  ///< ~30 km/h
  double turn_speed_mps = 4.5;
  double accel_mps2 = 1.5;
  double decel_mps2 = 2.0;
  double stop_probability = 0.6;  ///< that the ego stops (a red light) before its first turn
  double stop_duration_s = 2.5;
  double turn_radius_m = 9.0;
  double lane_width_m = 3.5;     ///< two lanes, right-hand traffic; the ego in the right one
  double parked_offset_m = 5.4;  ///< centre of the parking strip
  double pole_offset_m = 6.8;
  double sidewalk_offset_m = 8.2;
  double facade_offset_m = 10.0;  ///< nearest facade (plus up to 2 m at random)
  int moving_cars = 6;            ///< besides the one following the ego
  int pedestrians = 8;
};

/// A deterministic street world for a seed: two or more straight streets joined by 90° turns,
/// building blocks with alleys on both sides, parked cars (and a guardrail on one stretch) at the
/// kerb, street lights, cars ahead, oncoming and following, pedestrians on the sidewalks and one
/// crossing; the ego driving with accelerations, an optional stop and turns.
World MakeStreetWorld(std::uint64_t seed, const StreetConfig& config = {});

}  // namespace parmg::sim
