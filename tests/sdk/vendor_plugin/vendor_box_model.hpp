// SPDX-License-Identifier: BSD-3-Clause
// A deliberately simple model whose effect on a map is easy to predict: every detection in its
// ±half_fov view within max_range marks a square patch of side 2·half_size_m occupied with
// probability p_hit, and nothing is ever marked free.
#pragma once

#include <cmath>

#include "parmg/model/sensor_model.hpp"

namespace vendor {

class BoxModel final : public parmg::SensorModel {
 public:
  explicit BoxModel(const parmg::ModelParams& params)
      : p_hit_(params.Number("p_hit", 0.8)),
        half_size_m_(params.Number("half_size_m", 0.5)),
        half_fov_deg_(params.Number("half_fov_deg", 60.0)),
        max_range_m_(params.Number("max_range_m", 60.0)) {
    params.CheckAllUsed();
    if (!(p_hit_ > 0.5 && p_hit_ < 1.0)) params.Throw("p_hit", "must lie in (0.5, 1)");
    if (!(half_size_m_ > 0.0)) params.Throw("half_size_m", "must be positive");
    if (!(half_fov_deg_ > 0.0 && half_fov_deg_ < 89.0)) params.Throw("half_fov_deg", "must lie in (0, 89)");
    if (!(max_range_m_ > 0.0)) params.Throw("max_range_m", "must be positive");
  }

  [[nodiscard]] parmg::PolarGrid Grid() const override {
    parmg::PolarGrid g;
    g.azimuth_bins = static_cast<std::uint32_t>(2 * half_fov_deg_);
    g.azimuth_step_rad = static_cast<float>(M_PI / 180.0);
    g.azimuth_min_rad = static_cast<float>(-half_fov_deg_ * M_PI / 180.0);
    g.range_step_m = 0.5F;
    g.range_bins = static_cast<std::uint32_t>(std::ceil(max_range_m_ / 0.5));
    return g;
  }

  void Evaluate(const parmg::RadarScan& scan, const std::vector<std::uint8_t>& dynamic,
                parmg::PolarEvidence& out) const override {
    const float value = static_cast<float>(std::log(p_hit_ / (1.0 - p_hit_)));
    for (std::size_t i = 0; i < scan.detections.size(); ++i) {
      const auto& d = scan.detections[i];
      const double r = std::hypot(d.x_m, d.y_m), a = std::atan2(d.y_m, d.x_m);
      if (r < 1.0 || r > max_range_m_ || std::abs(a) > half_fov_deg_ * M_PI / 180.0) continue;
      parmg::OccupiedPatch p;
      const int n = 5;
      p.range0_m = static_cast<float>(r - half_size_m_);
      p.range_step_m = static_cast<float>(2 * half_size_m_ / n);
      p.azimuth0_rad = static_cast<float>(a - half_size_m_ / r);
      p.azimuth_step_rad = static_cast<float>(2 * half_size_m_ / r / n);
      p.range_bins = p.azimuth_bins = n;
      p.peak_range_m = static_cast<float>(r);
      p.peak_azimuth_rad = static_cast<float>(a);
      p.dynamic = i < dynamic.size() && dynamic[i] != 0;
      p.values_offset = out.patch_values.size();
      out.patch_values.insert(out.patch_values.end(), n * n, value);
      out.patches.push_back(p);
    }
  }

 private:
  double p_hit_, half_size_m_, half_fov_deg_, max_range_m_;
};

}  // namespace vendor
