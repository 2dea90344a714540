// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "parmg/core/radar_scan.hpp"
#include "parmg/sim/world.hpp"

namespace parmg::sim {

/// A Continental ARS 408-21 as nuScenes recorded it. [DS] the datasheet (see config/nuscenes.yaml);
/// [NU] what the real sweeps in tests/fixtures/nuscenes_radar show; the rest is calibrated so a
/// fused five-radar frame matches the thesis's 191.6 ± 47.7 points (122.6 within 50 m), see
/// docs/simulator.md.
struct RadarSimConfig {
  double cycle_hz = 13.0;           ///< [NU] ~13 Hz per radar, each with its own phase
  int max_clusters = 125;           ///< [NU] at most 125 clusters per cycle, the strongest
  double min_range_m = 0.2;         ///< [DS]
  double near_half_fov_deg = 60.0;  ///< [DS] near scan: ±60°, 70 m within ±45°, 20 m at ±60°
  double near_range_m = 70.0;
  double near_range_edge_m = 20.0;
  double near_full_range_deg = 45.0;
  double far_half_fov_deg = 9.0;  ///< [DS] far scan: ±9°, 250 m
  double far_range_m = 250.0;
  double sigma_range_near_m = 0.10;  ///< [DS]
  double sigma_range_far_m = 0.40;
  double sigma_azimuth_far_deg = 0.1;
  // Near-scan azimuth accuracy [DS]: 0.3° at 0°, 1° at 45°, 5° at 60° (linear in between).
  double sigma_azimuth_near_0_deg = 0.3;
  double sigma_azimuth_near_45_deg = 1.0;
  double sigma_azimuth_near_60_deg = 5.0;

  // Detection: SNR = RCS + 40 log10(snr_reference_range / r) - rolloff (θ / near fov)² (+ far gain);
  // probability of detection = logistic((SNR - snr_50) / slope): falls with range, rises with RCS.
  double snr_reference_range_m = 100.0;
  double far_gain_db = 14.0;
  double antenna_rolloff_db = 10.0;
  double pd_snr_50_db = -5.0;
  double pd_slope_db = 2.0;
  double rcs_fluctuation_db = 4.0;         ///< Swerling-like spread of one scattering centre
  double incidence_exponent = 0.5;         ///< RCS · cos(incidence)^(2·this) on extended faces
  double scatter_spacing_deg = 3.6;        ///< one scattering centre per this much azimuth of a face
  double scatter_min_spacing_m = 1.5;      ///< and not denser than this along it
  double corner_gain_db = 4.0;             ///< vehicles' corners reflect more
  double under_vehicle_probability = 0.3;  ///< radar under and through a car to what is behind it
  double under_vehicle_loss_db = 6.0;
  double over_vehicle_height_m = 2.5;  ///< taller objects are seen over a car in front (elevation beam)
  double over_vehicle_loss_db = 3.0;
  double clutter_per_cycle = 14.0;  ///< Poisson mean of false alarms
  double clutter_max_range_m = 120.0;
  double ghost_probability = 0.15;  ///< multipath image of a vehicle in a nearby facade
  double ghost_loss_db = 6.0;
  double ghost_max_wall_distance_m = 25.0;
  double flag_fraction = 1.3;  ///< scales the probabilities of the non-zero invalid_state codes
  // Quantisation of the values in the real files [NU].
  double xy_step_m = 0.2;
  double rcs_step_db = 0.5;
  double v_step_mps = 0.25;
  double v_comp_noise_mps = 0.12;  ///< [NU] static targets show |v_comp| ~0.1 m/s
};

/// Where a radar is and how it moves, in the world frame, at the cycle's time.
struct RadarPose {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  double yaw_rad = 0.0;
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  ///< of the sensor itself (ego motion at its mount)
};

/// What one simulated cluster came from (for annotations and tests).
enum class ClusterSource : std::uint8_t { kObject, kUnderVehicle, kClutter, kGhost };
struct ClusterTruth {
  ClusterSource source = ClusterSource::kObject;
  std::int32_t box = -1;  ///< index into the boxes given, -1 for clutter
};

/// One radar cycle: the clusters an ARS 408 would report, in its sensor frame (x forward, y left,
/// z 0), with every field nuScenes stores; strongest first, at most max_clusters.
/// 'boxes' and 'velocities' (world, per box) describe the world at the cycle's time.
void SimulateRadarCycle(const RadarSimConfig& config, const std::vector<Box>& boxes,
                        const std::vector<Eigen::Vector2d>& velocities, const RadarPose& pose, std::mt19937_64& rng,
                        std::vector<RadarDetection>& out, std::vector<ClusterTruth>* truth = nullptr);

}  // namespace parmg::sim
