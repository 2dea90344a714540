// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/sim/radar_sim.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace parmg::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Candidate {
  Eigen::Vector2d point;     // world
  Eigen::Vector2d velocity;  // world, of the reflector
  double rcs_dbsm = 0.0;
  std::int32_t box = -1;
  ClusterSource source = ClusterSource::kObject;
  bool secondary = false;  // not the strongest centre of its object
  ObjectClass cls = ObjectClass::kBuilding;
  bool moving_class = false;
  double height_m = 0.0;
};

struct Cluster {
  RadarDetection d;
  ClusterTruth truth;
  double snr_db = 0.0;
};

// A box's polar extent seen from the sensor, for cheap occlusion culling.
struct Extent {
  double a0, a1, r_min;
};

double NearRangeAt(const RadarSimConfig& c, double abs_az_deg) {
  if (abs_az_deg <= c.near_full_range_deg) return c.near_range_m;
  const double w = (abs_az_deg - c.near_full_range_deg) / (c.near_half_fov_deg - c.near_full_range_deg);
  return c.near_range_m + w * (c.near_range_edge_m - c.near_range_m);
}

double SigmaAzimuthNearDeg(const RadarSimConfig& c, double abs_az_deg) {
  if (abs_az_deg <= 45.0)
    return c.sigma_azimuth_near_0_deg + (c.sigma_azimuth_near_45_deg - c.sigma_azimuth_near_0_deg) * abs_az_deg / 45.0;
  const double w = std::min(1.0, (abs_az_deg - 45.0) / 15.0);
  return c.sigma_azimuth_near_45_deg + w * (c.sigma_azimuth_near_60_deg - c.sigma_azimuth_near_45_deg);
}

double Quantise(double v, double step) {
  return step > 0.0 ? std::round(v / step) * step : v;
}

template <typename T>
T Pick(std::mt19937_64& rng, std::initializer_list<std::pair<T, double>> choices) {
  double total = 0.0;
  for (const auto& c : choices) total += c.second;
  double u = std::uniform_real_distribution<double>(0.0, total)(rng);
  for (const auto& c : choices) {
    if ((u -= c.second) <= 0.0) return c.first;
  }
  return choices.begin()->first;
}

}  // namespace

void SimulateRadarCycle(const RadarSimConfig& cfg, const std::vector<Box>& boxes,
                        const std::vector<Eigen::Vector2d>& velocities, const RadarPose& pose, std::mt19937_64& rng,
                        std::vector<RadarDetection>& out, std::vector<ClusterTruth>* truth) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Eigen::Vector2d s = pose.position;
  const double cy = std::cos(pose.yaw_rad), sy = std::sin(pose.yaw_rad);
  auto to_sensor = [&](const Eigen::Vector2d& w) {
    const Eigen::Vector2d q = w - s;
    return Eigen::Vector2d(cy * q.x() + sy * q.y(), -sy * q.x() + cy * q.y());
  };
  const double reach = std::max(cfg.far_range_m, cfg.near_range_m);

  // Polar extents of the boxes near enough to matter.
  std::vector<Extent> extent(boxes.size(), Extent{0, 0, 1e18});
  std::vector<std::size_t> near;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const Box& b = boxes[i];
    const double radius = std::hypot(b.half_length_m, b.half_width_m);
    const double dc = (b.center - s).norm();
    if (dc - radius > reach || b.Contains(s)) continue;
    double a0 = 0, a1 = 0;
    AngularExtent(b, s, a0, a1);
    extent[i] = Extent{a0, a1, std::max(0.0, dc - radius)};
    near.push_back(i);
  }

  // Scattering centres on the faces that look at the sensor.
  std::vector<Candidate> cand;
  for (const std::size_t i : near) {
    const Box& b = boxes[i];
    const Eigen::Vector2d v = velocities[i];
    const bool small = b.cls == ObjectClass::kPole || b.cls == ObjectClass::kPedestrian;
    const bool vehicle = IsVehicle(b.cls);
    const bool moving_class = b.cls == ObjectClass::kCar || b.cls == ObjectClass::kPedestrian;
    if (small) {
      // One centre, on the side facing the sensor.
      const Eigen::Vector2d toward = (s - b.center).normalized();
      cand.push_back(Candidate{b.center + toward * b.half_width_m, v, b.rcs_dbsm, static_cast<std::int32_t>(i),
                               ClusterSource::kObject, false, b.cls, moving_class});
      continue;
    }
    Eigen::Vector2d corners[4];
    b.Corners(corners);
    bool first = true;
    if (vehicle) {
      // The corner nearest the sensor is the strongest reflector of a car.
      std::size_t k = 0;
      for (std::size_t j = 1; j < 4; ++j)
        if ((corners[j] - s).squaredNorm() < (corners[k] - s).squaredNorm()) k = j;
      cand.push_back(Candidate{corners[k], v, b.rcs_dbsm + cfg.corner_gain_db, static_cast<std::int32_t>(i),
                               ClusterSource::kObject, false, b.cls, moving_class});
      first = false;
    }
    for (int e = 0; e < 4; ++e) {
      const Eigen::Vector2d p0 = corners[e], p1 = corners[(e + 1) % 4];
      const Eigen::Vector2d edge = p1 - p0;
      const Eigen::Vector2d normal = Eigen::Vector2d(edge.y(), -edge.x()).normalized();  // outward (ccw corners)
      const Eigen::Vector2d mid = 0.5 * (p0 + p1);
      const double facing = normal.dot((s - mid).normalized());
      if (facing <= 0.02) continue;
      const double a0 = std::atan2(p0.y() - s.y(), p0.x() - s.x());
      const double a1 = std::atan2(p1.y() - s.y(), p1.x() - s.x());
      const double span_deg = std::abs(std::remainder(a1 - a0, 2 * M_PI)) / kDeg;
      const double length = edge.norm();
      const double expected = std::min(span_deg / cfg.scatter_spacing_deg, length / cfg.scatter_min_spacing_m);
      int n = static_cast<int>(expected);
      if (u01(rng) < expected - n) ++n;
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector2d p = p0 + edge * u01(rng);
        const double incidence = std::max(0.05, normal.dot((s - p).normalized()));
        const double rcs = b.rcs_dbsm + 20.0 * cfg.incidence_exponent * std::log10(incidence);
        cand.push_back(
            Candidate{p, v, rcs, static_cast<std::int32_t>(i), ClusterSource::kObject, !first, b.cls, moving_class});
        first = false;
      }
    }
  }

  for (Candidate& c : cand) c.height_m = c.box >= 0 ? boxes[static_cast<std::size_t>(c.box)].z_max_m : 0.0;

  // Visibility, detection, measurement.
  std::vector<Cluster> clusters;
  auto measure = [&](const Candidate& c, double rcs_true, ClusterSource source) {
    const Eigen::Vector2d q = to_sensor(c.point);
    const double r = q.norm();
    const double az = std::atan2(q.y(), q.x());
    const double abs_deg = std::abs(az) / kDeg;
    const bool in_near = abs_deg <= cfg.near_half_fov_deg && r <= NearRangeAt(cfg, abs_deg);
    const bool in_far = abs_deg <= cfg.far_half_fov_deg && r <= cfg.far_range_m;
    if (r < cfg.min_range_m || (!in_near && !in_far)) return;
    const double rcs = rcs_true + cfg.rcs_fluctuation_db * gauss(rng);
    const double rolloff = cfg.antenna_rolloff_db * std::pow(abs_deg / cfg.near_half_fov_deg, 2);
    const double snr =
        rcs + 40.0 * std::log10(cfg.snr_reference_range_m / r) - rolloff + (in_near ? 0.0 : cfg.far_gain_db);
    const double pd = 1.0 / (1.0 + std::exp(-(snr - cfg.pd_snr_50_db) / cfg.pd_slope_db));
    if (source != ClusterSource::kClutter && u01(rng) >= pd) return;
    const double sr = in_near ? cfg.sigma_range_near_m : cfg.sigma_range_far_m;
    const double sa = (in_near ? SigmaAzimuthNearDeg(cfg, abs_deg) : cfg.sigma_azimuth_far_deg) * kDeg;
    const double rm = std::max(cfg.min_range_m, r + sr * gauss(rng));
    const double am = az + sa * gauss(rng);
    Cluster cl;
    RadarDetection& d = cl.d;
    d.x_m = static_cast<float>(Quantise(rm * std::cos(am), cfg.xy_step_m));
    d.y_m = static_cast<float>(Quantise(rm * std::sin(am), cfg.xy_step_m));
    d.z_m = 0.0F;
    d.rcs_dbsm = static_cast<float>(Quantise(rcs, cfg.rcs_step_db));
    // Doppler: radial speeds along the line of sight, split into x/y of the sensor frame.
    const Eigen::Vector2d los = (c.point - s) / std::max(r, 1e-6);
    const double v_abs = c.velocity.dot(los);
    const double v_rel = (c.velocity - pose.velocity).dot(los);
    d.vx_mps = static_cast<float>(Quantise(v_rel * std::cos(am), cfg.v_step_mps));
    d.vy_mps = static_cast<float>(Quantise(v_rel * std::sin(am), cfg.v_step_mps));
    const double v_comp = v_abs + cfg.v_comp_noise_mps * gauss(rng);
    d.vx_comp_mps = static_cast<float>(v_comp * std::cos(am));
    d.vy_comp_mps = static_cast<float>(v_comp * std::sin(am));
    // dyn_prop (ARS 408: 0 moving, 1 stationary, 2 oncoming, 3 stationary candidate, 4 unknown,
    // 5 crossing stationary, 6 crossing moving, 7 stopped).
    const double speed = c.velocity.norm();
    int dyn = 1;
    if (source == ClusterSource::kClutter) {
      dyn = Pick<int>(rng, {{1, 0.5}, {3, 0.35}, {4, 0.15}});
    } else if (speed < 0.3) {
      dyn = c.moving_class ? 7 : Pick<int>(rng, {{1, 0.66}, {3, 0.32}, {7, 0.02}});
    } else if (std::abs(v_abs) < 0.4 * speed) {
      dyn = 6;
    } else {
      dyn = v_abs < 0.0 ? 2 : 0;
    }
    if (u01(rng) < 0.02) dyn = 4;
    d.dyn_prop = static_cast<std::int8_t>(dyn);
    // Quality fields, as the real sweeps distribute them.
    const bool clutter = source == ClusterSource::kClutter;
    int ambig = 3;
    if (u01(rng) < (clutter ? 0.3 : 0.04)) ambig = Pick<int>(rng, {{0, 0.5}, {1, 0.4}, {2, 0.1}});
    d.ambig_state = static_cast<std::int8_t>(ambig);
    d.is_quality_valid = 1;
    const double f = cfg.flag_fraction;
    int invalid = 0;
    if (clutter) {
      invalid = Pick<int>(rng, {{0, 0.35 / std::max(f, 1e-3)}, {4, 0.25}, {9, 0.1}, {11, 0.2}, {16, 0.1}});
    } else if (source == ClusterSource::kGhost && u01(rng) < 0.5 * f) {
      invalid = 6;
    } else if (in_near && r > 95.0 && u01(rng) < 0.5 * f) {
      invalid = 15;
    } else if (!in_near && u01(rng) < 0.08 * f) {
      invalid = Pick<int>(rng, {{15, 0.5}, {16, 0.3}, {3, 0.2}});
    } else if (snr < cfg.pd_snr_50_db + 5.0 && u01(rng) < 0.5 * f) {
      invalid = 4;
    } else if (abs_deg > 56.0 && u01(rng) < 0.5 * f) {
      invalid = 7;
    } else if (source == ClusterSource::kUnderVehicle && u01(rng) < 0.3 * f) {
      invalid = 16;
    } else if (c.secondary && u01(rng) < 0.42 * f) {
      invalid = Pick<int>(rng, {{11, 0.45}, {9, 0.25}, {16, 0.2}, {10, 0.05}, {12, 0.05}});
    } else if (u01(rng) < 0.04 * f) {
      invalid = Pick<int>(rng, {{9, 0.4}, {11, 0.4}, {3, 0.1}, {12, 0.1}});
    }
    d.invalid_state = static_cast<std::int8_t>(invalid);
    d.pdh0 = static_cast<std::int8_t>(clutter ? Pick<int>(rng, {{1, 0.2}, {3, 0.5}, {6, 0.3}})
                                              : Pick<int>(rng, {{1, snr > 8.0 ? 0.8 : 0.5}, {3, 0.2}, {6, 0.02}}));
    // Coded standard deviations (ARS 408 table indices): grow with range and azimuth.
    auto code = [&](double base, double grow, int max) {
      return static_cast<std::int8_t>(std::min<double>(max, base + std::floor(grow + 2.0 * u01(rng))));
    };
    if (ambig == 0) {
      d.x_rms = d.y_rms = d.vx_rms = d.vy_rms = 0;
    } else {
      d.x_rms = code(19, r / 60.0, 22);
      d.y_rms = code(19, abs_deg / 12.0 + r / 70.0, 28);
      d.vx_rms = code(16, r / 100.0, 20);
      d.vy_rms = 3;
    }
    cl.truth = ClusterTruth{source, c.box};
    cl.snr_db = snr;
    clusters.push_back(cl);
  };

  const double min_gap = 0.05;
  for (const Candidate& c : cand) {
    const Eigen::Vector2d delta = c.point - s;
    const double r = delta.norm();
    if (r < cfg.min_range_m || r > reach) continue;
    const Eigen::Vector2d dir = delta / r;
    const double a = std::atan2(delta.y(), delta.x());
    bool blocked = false;
    bool through_vehicle = false;
    for (const std::size_t j : near) {
      if (static_cast<std::int32_t>(j) == c.box || extent[j].r_min >= r) continue;
      const double rel = std::remainder(a - extent[j].a0, 2 * M_PI);
      if (rel < -1e-9 || rel > extent[j].a1 - extent[j].a0 + 1e-9) continue;
      const Box& o = boxes[j];
      if (o.cls == ObjectClass::kPole || o.cls == ObjectClass::kPedestrian) continue;  // too small to shadow
      double t0 = 0, t1 = 0;
      if (!RayFootprint(s, dir, o, t0, t1) || t0 >= r - min_gap) continue;
      if (IsVehicle(o.cls)) {
        through_vehicle = true;
      } else {
        blocked = true;
        break;
      }
    }
    if (blocked) continue;
    if (through_vehicle && c.height_m > cfg.over_vehicle_height_m) {
      measure(c, c.rcs_dbsm - cfg.over_vehicle_loss_db, ClusterSource::kObject);
      continue;
    }
    if (through_vehicle) {
      if (u01(rng) >= cfg.under_vehicle_probability) continue;
      measure(c, c.rcs_dbsm - cfg.under_vehicle_loss_db, ClusterSource::kUnderVehicle);
      continue;
    }
    measure(c, c.rcs_dbsm, ClusterSource::kObject);
    // A multipath ghost: the vehicle mirrored in a facade near the sensor.
    if (IsVehicle(c.cls) && !c.secondary && u01(rng) < cfg.ghost_probability) {
      for (const std::size_t j : near) {
        const Box& w = boxes[j];
        if (w.cls != ObjectClass::kBuilding || extent[j].r_min > cfg.ghost_max_wall_distance_m) continue;
        Eigen::Vector2d corners[4];
        w.Corners(corners);
        for (int e = 0; e < 4; ++e) {
          const Eigen::Vector2d p0 = corners[e], edge = corners[(e + 1) % 4] - p0;
          const Eigen::Vector2d n = Eigen::Vector2d(edge.y(), -edge.x()).normalized();
          const double ds = n.dot(s - p0), dp = n.dot(c.point - p0);
          if (ds <= 0.0 || dp <= 0.0) continue;  // both in front of this face
          const double along = (c.point - p0).dot(edge) / edge.squaredNorm();
          if (along < 0.0 || along > 1.0) continue;
          Candidate g = c;
          g.point = c.point - 2.0 * dp * n;
          g.velocity = c.velocity - 2.0 * c.velocity.dot(n) * n;
          g.box = c.box;
          measure(g, c.rcs_dbsm - cfg.ghost_loss_db, ClusterSource::kGhost);
          e = 4;
        }
        break;
      }
    }
  }
  // Clutter: false alarms spread over the near field of view.
  const int n_clutter = cfg.clutter_per_cycle > 0.0 ? std::poisson_distribution<int>(cfg.clutter_per_cycle)(rng) : 0;
  for (int k = 0; k < n_clutter; ++k) {
    const double az = (2.0 * u01(rng) - 1.0) * cfg.near_half_fov_deg * kDeg;
    const double r_max = std::min(cfg.clutter_max_range_m, NearRangeAt(cfg, std::abs(az) / kDeg)) - 0.5;
    const double r = 1.0 + (r_max - 1.0) * std::sqrt(u01(rng));
    Candidate c;
    c.point = s + r * Eigen::Vector2d(std::cos(pose.yaw_rad + az), std::sin(pose.yaw_rad + az));
    c.velocity = Eigen::Vector2d::Zero();
    c.source = ClusterSource::kClutter;
    measure(c, -12.0 + 14.0 * u01(rng), ClusterSource::kClutter);
  }

  // The strongest max_clusters, strongest first.
  std::vector<std::size_t> order(clusters.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return clusters[a].snr_db > clusters[b].snr_db; });
  if (order.size() > static_cast<std::size_t>(cfg.max_clusters))
    order.resize(static_cast<std::size_t>(cfg.max_clusters));
  out.clear();
  if (truth) truth->clear();
  for (const std::size_t k : order) {
    RadarDetection d = clusters[k].d;
    d.id = static_cast<std::int16_t>(out.size());
    out.push_back(d);
    if (truth) truth->push_back(clusters[k].truth);
  }
}

}  // namespace parmg::sim
