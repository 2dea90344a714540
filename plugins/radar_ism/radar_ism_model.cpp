// SPDX-License-Identifier: BSD-3-Clause
// The reference radar inverse sensor model (RADAR_ISM.md section 3, docs/radar-ism.md): a
// Gaussian occupied area in the sensor's polar coordinates, weighted by RCS and cut at k·σ, and a
// penetration-aware empty area of beams and cones whose free probability fades with range.
// Built as a plugin against the public headers only, exactly as a vendor's model would be.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <utility>
#include <vector>

#include "logit_kernel.hpp"
#include "parmg/model/model_helpers.hpp"
#include "parmg/model/sensor_model.hpp"

namespace parmg::plugins {
namespace {

using ism::Degrees;
using ism::Logit;
using ism::Probability;
using ism::Radians;

// ARS 408-21 Cluster_2_Quality: DistLong_rms / DistLat_rms codes 0 ... 30 are upper bounds of the
// standard deviation in metres (Continental ARS 408 technical documentation, table of the linear
// RMS values); 31 is invalid.
constexpr double kRmsCodeMetres[31] = {0.005, 0.006, 0.008, 0.011, 0.014, 0.018, 0.023, 0.029, 0.038, 0.049, 0.063,
                                       0.081, 0.105, 0.135, 0.174, 0.224, 0.288, 0.371, 0.478, 0.616, 0.794, 1.023,
                                       1.317, 1.697, 2.187, 2.817, 3.630, 4.676, 6.025, 7.762, 10.000};

using ism::PiecewiseLinear;

}  // namespace

/// Parameters of the model; defaults are the ARS 408-21 figures (config/nuscenes.yaml cites them).
struct RadarIsmParams {
  double sigma_range_near_m = 0.10;
  double sigma_range_far_m = 0.40;
  std::vector<double> sigma_azimuth_near_at_deg = {0.0, 45.0, 60.0};
  std::vector<double> sigma_azimuth_near_deg = {0.3, 1.0, 5.0};
  double sigma_azimuth_far_deg = 0.1;
  double near_half_fov_deg = 60.0;
  std::vector<double> near_range_at_deg = {0.0, 45.0, 60.0};
  std::vector<double> near_range_m = {70.0, 70.0, 20.0};
  double far_half_fov_deg = 9.0;
  double far_range_m = 250.0;
  double max_range_m = 100.0;
  double k_sigma = 2.5;
  double p_hit = 0.7;
  double rcs_0_dbsm = 0.0;
  double rcs_scale_db = 5.0;
  double p_free_near = 0.35;
  double free_range_scale_m = 25.0;
  double max_cone_gap_deg = 30.0;
  // Half-width of a free beam in σ_θ of its target; NaN (the default, the thesis): k_sigma, as
  // wide as the occupied area.
  double free_beam_k_sigma = std::numeric_limits<double>::quiet_NaN();
  // Truncation of the occupied area at this Mahalanobis distance (<= k_sigma); NaN (the default,
  // the thesis): k_sigma.
  double occupied_k_sigma = std::numeric_limits<double>::quiet_NaN();
  // A target whose azimuth σ exceeds this gives occupied evidence weighted by (this / σ_θ): its
  // footprint is spread over more cells, so each holds less. +inf (the default, the thesis): off.
  double spread_sigma_azimuth_deg = std::numeric_limits<double>::infinity();
  double penetration = 1.0;
  // Targets at least this strong block the wave: no free evidence past them (beams and cones).
  // +inf (the default, the thesis): every target lets the wave through.
  double block_rcs_dbsm = std::numeric_limits<double>::infinity();
  // Targets weaker than this (clutter, multipath ghosts) give occupied evidence only: no beam and
  // no cone. -inf (the default, the thesis): every target frees the space before it.
  double beam_min_rcs_dbsm = -std::numeric_limits<double>::infinity();
  // datasheet: σ from the datasheet tables; rms_codes: from the detection's x_rms / y_rms codes
  // where they are present (valid and not all zero), rotated into range and azimuth.
  bool accuracy_from_rms = false;
  // Negative information (docs/radar-ism.md, "Negative information"): where a line-of-sight scan
  // has no detection in a direction, free evidence log(1 - P_d(r)) out to the field of view, with
  // P_d(r) = detection_probability · logistic(40 log10(detection_range_m / r) / detection_slope_db)
  // the chance that a surface cell in view returns a detection in one scan. 0 (the default, the
  // thesis): off. Detections within max(negative_window_deg, negative_window_m / r) of a direction
  // end its negative information negative_margin_m short of them.
  double detection_probability = 0.0;
  double detection_range_m = 70.0;
  double detection_slope_db = 3.0;
  double negative_window_deg = 2.0;
  double negative_window_m = 1.0;
  double negative_margin_m = 1.0;
  double p_min = 9e-4;
  double p_max = 0.9991;
  double azimuth_step_deg = 0.1;
  double range_step_m = 0.05;
  double patch_bins_per_sigma = 4.0;
};

class RadarIsmModel final : public SensorModel {
 public:
  explicit RadarIsmModel(const ModelParams& params) : p_(Read(params)) {
    grid_ = SymmetricPolarGrid(Radians(std::max(p_.near_half_fov_deg, p_.far_half_fov_deg)),
                               Radians(p_.azimuth_step_deg), p_.max_range_m, p_.range_step_m);
    const std::uint32_t bins = grid_.azimuth_bins;
    // Field of view per azimuth bin, and the free evidence per range bin: fixed for the model.
    coverage_m_.resize(bins);
    for (std::uint32_t k = 0; k < bins; ++k) coverage_m_[k] = static_cast<float>(Coverage(std::abs(BinCentre(k))));
    free_los_.resize(grid_.range_bins);
    free_nlos_.resize(grid_.range_bins);
    for (std::uint32_t k = 0; k < grid_.range_bins; ++k) {
      const double r = (k + 0.5) * p_.range_step_m;
      const double p_free = 0.5 - (0.5 - p_.p_free_near) * std::exp(-r / p_.free_range_scale_m);
      free_los_[k] = static_cast<float>(Logit(std::clamp(p_free, p_.p_min, p_.p_max)));
      free_nlos_[k] = static_cast<float>(p_.penetration * free_los_[k]);
      // With negative information the table past line of sight is the evidence of no detection.
      if (p_.detection_probability > 0.0) free_nlos_[k] = static_cast<float>(NoDetectionLogOdds(r));
    }
    patch_bins_ = ism::PatchBins(p_.k_sigma, p_.patch_bins_per_sigma);
    profile_.resize(patch_bins_);
    for (std::uint32_t i = 0; i < patch_bins_; ++i) {
      const double d = ism::PatchBinCentreSigmas(i, patch_bins_, p_.k_sigma);
      profile_[i] = std::exp(-d * d / 2.0);
    }
    // The Gaussian's distinct values over a patch: g(i, j) for i <= j < (n + 1) / 2 (the patch is
    // symmetric in both axes and g(i, j) = g(j, i)), and 1 where it lies within the k·σ
    // truncation (0 beyond: no evidence; truncated at Mahalanobis distance k, 95.6 % of the mass
    // at k = 2.5, docs/radar-ism.md: g < exp(-k²/2) is nothing).
    const std::uint32_t half = (patch_bins_ + 1) / 2;
    const double k_occ = std::min(p_.occupied_k_sigma, p_.k_sigma);
    const double g_min = std::exp(-k_occ * k_occ / 2.0) * (1.0 - 1e-9);
    for (std::uint32_t i = 0; i < half; ++i) {
      for (std::uint32_t j = i; j < half; ++j) {
        const double g = profile_[i] * profile_[j];
        distinct_g_.push_back(g);
        kept_.push_back(g >= g_min ? 1 : 0);
      }
    }
  }

  [[nodiscard]] PolarGrid Grid() const override { return grid_; }

  void Evaluate(const RadarScan& scan, const std::vector<std::uint8_t>& dynamic, PolarEvidence& out) const override {
    std::copy(free_los_.begin(), free_los_.end(), out.free_los_log_odds.begin());
    std::copy(free_nlos_.begin(), free_nlos_.end(), out.free_nlos_log_odds.begin());
    const std::uint32_t bins = grid_.azimuth_bins;
    // Per-scan scratch; thread_local keeps Evaluate const, reentrant and allocation-free once warm.
    thread_local std::vector<Target> targets;
    thread_local std::vector<float> block;
    thread_local std::vector<float> cone_los;
    thread_local std::vector<float> opaque;  // per bin: the nearest reach of a blocking target
    targets.clear();
    block.assign(bins, std::numeric_limits<float>::infinity());
    opaque.assign(bins, std::numeric_limits<float>::infinity());
    cone_los.assign(bins, 0.0F);

    for (std::size_t i = 0; i < scan.detections.size(); ++i) {
      const RadarDetection& d = scan.detections[i];
      const auto [r, a] = ism::ToPolar(d);
      const double abs_deg = Degrees(std::abs(a));
      const bool near =
          abs_deg <= p_.near_half_fov_deg && r <= PiecewiseLinear(p_.near_range_at_deg, p_.near_range_m, abs_deg);
      const bool far = abs_deg <= p_.far_half_fov_deg && r <= p_.far_range_m;
      if (!(near || far) || r > p_.max_range_m || r <= 0.0) continue;  // evidence only inside the field of view
      Target t;
      t.range_m = r;
      t.azimuth_rad = a;
      t.sigma_range_m = near ? p_.sigma_range_near_m : p_.sigma_range_far_m;
      t.sigma_azimuth_rad =
          Radians(near ? PiecewiseLinear(p_.sigma_azimuth_near_at_deg, p_.sigma_azimuth_near_deg, abs_deg)
                       : p_.sigma_azimuth_far_deg);
      if (p_.accuracy_from_rms && d.x_rms >= 0 && d.x_rms < 31 && d.y_rms >= 0 && d.y_rms < 31 &&
          (d.x_rms != 0 || d.y_rms != 0)) {
        // Var along the bearing and across it from the sensor-frame x/y deviations.
        const double sx = kRmsCodeMetres[d.x_rms], sy = kRmsCodeMetres[d.y_rms];
        const double c = std::cos(a), s = std::sin(a);
        t.sigma_range_m = std::sqrt(c * c * sx * sx + s * s * sy * sy);
        t.sigma_azimuth_rad = std::sqrt(s * s * sx * sx + c * c * sy * sy) / r;
      }
      t.rcs_weight = 0.5 + Probability((static_cast<double>(d.rcs_dbsm) - p_.rcs_0_dbsm) / p_.rcs_scale_db);
      t.dynamic = ism::IsDynamic(dynamic, i);
      t.blocks = static_cast<double>(d.rcs_dbsm) >= p_.block_rcs_dbsm;
      t.frees = static_cast<double>(d.rcs_dbsm) >= p_.beam_min_rcs_dbsm;
      targets.push_back(t);
    }

    // Occupied area: a k·σ box of the separable Gaussian, p = 0.5 + (p_hit - 0.5)·w·g, as
    // log-odds: the distinct values of every target's patch in one vectorised pass (libmvec),
    // a row of them per target; AddPatch puts 0 outside the truncation.
    thread_local std::vector<float> logits;
    thread_local std::vector<double> excess;
    const std::size_t m = distinct_g_.size();
    logits.resize(m * targets.size());
    excess.resize(targets.size());
    const double spread_rad = Radians(p_.spread_sigma_azimuth_deg);
    for (std::size_t i = 0; i < targets.size(); ++i) {
      const double spread = std::min(1.0, spread_rad / targets[i].sigma_azimuth_rad);
      excess[i] = (p_.p_hit - 0.5) * targets[i].rcs_weight * spread;
    }
    PatchLogOdds(distinct_g_.data(), m, excess.data(), targets.size(), p_.p_min, p_.p_max, logits.data());
    thread_local std::vector<float> quarter;
    quarter.resize(static_cast<std::size_t>((patch_bins_ + 1) / 2) * ((patch_bins_ + 1) / 2));
    for (std::size_t i = 0; i < targets.size(); ++i) AddPatch(targets[i], logits.data() + i * m, quarter.data(), out);

    // Empty area, beams: up to r_i - kσ_r within kσ_θ of every target; the nearest one blocks sight.
    for (const Target& t : targets) {
      if (!t.frees) continue;
      const float reach = ism::FreeReach(t.range_m, t.sigma_range_m, p_.k_sigma);
      const double half_width = p_.free_beam_k_sigma * t.sigma_azimuth_rad;
      ism::ForAzimuthBins(grid_, t.azimuth_rad - half_width, t.azimuth_rad + half_width, [&](std::uint32_t k) {
        out.free_reach_m[k] = std::max(out.free_reach_m[k], reach);
        block[k] = std::min(block[k], reach);
        if (t.blocks) opaque[k] = std::min(opaque[k], reach);
      });
    }
    // Cones between azimuth neighbours with nothing between them, up to the farther target
    // (penetration) and, in line of sight, up to the nearer one.
    std::vector<std::size_t>& order = Order(targets);  // of the targets that free space
    order.erase(std::remove_if(order.begin(), order.end(), [&](std::size_t i) { return !targets[i].frees; }),
                order.end());
    for (std::size_t n = 1; n < order.size(); ++n) {
      const Target& a = targets[order[n - 1]];
      const Target& b = targets[order[n]];
      if (b.azimuth_rad - a.azimuth_rad > Radians(p_.max_cone_gap_deg)) continue;
      const Target& farther = a.range_m >= b.range_m ? a : b;
      const Target& nearer = a.range_m >= b.range_m ? b : a;
      const float los = ism::FreeReach(nearer.range_m, nearer.sigma_range_m, p_.k_sigma);
      // A blocking nearer target ends the cone at itself: nothing is seen past it.
      const float reach = nearer.blocks ? los : ism::FreeReach(farther.range_m, farther.sigma_range_m, p_.k_sigma);
      ism::ForAzimuthBins(grid_, a.azimuth_rad, b.azimuth_rad, [&](std::uint32_t k) {
        out.free_reach_m[k] = std::max(out.free_reach_m[k], reach);
        cone_los[k] = std::max(cone_los[k], los);
      });
    }
    if (p_.detection_probability > 0.0) {
      NegativeInformation(targets, block, cone_los, out);
      return;
    }
    // Line of sight ends at the first target in a direction; everything stays in the field of view.
    for (std::uint32_t k = 0; k < bins; ++k) {
      const bool beam = std::isfinite(block[k]);
      float los = std::max(beam ? block[k] : 0.0F, cone_los[k]);
      if (beam) los = std::min(los, block[k]);
      out.free_reach_m[k] = std::min(out.free_reach_m[k], coverage_m_[k]);
      out.los_reach_m[k] = std::min(los, out.free_reach_m[k]);
      // Past a blocking target in this bin the wave does not go on (line of sight still holds).
      out.free_reach_m[k] = std::max(out.los_reach_m[k], std::min(out.free_reach_m[k], opaque[k]));
    }
  }

 private:
  struct Target {
    double range_m, azimuth_rad, sigma_range_m, sigma_azimuth_rad, rcs_weight;
    bool dynamic;
    bool blocks;  // rcs >= block_rcs_dbsm
    bool frees;   // rcs >= beam_min_rcs_dbsm
  };

  // The evidence of no detection at range r: log(1 - P_d(r)) (RadarIsmParams), within the clamp.
  [[nodiscard]] double NoDetectionLogOdds(double r) const {
    const double snr_db = 40.0 * std::log10(p_.detection_range_m / std::max(r, 1e-3));
    const double pd = p_.detection_probability * Probability(snr_db / p_.detection_slope_db);
    return std::max(std::log1p(-pd), Logit(p_.p_min));
  }

  // The empty area with negative information. A direction a beam or cone covers is free in line
  // of sight up to its reach and no further (a detection hides what lies behind it). Any other
  // direction gets the evidence of no detection (the table past line of sight) from the sensor out
  // to the field of view, cut short of every detection within the window around it.
  void NegativeInformation(const std::vector<Target>& targets, const std::vector<float>& block,
                           const std::vector<float>& cone_los, PolarEvidence& out) const {
    thread_local std::vector<float> reach;
    reach = coverage_m_;
    const double window_rad = Radians(p_.negative_window_deg);
    for (const Target& t : targets) {
      const auto end = static_cast<float>(std::max(0.0, t.range_m - p_.negative_margin_m));
      const double half = std::max(window_rad, p_.negative_window_m / std::max(t.range_m, 0.1));
      ism::ForAzimuthBins(grid_, t.azimuth_rad - half, t.azimuth_rad + half,
                          [&](std::uint32_t k) { reach[k] = std::min(reach[k], end); });
    }
    for (std::uint32_t k = 0; k < grid_.azimuth_bins; ++k) {
      const bool beam = std::isfinite(block[k]);
      const float los = beam ? std::min(std::max(block[k], cone_los[k]), block[k]) : cone_los[k];
      if (los > 0.0F) {
        out.los_reach_m[k] = out.free_reach_m[k] = std::min(los, coverage_m_[k]);
      } else {
        out.los_reach_m[k] = 0.0F;
        out.free_reach_m[k] = reach[k];
      }
    }
  }

  static RadarIsmParams Read(const ModelParams& in) {
    RadarIsmParams p;
    using P = RadarIsmParams;
    ism::ReadNumbers(in, p,
                     {{"sigma_range_near_m", &P::sigma_range_near_m}, {"sigma_range_far_m", &P::sigma_range_far_m}});
    p.sigma_azimuth_near_at_deg = in.Numbers("sigma_azimuth_near_at_deg", p.sigma_azimuth_near_at_deg);
    p.sigma_azimuth_near_deg = in.Numbers("sigma_azimuth_near_deg", p.sigma_azimuth_near_deg);
    ism::ReadNumbers(
        in, p, {{"sigma_azimuth_far_deg", &P::sigma_azimuth_far_deg}, {"near_half_fov_deg", &P::near_half_fov_deg}});
    p.near_range_at_deg = in.Numbers("near_range_at_deg", p.near_range_at_deg);
    p.near_range_m = in.Numbers("near_range_m", p.near_range_m);
    ism::ReadNumbers(in, p,
                     {{"far_half_fov_deg", &P::far_half_fov_deg},
                      {"far_range_m", &P::far_range_m},
                      {"max_range_m", &P::max_range_m},
                      {"k_sigma", &P::k_sigma},
                      {"p_hit", &P::p_hit},
                      {"rcs_0_dbsm", &P::rcs_0_dbsm},
                      {"rcs_scale_db", &P::rcs_scale_db},
                      {"p_free_near", &P::p_free_near},
                      {"free_range_scale_m", &P::free_range_scale_m},
                      {"max_cone_gap_deg", &P::max_cone_gap_deg}});
    p.free_beam_k_sigma = in.Number("free_beam_k_sigma", p.k_sigma);
    p.occupied_k_sigma = in.Number("occupied_k_sigma", p.k_sigma);
    ism::ReadNumbers(in, p,
                     {{"spread_sigma_azimuth_deg", &P::spread_sigma_azimuth_deg},
                      {"penetration", &P::penetration},
                      {"block_rcs_dbsm", &P::block_rcs_dbsm},
                      {"beam_min_rcs_dbsm", &P::beam_min_rcs_dbsm}});
    const std::string empty_area = in.String("empty_area", "penetrating");
    if (empty_area == "line_of_sight") {
      p.penetration = 0.0;  // the LiDAR-style empty area: beams end at the first target
    } else if (empty_area != "penetrating") {
      in.Throw("empty_area", "must be 'penetrating' or 'line_of_sight', got '" + empty_area + "'");
    }
    const std::string accuracy = in.String("accuracy", "datasheet");
    if (accuracy == "rms_codes") {
      p.accuracy_from_rms = true;
    } else if (accuracy != "datasheet") {
      in.Throw("accuracy", "must be 'datasheet' or 'rms_codes', got '" + accuracy + "'");
    }
    ism::ReadNumbers(in, p,
                     {{"detection_probability", &P::detection_probability},
                      {"detection_range_m", &P::detection_range_m},
                      {"detection_slope_db", &P::detection_slope_db},
                      {"negative_window_deg", &P::negative_window_deg},
                      {"negative_window_m", &P::negative_window_m},
                      {"negative_margin_m", &P::negative_margin_m}});
    ism::ReadNumbers(in, p,
                     {{"p_min", &P::p_min},
                      {"p_max", &P::p_max},
                      {"azimuth_step_deg", &P::azimuth_step_deg},
                      {"range_step_m", &P::range_step_m},
                      {"patch_bins_per_sigma", &P::patch_bins_per_sigma}});
    in.CheckAllUsed();

    ism::RequirePositive(in, {{"sigma_range_near_m", p.sigma_range_near_m},
                              {"sigma_range_far_m", p.sigma_range_far_m},
                              {"sigma_azimuth_far_deg", p.sigma_azimuth_far_deg}});
    for (const double v : p.sigma_azimuth_near_deg) ism::RequirePositive(in, "sigma_azimuth_near_deg", v);
    ism::RequirePositive(in, {{"near_half_fov_deg", p.near_half_fov_deg},
                              {"far_half_fov_deg", p.far_half_fov_deg},
                              {"far_range_m", p.far_range_m},
                              {"max_range_m", p.max_range_m},
                              {"k_sigma", p.k_sigma},
                              {"rcs_scale_db", p.rcs_scale_db},
                              {"free_range_scale_m", p.free_range_scale_m},
                              {"azimuth_step_deg", p.azimuth_step_deg},
                              {"range_step_m", p.range_step_m},
                              {"patch_bins_per_sigma", p.patch_bins_per_sigma},
                              {"max_cone_gap_deg", p.max_cone_gap_deg},
                              {"free_beam_k_sigma", p.free_beam_k_sigma},
                              {"occupied_k_sigma", p.occupied_k_sigma}});
    if (!(p.spread_sigma_azimuth_deg > 0.0))
      in.Throw("spread_sigma_azimuth_deg", "must be a positive number of degrees (.inf: off)");
    if (p.occupied_k_sigma > p.k_sigma) in.Throw("occupied_k_sigma", "must not exceed k_sigma");
    ism::RequireHalfFov(in, "near_half_fov_deg", std::max(p.near_half_fov_deg, p.far_half_fov_deg));
    ism::RequireHitProbability(in, "p_hit", p.p_hit);
    ism::RequireFreeProbability(in, "p_free_near", p.p_free_near);
    if (!(p.penetration >= 0.0 && p.penetration <= 1.0)) in.Throw("penetration", "must lie in [0, 1]");
    if (!(p.detection_probability >= 0.0 && p.detection_probability < 1.0))
      in.Throw("detection_probability", "must lie in [0, 1) (0: no negative information)");
    if (p.detection_probability > 0.0 && p.penetration != 0.0)
      in.Throw("detection_probability",
               "negative information needs empty_area: line_of_sight (set it to 0 for a penetrating empty area)");
    ism::RequirePositive(in,
                         {{"detection_range_m", p.detection_range_m}, {"detection_slope_db", p.detection_slope_db}});
    if (!(std::isfinite(p.negative_window_deg) && p.negative_window_deg >= 0.0))
      in.Throw("negative_window_deg", "must be a finite number of degrees >= 0");
    if (!(std::isfinite(p.negative_window_m) && p.negative_window_m >= 0.0))
      in.Throw("negative_window_m", "must be a finite number of metres >= 0");
    if (!(std::isfinite(p.negative_margin_m) && p.negative_margin_m >= 0.0))
      in.Throw("negative_margin_m", "must be a finite number of metres >= 0");
    if (!(p.p_min > 0.0 && p.p_min < 0.5 && p.p_max > 0.5 && p.p_max < 1.0))
      in.Throw("p_min", "p_min, p_max must bracket 0.5 within (0, 1)");
    if (!std::isfinite(p.rcs_0_dbsm)) in.Throw("rcs_0_dbsm", "must be finite");
    if (std::isnan(p.block_rcs_dbsm)) in.Throw("block_rcs_dbsm", "must be a number of dBsm (.inf: nothing blocks)");
    if (std::isnan(p.beam_min_rcs_dbsm))
      in.Throw("beam_min_rcs_dbsm", "must be a number of dBsm (-.inf: every target frees space)");
    auto table = [&](const char* xs_key, const std::vector<double>& xs, const char* ys_key,
                     const std::vector<double>& ys) {
      if (xs.empty() || xs.size() != ys.size()) in.Throw(ys_key, std::string("needs one value per entry of ") + xs_key);
      if (!std::is_sorted(xs.begin(), xs.end()) || std::adjacent_find(xs.begin(), xs.end()) != xs.end()) {
        in.Throw(xs_key, "must be strictly increasing");
      }
      for (const double y : ys) {
        if (!std::isfinite(y) || y <= 0.0) in.Throw(ys_key, "values must be positive");
      }
    };
    table("sigma_azimuth_near_at_deg", p.sigma_azimuth_near_at_deg, "sigma_azimuth_near_deg", p.sigma_azimuth_near_deg);
    table("near_range_at_deg", p.near_range_at_deg, "near_range_m", p.near_range_m);
    return p;
  }

  [[nodiscard]] double BinCentre(std::uint32_t k) const {
    return grid_.azimuth_min_rad + (k + 0.5) * static_cast<double>(grid_.azimuth_step_rad);
  }

  // Range the sensor covers at |azimuth|: the larger of the near and far scans, within max_range.
  [[nodiscard]] double Coverage(double abs_azimuth_rad) const {
    const double deg = Degrees(abs_azimuth_rad);
    double r = 0.0;
    if (deg <= p_.near_half_fov_deg) r = PiecewiseLinear(p_.near_range_at_deg, p_.near_range_m, deg);
    if (deg <= p_.far_half_fov_deg) r = std::max(r, p_.far_range_m);
    return std::min(r, p_.max_range_m);
  }

  static std::vector<std::size_t>& Order(const std::vector<Target>& targets) {
    thread_local std::vector<std::size_t> order;
    order.resize(targets.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) {
      return targets[i].azimuth_rad < targets[j].azimuth_rad ||
             (targets[i].azimuth_rad == targets[j].azimuth_rad && i < j);
    });
    return order;
  }

  // 'quarter': scratch for (n + 1)² / 4 values.
  void AddPatch(const Target& t, const float* distinct, float* quarter, PolarEvidence& out) const {
    const std::uint32_t n = patch_bins_;
    // Bins are σ-sized, so g = profile[i]·profile[j] for every target: the values are the
    // target's distinct ones (Evaluate computes them), 0 outside the truncation. A quarter of the
    // patch from them, then every row: a quarter row and its mirror image.
    const std::uint32_t half = (n + 1) / 2;
    for (std::uint32_t i = 0, k = 0; i < half; ++i) {
      for (std::uint32_t j = i; j < half; ++j, ++k)
        quarter[i * half + j] = quarter[j * half + i] = kept_[k] != 0 ? distinct[k] : 0.0F;
    }
    float* v = ism::AddSquarePatch(out, {t.range_m, t.azimuth_rad, t.sigma_range_m, t.sigma_azimuth_rad}, p_.k_sigma, n,
                                   t.dynamic);
    for (std::uint32_t a = 0; a < n; ++a, v += n) {
      const float* row = quarter + static_cast<std::size_t>(a < half ? a : n - 1 - a) * half;
      std::copy(row, row + half, v);
      std::reverse_copy(row, row + (n - half), v + half);
    }
  }

  RadarIsmParams p_;
  PolarGrid grid_;
  std::vector<float> coverage_m_;
  std::vector<float> free_los_;
  std::vector<float> free_nlos_;
  std::uint32_t patch_bins_ = 0;
  std::vector<double> profile_;      // exp(-d²/2) at the bin centres, d in σ
  std::vector<double> distinct_g_;   // profile[i]·profile[j] for i <= j < (n + 1) / 2, row by row
  std::vector<unsigned char> kept_;  // 1 inside the truncation, 0 beyond
};

}  // namespace parmg::plugins

PARMG_DEFINE_SENSOR_MODEL_PLUGIN("radar_ism",
                                 "Reference radar ISM: Gaussian occupied area with RCS weight, penetration-aware "
                                 "beams and cones (ARS 408-21 defaults)",
                                 parmg::plugins::RadarIsmModel)
