// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/sim/radar_sim.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "parmg/core/rules.hpp"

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

// Where a candidate lies in the sensor's field of view and how strongly it returns there.
struct Sighting {
  double r = 0.0;        // range
  double az = 0.0;       // azimuth, sensor frame
  double abs_deg = 0.0;  // |azimuth| in degrees
  bool in_near = false;  // within the near scan (else the far one)
  double rcs = 0.0;      // fluctuated RCS
  double snr = 0.0;
};

// What stands between the sensor and a candidate.
enum class Occlusion : std::uint8_t { kClear, kThroughVehicle, kBlocked };

// One radar cycle, step by step: the boxes in reach, their scattering centres, what of them is
// seen and measured (with ghosts), the clutter, and the strongest clusters reported.
class CycleSimulator {
 public:
  CycleSimulator(const RadarSimConfig& cfg, const std::vector<Box>& boxes,
                 const std::vector<Eigen::Vector2d>& velocities, const RadarPose& pose, std::mt19937_64& rng)
      : cfg_(cfg),
        boxes_(boxes),
        velocities_(velocities),
        pose_(pose),
        rng_(rng),
        s_(pose.position),
        cy_(std::cos(pose.yaw_rad)),
        sy_(std::sin(pose.yaw_rad)),
        reach_(std::max(cfg.far_range_m, cfg.near_range_m)) {}

  void FindNearBoxes();
  void AddScatteringCentres();
  void MeasureCandidates();
  void AddClutter();
  void KeepStrongest(std::vector<RadarDetection>& out, std::vector<ClusterTruth>* truth) const;

 private:
  Eigen::Vector2d ToSensor(const Eigen::Vector2d& w) const;
  void AddBoxCentres(std::size_t i);
  void AddFaceCentres(std::size_t i, const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, bool moving_class,
                      bool& first);
  Occlusion OcclusionOf(const Candidate& c, const Eigen::Vector2d& delta, double r) const;
  void AddGhost(const Candidate& c);
  void Measure(const Candidate& c, double rcs_true, ClusterSource source);
  bool Detect(const Candidate& c, double rcs_true, ClusterSource source, Sighting& v);
  double MeasurePosition(const Sighting& v, RadarDetection& d);
  double MeasureDoppler(const Candidate& c, double r, double am, RadarDetection& d);
  int DynProp(const Candidate& c, ClusterSource source, double v_abs);
  void SetQualityFields(const Candidate& c, ClusterSource source, const Sighting& v, RadarDetection& d);
  int InvalidState(const Candidate& c, ClusterSource source, const Sighting& v);
  void SetCodedDeviations(int ambig, const Sighting& v, RadarDetection& d);

  const RadarSimConfig& cfg_;
  const std::vector<Box>& boxes_;
  const std::vector<Eigen::Vector2d>& velocities_;
  const RadarPose& pose_;
  std::mt19937_64& rng_;
  std::uniform_real_distribution<double> u01_{0.0, 1.0};
  std::normal_distribution<double> gauss_{0.0, 1.0};
  const Eigen::Vector2d s_;
  const double cy_, sy_;
  const double reach_;
  std::vector<Extent> extent_;
  std::vector<std::size_t> near_;
  std::vector<Candidate> cand_;
  std::vector<Cluster> clusters_;
};

// A world point in the sensor frame.
Eigen::Vector2d CycleSimulator::ToSensor(const Eigen::Vector2d& w) const {
  const Eigen::Vector2d q = w - s_;
  return Eigen::Vector2d(cy_ * q.x() + sy_ * q.y(), -sy_ * q.x() + cy_ * q.y());
}

// Polar extents of the boxes near enough to matter.
void CycleSimulator::FindNearBoxes() {
  extent_.assign(boxes_.size(), Extent{0, 0, 1e18});
  for (std::size_t i = 0; i < boxes_.size(); ++i) {
    const Box& b = boxes_[i];
    const double radius = std::hypot(b.half_length_m, b.half_width_m);
    const double dc = (b.center - s_).norm();
    if (dc - radius > reach_ || b.Contains(s_)) continue;
    double a0 = 0, a1 = 0;
    AngularExtent(b, s_, a0, a1);
    extent_[i] = Extent{a0, a1, std::max(0.0, dc - radius)};
    near_.push_back(i);
  }
}

// Scattering centres on the faces that look at the sensor, with the height of their box.
void CycleSimulator::AddScatteringCentres() {
  for (const std::size_t i : near_) AddBoxCentres(i);
  for (Candidate& c : cand_) c.height_m = c.box >= 0 ? boxes_[static_cast<std::size_t>(c.box)].z_max_m : 0.0;
}

// The scattering centres of box i: one for small objects, else a vehicle's nearest corner and its facing faces.
void CycleSimulator::AddBoxCentres(std::size_t i) {
  const Box& b = boxes_[i];
  const Eigen::Vector2d v = velocities_[i];
  const bool small = b.cls == ObjectClass::kPole || b.cls == ObjectClass::kPedestrian;
  const bool vehicle = IsVehicle(b.cls);
  const bool moving_class = b.cls == ObjectClass::kCar || b.cls == ObjectClass::kPedestrian;
  if (small) {
    // One centre, on the side facing the sensor.
    const Eigen::Vector2d toward = (s_ - b.center).normalized();
    cand_.push_back(Candidate{b.center + toward * b.half_width_m, v, b.rcs_dbsm, static_cast<std::int32_t>(i),
                              ClusterSource::kObject, false, b.cls, moving_class});
    return;
  }
  Eigen::Vector2d corners[4];
  b.Corners(corners);
  bool first = true;
  if (vehicle) {
    // The corner nearest the sensor is the strongest reflector of a car.
    std::size_t k = 0;
    for (std::size_t j = 1; j < 4; ++j)
      if ((corners[j] - s_).squaredNorm() < (corners[k] - s_).squaredNorm()) k = j;
    cand_.push_back(Candidate{corners[k], v, b.rcs_dbsm + cfg_.corner_gain_db, static_cast<std::int32_t>(i),
                              ClusterSource::kObject, false, b.cls, moving_class});
    first = false;
  }
  for (int e = 0; e < 4; ++e) AddFaceCentres(i, corners[e], corners[(e + 1) % 4], moving_class, first);
}

// Scattering centres spread along the face p0-p1 of box i, if it faces the sensor.
void CycleSimulator::AddFaceCentres(std::size_t i, const Eigen::Vector2d& p0, const Eigen::Vector2d& p1,
                                    bool moving_class, bool& first) {
  const Box& b = boxes_[i];
  const Eigen::Vector2d v = velocities_[i];
  const Eigen::Vector2d edge = p1 - p0;
  const Eigen::Vector2d normal = Eigen::Vector2d(edge.y(), -edge.x()).normalized();  // outward (ccw corners)
  const Eigen::Vector2d mid = 0.5 * (p0 + p1);
  const double facing = normal.dot((s_ - mid).normalized());
  if (facing <= 0.02) return;
  const double a0 = std::atan2(p0.y() - s_.y(), p0.x() - s_.x());
  const double a1 = std::atan2(p1.y() - s_.y(), p1.x() - s_.x());
  const double span_deg = std::abs(std::remainder(a1 - a0, 2 * M_PI)) / kDeg;
  const double length = edge.norm();
  const double expected = std::min(span_deg / cfg_.scatter_spacing_deg, length / cfg_.scatter_min_spacing_m);
  int n = static_cast<int>(expected);
  if (u01_(rng_) < expected - n) ++n;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d p = p0 + edge * u01_(rng_);
    const double incidence = std::max(0.05, normal.dot((s_ - p).normalized()));
    const double rcs = b.rcs_dbsm + 20.0 * cfg_.incidence_exponent * std::log10(incidence);
    cand_.push_back(
        Candidate{p, v, rcs, static_cast<std::int32_t>(i), ClusterSource::kObject, !first, b.cls, moving_class});
    first = false;
  }
}

// Visibility of every candidate (shadowed, under or over a vehicle), its measurement, and ghosts of vehicles.
void CycleSimulator::MeasureCandidates() {
  for (const Candidate& c : cand_) {
    const Eigen::Vector2d delta = c.point - s_;
    const double r = delta.norm();
    if (r < cfg_.min_range_m || r > reach_) continue;
    const Occlusion occlusion = OcclusionOf(c, delta, r);
    if (occlusion == Occlusion::kBlocked) continue;
    const bool through_vehicle = occlusion == Occlusion::kThroughVehicle;
    if (through_vehicle && c.height_m > cfg_.over_vehicle_height_m) {
      Measure(c, c.rcs_dbsm - cfg_.over_vehicle_loss_db, ClusterSource::kObject);
      continue;
    }
    if (through_vehicle) {
      if (u01_(rng_) >= cfg_.under_vehicle_probability) continue;
      Measure(c, c.rcs_dbsm - cfg_.under_vehicle_loss_db, ClusterSource::kUnderVehicle);
      continue;
    }
    Measure(c, c.rcs_dbsm, ClusterSource::kObject);
    // A multipath ghost: the vehicle mirrored in a facade near the sensor.
    if (IsVehicle(c.cls) && !c.secondary && u01_(rng_) < cfg_.ghost_probability) AddGhost(c);
  }
}

// Whether a building blocks the line of sight to c (at range r along delta), or only vehicles cross it.
Occlusion CycleSimulator::OcclusionOf(const Candidate& c, const Eigen::Vector2d& delta, double r) const {
  const double min_gap = 0.05;
  const Eigen::Vector2d dir = delta / r;
  const double a = std::atan2(delta.y(), delta.x());
  bool through_vehicle = false;
  for (const std::size_t j : near_) {
    if (static_cast<std::int32_t>(j) == c.box || extent_[j].r_min >= r) continue;
    const double rel = std::remainder(a - extent_[j].a0, 2 * M_PI);
    if (rel < -1e-9 || rel > extent_[j].a1 - extent_[j].a0 + 1e-9) continue;
    const Box& o = boxes_[j];
    if (o.cls == ObjectClass::kPole || o.cls == ObjectClass::kPedestrian) continue;  // too small to shadow
    double t0 = 0, t1 = 0;
    if (!RayFootprint(s_, dir, o, t0, t1) || t0 >= r - min_gap) continue;
    if (IsVehicle(o.cls)) {
      through_vehicle = true;
    } else {
      return Occlusion::kBlocked;
    }
  }
  return through_vehicle ? Occlusion::kThroughVehicle : Occlusion::kClear;
}

// Measures the mirror image of c in the first face of the first nearby building that reflects it.
void CycleSimulator::AddGhost(const Candidate& c) {
  for (const std::size_t j : near_) {
    const Box& w = boxes_[j];
    if (w.cls != ObjectClass::kBuilding || extent_[j].r_min > cfg_.ghost_max_wall_distance_m) continue;
    Eigen::Vector2d corners[4];
    w.Corners(corners);
    for (int e = 0; e < 4; ++e) {
      const Eigen::Vector2d p0 = corners[e], edge = corners[(e + 1) % 4] - p0;
      const Eigen::Vector2d n = Eigen::Vector2d(edge.y(), -edge.x()).normalized();
      const double ds = n.dot(s_ - p0), dp = n.dot(c.point - p0);
      if (ds <= 0.0 || dp <= 0.0) continue;  // both in front of this face
      const double along = (c.point - p0).dot(edge) / edge.squaredNorm();
      if (along < 0.0 || along > 1.0) continue;
      Candidate g = c;
      g.point = c.point - 2.0 * dp * n;
      g.velocity = c.velocity - 2.0 * c.velocity.dot(n) * n;
      g.box = c.box;
      Measure(g, c.rcs_dbsm - cfg_.ghost_loss_db, ClusterSource::kGhost);
      e = 4;
    }
    break;
  }
}

// Visibility, detection and measurement of one candidate: a cluster, if the radar reports it.
void CycleSimulator::Measure(const Candidate& c, double rcs_true, ClusterSource source) {
  Sighting v;
  if (!Detect(c, rcs_true, source, v)) return;
  Cluster cl;
  RadarDetection& d = cl.d;
  const double am = MeasurePosition(v, d);
  const double v_abs = MeasureDoppler(c, v.r, am, d);
  d.dyn_prop = static_cast<std::int8_t>(DynProp(c, source, v_abs));
  SetQualityFields(c, source, v, d);
  cl.truth = ClusterTruth{source, c.box};
  cl.snr_db = v.snr;
  clusters_.push_back(cl);
}

// Whether c is in a field of view and detected (clutter always is); fills in where and how strong.
bool CycleSimulator::Detect(const Candidate& c, double rcs_true, ClusterSource source, Sighting& v) {
  const Eigen::Vector2d q = ToSensor(c.point);
  v.r = q.norm();
  v.az = std::atan2(q.y(), q.x());
  v.abs_deg = std::abs(v.az) / kDeg;
  v.in_near = v.abs_deg <= cfg_.near_half_fov_deg && v.r <= NearRangeAt(cfg_, v.abs_deg);
  const bool in_far = v.abs_deg <= cfg_.far_half_fov_deg && v.r <= cfg_.far_range_m;
  if (v.r < cfg_.min_range_m || (!v.in_near && !in_far)) return false;
  v.rcs = rcs_true + cfg_.rcs_fluctuation_db * gauss_(rng_);
  const double rolloff = cfg_.antenna_rolloff_db * std::pow(v.abs_deg / cfg_.near_half_fov_deg, 2);
  v.snr = v.rcs + 40.0 * std::log10(cfg_.snr_reference_range_m / v.r) - rolloff + (v.in_near ? 0.0 : cfg_.far_gain_db);
  const double pd = Probability((v.snr - cfg_.pd_snr_50_db) / cfg_.pd_slope_db);  // logistic in the SNR
  if (source != ClusterSource::kClutter && u01_(rng_) >= pd) return false;
  return true;
}

// The measured position (range and azimuth noise, quantised x/y) and RCS; returns the measured azimuth.
double CycleSimulator::MeasurePosition(const Sighting& v, RadarDetection& d) {
  const double sr = v.in_near ? cfg_.sigma_range_near_m : cfg_.sigma_range_far_m;
  const double sa = (v.in_near ? SigmaAzimuthNearDeg(cfg_, v.abs_deg) : cfg_.sigma_azimuth_far_deg) * kDeg;
  const double rm = std::max(cfg_.min_range_m, v.r + sr * gauss_(rng_));
  const double am = v.az + sa * gauss_(rng_);
  d.x_m = static_cast<float>(Quantise(rm * std::cos(am), cfg_.xy_step_m));
  d.y_m = static_cast<float>(Quantise(rm * std::sin(am), cfg_.xy_step_m));
  d.z_m = 0.0F;
  d.rcs_dbsm = static_cast<float>(Quantise(v.rcs, cfg_.rcs_step_db));
  return am;
}

// Doppler: radial speeds along the line of sight, split into x/y of the sensor frame; returns the
// reflector's own radial speed.
double CycleSimulator::MeasureDoppler(const Candidate& c, double r, double am, RadarDetection& d) {
  const Eigen::Vector2d los = (c.point - s_) / std::max(r, 1e-6);
  const double v_abs = c.velocity.dot(los);
  const double v_rel = (c.velocity - pose_.velocity).dot(los);
  d.vx_mps = static_cast<float>(Quantise(v_rel * std::cos(am), cfg_.v_step_mps));
  d.vy_mps = static_cast<float>(Quantise(v_rel * std::sin(am), cfg_.v_step_mps));
  const double v_comp = v_abs + cfg_.v_comp_noise_mps * gauss_(rng_);
  d.vx_comp_mps = static_cast<float>(v_comp * std::cos(am));
  d.vy_comp_mps = static_cast<float>(v_comp * std::sin(am));
  return v_abs;
}

// dyn_prop (ARS 408: 0 moving, 1 stationary, 2 oncoming, 3 stationary candidate, 4 unknown,
// 5 crossing stationary, 6 crossing moving, 7 stopped).
int CycleSimulator::DynProp(const Candidate& c, ClusterSource source, double v_abs) {
  const double speed = c.velocity.norm();
  int dyn = 1;
  if (source == ClusterSource::kClutter) {
    dyn = Pick<int>(rng_, {{1, 0.5}, {3, 0.35}, {4, 0.15}});
  } else if (speed < 0.3) {
    dyn = c.moving_class ? 7 : Pick<int>(rng_, {{1, 0.66}, {3, 0.32}, {7, 0.02}});
  } else if (std::abs(v_abs) < 0.4 * speed) {
    dyn = 6;
  } else {
    dyn = v_abs < 0.0 ? 2 : 0;
  }
  if (u01_(rng_) < 0.02) dyn = 4;
  return dyn;
}

// Quality fields, as the real sweeps distribute them.
void CycleSimulator::SetQualityFields(const Candidate& c, ClusterSource source, const Sighting& v, RadarDetection& d) {
  const bool clutter = source == ClusterSource::kClutter;
  int ambig = 3;
  if (u01_(rng_) < (clutter ? 0.3 : 0.04)) ambig = Pick<int>(rng_, {{0, 0.5}, {1, 0.4}, {2, 0.1}});
  d.ambig_state = static_cast<std::int8_t>(ambig);
  d.is_quality_valid = 1;
  d.invalid_state = static_cast<std::int8_t>(InvalidState(c, source, v));
  d.pdh0 = static_cast<std::int8_t>(clutter ? Pick<int>(rng_, {{1, 0.2}, {3, 0.5}, {6, 0.3}})
                                            : Pick<int>(rng_, {{1, v.snr > 8.0 ? 0.8 : 0.5}, {3, 0.2}, {6, 0.02}}));
  SetCodedDeviations(ambig, v, d);
}

// invalid_state: the first of the reasons that applies, each with its probability.
int CycleSimulator::InvalidState(const Candidate& c, ClusterSource source, const Sighting& v) {
  const bool clutter = source == ClusterSource::kClutter;
  const double f = cfg_.flag_fraction;
  int invalid = 0;
  if (clutter) {
    invalid = Pick<int>(rng_, {{0, 0.35 / std::max(f, 1e-3)}, {4, 0.25}, {9, 0.1}, {11, 0.2}, {16, 0.1}});
  } else if (source == ClusterSource::kGhost && u01_(rng_) < 0.5 * f) {
    invalid = 6;
  } else if (v.in_near && v.r > 95.0 && u01_(rng_) < 0.5 * f) {
    invalid = 15;
  } else if (!v.in_near && u01_(rng_) < 0.08 * f) {
    invalid = Pick<int>(rng_, {{15, 0.5}, {16, 0.3}, {3, 0.2}});
  } else if (v.snr < cfg_.pd_snr_50_db + 5.0 && u01_(rng_) < 0.5 * f) {
    invalid = 4;
  } else if (v.abs_deg > 56.0 && u01_(rng_) < 0.5 * f) {
    invalid = 7;
  } else if (source == ClusterSource::kUnderVehicle && u01_(rng_) < 0.3 * f) {
    invalid = 16;
  } else if (c.secondary && u01_(rng_) < 0.42 * f) {
    invalid = Pick<int>(rng_, {{11, 0.45}, {9, 0.25}, {16, 0.2}, {10, 0.05}, {12, 0.05}});
  } else if (u01_(rng_) < 0.04 * f) {
    invalid = Pick<int>(rng_, {{9, 0.4}, {11, 0.4}, {3, 0.1}, {12, 0.1}});
  }
  return invalid;
}

// Coded standard deviations (ARS 408 table indices): grow with range and azimuth.
void CycleSimulator::SetCodedDeviations(int ambig, const Sighting& v, RadarDetection& d) {
  auto code = [&](double base, double grow, int max) {
    return static_cast<std::int8_t>(std::min<double>(max, base + std::floor(grow + 2.0 * u01_(rng_))));
  };
  if (ambig == 0) {
    d.x_rms = d.y_rms = d.vx_rms = d.vy_rms = 0;
  } else {
    d.x_rms = code(19, v.r / 60.0, 22);
    d.y_rms = code(19, v.abs_deg / 12.0 + v.r / 70.0, 28);
    d.vx_rms = code(16, v.r / 100.0, 20);
    d.vy_rms = 3;
  }
}

// Clutter: false alarms spread over the near field of view.
void CycleSimulator::AddClutter() {
  const int n_clutter = cfg_.clutter_per_cycle > 0.0 ? std::poisson_distribution<int>(cfg_.clutter_per_cycle)(rng_) : 0;
  for (int k = 0; k < n_clutter; ++k) {
    const double az = (2.0 * u01_(rng_) - 1.0) * cfg_.near_half_fov_deg * kDeg;
    const double r_max = std::min(cfg_.clutter_max_range_m, NearRangeAt(cfg_, std::abs(az) / kDeg)) - 0.5;
    const double r = 1.0 + (r_max - 1.0) * std::sqrt(u01_(rng_));
    Candidate c;
    c.point = s_ + r * Eigen::Vector2d(std::cos(pose_.yaw_rad + az), std::sin(pose_.yaw_rad + az));
    c.velocity = Eigen::Vector2d::Zero();
    c.source = ClusterSource::kClutter;
    Measure(c, -12.0 + 14.0 * u01_(rng_), ClusterSource::kClutter);
  }
}

// The strongest max_clusters, strongest first, numbered in that order.
void CycleSimulator::KeepStrongest(std::vector<RadarDetection>& out, std::vector<ClusterTruth>* truth) const {
  std::vector<std::size_t> order(clusters_.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return clusters_[a].snr_db > clusters_[b].snr_db; });
  if (order.size() > static_cast<std::size_t>(cfg_.max_clusters))
    order.resize(static_cast<std::size_t>(cfg_.max_clusters));
  out.clear();
  if (truth) truth->clear();
  for (const std::size_t k : order) {
    RadarDetection d = clusters_[k].d;
    d.id = static_cast<std::int16_t>(out.size());
    out.push_back(d);
    if (truth) truth->push_back(clusters_[k].truth);
  }
}

}  // namespace

void SimulateRadarCycle(const RadarSimConfig& cfg, const std::vector<Box>& boxes,
                        const std::vector<Eigen::Vector2d>& velocities, const RadarPose& pose, std::mt19937_64& rng,
                        std::vector<RadarDetection>& out, std::vector<ClusterTruth>* truth) {
  CycleSimulator sim(cfg, boxes, velocities, pose, rng);
  sim.FindNearBoxes();
  sim.AddScatteringCentres();
  sim.MeasureCandidates();
  sim.AddClutter();
  sim.KeepStrongest(out, truth);
}

}  // namespace parmg::sim
