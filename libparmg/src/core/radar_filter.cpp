// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/core/radar_filter.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace parmg {
namespace {

std::array<bool, 256> CompileList(const std::vector<int>& values, const char* key) {
  std::array<bool, 256> table{};
  for (const int v : values) {
    if (v < -128 || v > 127) {
      throw std::invalid_argument(std::string("filter.") + key + ": value " + std::to_string(v) +
                                  " is outside the int8 range [-128, 127]");
    }
    table[static_cast<unsigned char>(static_cast<std::int8_t>(v))] = true;
  }
  return table;
}

bool AllFinite(const RadarDetection& d) {
  return std::isfinite(d.x_m) && std::isfinite(d.y_m) && std::isfinite(d.z_m) && std::isfinite(d.rcs_dbsm) &&
         std::isfinite(d.vx_mps) && std::isfinite(d.vy_mps) && std::isfinite(d.vx_comp_mps) &&
         std::isfinite(d.vy_comp_mps);
}

}  // namespace

RadarFilter::RadarFilter(const RadarFilterConfig& config)
    : config_(config),
      invalid_state_ok_(CompileList(config.invalid_states, "invalid_states")),
      dyn_prop_ok_(CompileList(config.dyn_props, "dyn_props")),
      ambig_state_ok_(CompileList(config.ambig_states, "ambig_states")) {
  if (!(std::isfinite(config.max_range_m) && config.max_range_m > 0.0)) {
    throw std::invalid_argument("filter.max_range_m: must be a positive finite number, got " +
                                std::to_string(config.max_range_m));
  }
  max_range_sq_m2_ = config.max_range_m * config.max_range_m;
}

RadarRejectReason RadarFilter::ClassifyQuality(const RadarDetection& d) const {
  if (!AllFinite(d)) return RadarRejectReason::kNonFinite;
  if (config_.quality_filters_enabled) {
    if (!Allowed(invalid_state_ok_, d.invalid_state)) return RadarRejectReason::kInvalidState;
    if (!Allowed(dyn_prop_ok_, d.dyn_prop)) return RadarRejectReason::kDynProp;
    if (!Allowed(ambig_state_ok_, d.ambig_state)) return RadarRejectReason::kAmbigState;
    if (d.pdh0 > config_.max_pdh0) return RadarRejectReason::kPdh0;
  }
  return RadarRejectReason::kKept;
}

RadarRejectReason RadarFilter::Classify(const RadarDetection& d) const {
  const RadarRejectReason quality = ClassifyQuality(d);
  if (quality != RadarRejectReason::kKept) return quality;
  const double range_sq = static_cast<double>(d.x_m) * d.x_m + static_cast<double>(d.y_m) * d.y_m;
  if (range_sq > max_range_sq_m2_) return RadarRejectReason::kRange;
  return RadarRejectReason::kKept;
}

RadarFilterStats RadarFilter::Apply(const std::vector<RadarDetection>& in, std::vector<RadarDetection>& out) const {
  out.clear();
  RadarFilterStats stats;
  stats.input = in.size();
  for (const RadarDetection& d : in) {
    switch (Classify(d)) {
      case RadarRejectReason::kKept:
        out.push_back(d);
        ++stats.kept;
        break;
      case RadarRejectReason::kNonFinite:
        ++stats.non_finite;
        break;
      case RadarRejectReason::kInvalidState:
        ++stats.invalid_state;
        break;
      case RadarRejectReason::kDynProp:
        ++stats.dyn_prop;
        break;
      case RadarRejectReason::kAmbigState:
        ++stats.ambig_state;
        break;
      case RadarRejectReason::kPdh0:
        ++stats.pdh0;
        break;
      case RadarRejectReason::kRange:
        ++stats.out_of_range;
        break;
    }
  }
  return stats;
}

}  // namespace parmg
