// SPDX-License-Identifier: BSD-3-Clause
// A second sensor model, for a different radar: a Smartmicro UMRR-type corner radar that reports
// polar detections (range, azimuth, elevation, radial speed) with RCS in linear m². The sequence
// reader turns its polar rows into the sensor-frame detections every model gets (x, y, z from
// range/azimuth/elevation, RCS in dBsm, ego-compensated radial speed); this model then brings the
// radar's own accuracy and habits:
//  - range accuracy that grows with range (max of an absolute floor and a fraction of the range),
//    azimuth accuracy that grows as 1 / cos(azimuth) towards the edge of its ±50° field of view;
//  - an elevation gate: what it reports above the vehicle (bridges, signs) or below the road is
//    neither occupied nor does it end a beam;
//  - an RCS weight on the linear scale: w = clamp(sqrt(rcs_m2 / rcs_reference_m2), w_min, 1);
//  - a line-of-sight empty area only (no penetration, no cones): this radar reports dense
//    clusters, so beams to each detection cover the field of view without interpolation.
// Built as a plugin against the public headers only, exactly as a vendor's model would be.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "parmg/model/model_helpers.hpp"
#include "parmg/model/sensor_model.hpp"

namespace parmg::plugins {

using ism::Logit;
using ism::Radians;

/// Defaults: typical figures of a 77 GHz UMRR-type corner radar; set them from your datasheet.
struct UmrrParams {
  double half_fov_deg = 50.0;
  double max_range_m = 55.0;
  double sigma_range_m = 0.15;          ///< floor of the range accuracy
  double sigma_range_fraction = 0.005;  ///< σ_r = max(sigma_range_m, fraction · r)
  double sigma_azimuth_deg = 0.5;       ///< at boresight; / cos(azimuth) off axis
  double min_z_m = -0.5;                ///< elevation gate, sensor frame
  double max_z_m = 2.5;
  double k_sigma = 2.0;
  double p_hit = 0.75;
  double rcs_reference_m2 = 1.0;  ///< w = clamp(sqrt(rcs / reference), rcs_weight_min, 1)
  double rcs_weight_min = 0.3;
  double p_free = 0.4;
  double azimuth_step_deg = 0.25;
  double range_step_m = 0.1;
  double patch_bins_per_sigma = 3.0;
};

class UmrrIsmModel final : public SensorModel {
 public:
  explicit UmrrIsmModel(const ModelParams& params) : p_(Read(params)) {
    grid_ = SymmetricPolarGrid(Radians(p_.half_fov_deg), Radians(p_.azimuth_step_deg), p_.max_range_m, p_.range_step_m);
    free_log_odds_ = static_cast<float>(Logit(p_.p_free));
    patch_bins_ = ism::PatchBins(p_.k_sigma, p_.patch_bins_per_sigma);
  }

  [[nodiscard]] PolarGrid Grid() const override { return grid_; }

  void Evaluate(const RadarScan& scan, const std::vector<std::uint8_t>& dynamic, PolarEvidence& out) const override {
    std::fill(out.free_los_log_odds.begin(), out.free_los_log_odds.end(), free_log_odds_);
    std::fill(out.free_nlos_log_odds.begin(), out.free_nlos_log_odds.end(), 0.0F);  // no penetration
    thread_local std::vector<float> nearest;
    nearest.assign(grid_.azimuth_bins, -1.0F);
    for (std::size_t i = 0; i < scan.detections.size(); ++i) {
      const RadarDetection& d = scan.detections[i];
      if (d.z_m < p_.min_z_m || d.z_m > p_.max_z_m) continue;  // overhead or below the road
      const auto [r, a] = ism::ToPolar(d);
      if (r <= 0.0 || r > p_.max_range_m || std::abs(a) > Radians(p_.half_fov_deg)) continue;
      const double sigma_r = std::max(p_.sigma_range_m, p_.sigma_range_fraction * r);
      const double sigma_a = Radians(p_.sigma_azimuth_deg) / std::cos(a);
      const double rcs_m2 = std::pow(10.0, static_cast<double>(d.rcs_dbsm) / 10.0);
      const double w = std::clamp(std::sqrt(rcs_m2 / p_.rcs_reference_m2), p_.rcs_weight_min, 1.0);
      AddPatch({r, a, sigma_r, sigma_a}, w, ism::IsDynamic(dynamic, i), out);
      // The beam to the detection, ending k·σ before it; the nearest detection in a bin wins.
      const float reach = ism::FreeReach(r, sigma_r, p_.k_sigma);
      ism::ForAzimuthBins(grid_, a - p_.k_sigma * sigma_a, a + p_.k_sigma * sigma_a, [&](std::uint32_t k) {
        float& n = nearest[k];
        n = n < 0.0F ? reach : std::min(n, reach);
      });
    }
    for (std::uint32_t k = 0; k < grid_.azimuth_bins; ++k) {
      const float reach = std::max(nearest[k], 0.0F);
      out.los_reach_m[k] = reach;
      out.free_reach_m[k] = reach;
    }
  }

 private:
  static UmrrParams Read(const ModelParams& in) {
    UmrrParams p;
    using P = UmrrParams;
    ism::ReadNumbers(in, p,
                     {{"half_fov_deg", &P::half_fov_deg},
                      {"max_range_m", &P::max_range_m},
                      {"sigma_range_m", &P::sigma_range_m},
                      {"sigma_range_fraction", &P::sigma_range_fraction},
                      {"sigma_azimuth_deg", &P::sigma_azimuth_deg},
                      {"min_z_m", &P::min_z_m},
                      {"max_z_m", &P::max_z_m},
                      {"k_sigma", &P::k_sigma},
                      {"p_hit", &P::p_hit},
                      {"rcs_reference_m2", &P::rcs_reference_m2},
                      {"rcs_weight_min", &P::rcs_weight_min},
                      {"p_free", &P::p_free},
                      {"azimuth_step_deg", &P::azimuth_step_deg},
                      {"range_step_m", &P::range_step_m},
                      {"patch_bins_per_sigma", &P::patch_bins_per_sigma}});
    in.CheckAllUsed();
    ism::RequirePositive(in, {{"half_fov_deg", p.half_fov_deg},
                              {"max_range_m", p.max_range_m},
                              {"sigma_range_m", p.sigma_range_m},
                              {"sigma_azimuth_deg", p.sigma_azimuth_deg},
                              {"k_sigma", p.k_sigma},
                              {"rcs_reference_m2", p.rcs_reference_m2},
                              {"azimuth_step_deg", p.azimuth_step_deg},
                              {"range_step_m", p.range_step_m},
                              {"patch_bins_per_sigma", p.patch_bins_per_sigma}});
    if (!(p.sigma_range_fraction >= 0.0 && p.sigma_range_fraction < 0.5))
      in.Throw("sigma_range_fraction", "must lie in [0, 0.5)");
    ism::RequireHalfFov(in, "half_fov_deg", p.half_fov_deg);
    if (!(p.min_z_m < p.max_z_m)) in.Throw("max_z_m", "must be above min_z_m");
    ism::RequireHitProbability(in, "p_hit", p.p_hit);
    ism::RequireFreeProbability(in, "p_free", p.p_free);
    if (!(p.rcs_weight_min > 0.0 && p.rcs_weight_min <= 1.0)) in.Throw("rcs_weight_min", "must lie in (0, 1]");
    return p;
  }

  // A Gaussian patch of k·σ in both axes, p = 0.5 + (p_hit - 0.5)·w·g, truncated at Mahalanobis k.
  void AddPatch(const ism::PolarGaussian& g, double w, bool dyn, PolarEvidence& out) const {
    const std::uint32_t n = patch_bins_;
    float* v = ism::AddSquarePatch(out, g, p_.k_sigma, n, dyn);
    for (std::uint32_t i = 0; i < n; ++i) {
      const double di = ism::PatchBinCentreSigmas(i, n, p_.k_sigma);
      for (std::uint32_t j = 0; j < n; ++j) {
        const double dj = ism::PatchBinCentreSigmas(j, n, p_.k_sigma);
        const double m2 = di * di + dj * dj;
        v[i * n + j] = m2 > p_.k_sigma * p_.k_sigma
                           ? 0.0F
                           : static_cast<float>(Logit(0.5 + (p_.p_hit - 0.5) * w * std::exp(-m2 / 2.0)));
      }
    }
  }

  UmrrParams p_;
  PolarGrid grid_;
  float free_log_odds_ = 0.0F;
  std::uint32_t patch_bins_ = 0;
};

}  // namespace parmg::plugins

PARMG_DEFINE_SENSOR_MODEL_PLUGIN("umrr_ism",
                                 "UMRR-type corner radar: polar detections with RCS in m², range-proportional "
                                 "accuracy, elevation gate, line-of-sight empty area",
                                 parmg::plugins::UmrrIsmModel)
