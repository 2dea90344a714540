// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/core/polar_rasterizer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "parmg/core/log_odds.hpp"

namespace parmg {
namespace {

// Resolution of the tan(θ) -> azimuth bin table: 2^15 entries over the field of view keeps the
// table error far below an azimuth bin (0.003° per entry at ±60°) in 128 KiB.
constexpr std::size_t kTanLutSize = 1U << 15U;
constexpr double kMaxHalfFovRad = 89.0 * M_PI / 180.0;

}  // namespace

PolarRasterizer::PolarRasterizer(const PolarGrid& grid) : grid_(grid) {
  const double a0 = grid.azimuth_min_rad;
  const double a1 = grid.azimuth_max_rad();
  if (!(grid.azimuth_bins > 0 && grid.azimuth_step_rad > 0.0F && grid.range_bins > 0 && grid.range_step_m > 0.0F)) {
    throw std::invalid_argument("sensor model grid: bins and steps must be positive");
  }
  if (a0 < -kMaxHalfFovRad || a1 > kMaxHalfFovRad) {
    throw std::invalid_argument("sensor model grid: azimuth range must lie within (-89°, 89°)");
  }
  tan_min_ = std::tan(a0);
  tan_max_ = std::tan(a1);
  tan_lut_scale_ = static_cast<double>(kTanLutSize) / (tan_max_ - tan_min_);
  tan_to_bin_.resize(kTanLutSize);
  for (std::size_t k = 0; k < kTanLutSize; ++k) {
    const double t = tan_min_ + (static_cast<double>(k) + 0.5) / tan_lut_scale_;
    const double bin = std::floor((std::atan(t) - a0) / grid.azimuth_step_rad);
    tan_to_bin_[k] = static_cast<std::uint32_t>(std::clamp(bin, 0.0, static_cast<double>(grid.azimuth_bins - 1)));
  }
}

RasterStats PolarRasterizer::Apply(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers,
                                   float limit) {
  const auto cells = static_cast<std::size_t>(layers.side_cells() * layers.side_cells());
  if (slot_index_.size() != cells) slot_index_.assign(cells, 0);

  // 1. Occupied footprints: the maximum per cell and layer, and the static value before this scan.
  CollectOccupied(evidence, pose, layers);
  float* static_layer = layers.static_layer();
  float* dynamic_layer = layers.dynamic_layer();
  for (Touched& t : touched_) t.saved_static = static_layer[t.slot];

  // 2. Free area, every cell in it once.
  RasterStats stats;
  stats.free_cells = ApplyFree(evidence, pose, layers, limit);

  // 3. Occupied wins over free in its cells: undo the free update there, then add the occupied one.
  for (const Touched& t : touched_) {
    static_layer[t.slot] = t.saved_static;
    if (t.has_static) static_layer[t.slot] = ClampLogOdds(t.saved_static + t.static_max, limit);
    if (t.has_dynamic) {
      dynamic_layer[t.slot] = ClampLogOdds(dynamic_layer[t.slot] + t.dynamic_max, limit);
      if (dynamic_layer[t.slot] != 0.0F) layers.ActivateDynamic(t.slot);
    }
  }
  stats.occupied_cells = touched_.size();
  return stats;
}

void PolarRasterizer::CollectOccupied(const PolarEvidence& evidence, const SensorPose2D& pose,
                                      const ScrollingLayers& layers) {
  touched_.clear();
  const double res = layers.resolution_m();
  const double c = std::cos(pose.yaw_rad);
  const double s = std::sin(pose.yaw_rad);
  for (const OccupiedPatch& patch : evidence.patches) {
    const double r0 = patch.range0_m, a0 = patch.azimuth0_rad;
    const double peak_r = patch.peak_range_m, peak_a = patch.peak_azimuth_rad;
    const double r_end = r0 + static_cast<double>(patch.range_step_m) * patch.range_bins;
    const double a_end = a0 + static_cast<double>(patch.azimuth_step_rad) * patch.azimuth_bins;
    // The detection in the map plane and a square that holds the whole patch around it.
    const double pu = patch.peak_range_m * std::cos(patch.peak_azimuth_rad);
    const double pv = patch.peak_range_m * std::sin(patch.peak_azimuth_rad);
    const double peak_x = pose.x_m + c * pu - s * pv;
    const double peak_y = pose.y_m + s * pu + c * pv;
    const double half_m = std::max(peak_r - r0, r_end - peak_r) + r_end * std::max(peak_a - a0, a_end - peak_a);
    const auto peak_gx = static_cast<std::int64_t>(std::floor(peak_x / res));
    const auto peak_gy = static_cast<std::int64_t>(std::floor(peak_y / res));
    const auto gx0 = static_cast<std::int64_t>(std::floor((peak_x - half_m) / res));
    const auto gx1 = static_cast<std::int64_t>(std::floor((peak_x + half_m) / res));
    const auto gy0 = static_cast<std::int64_t>(std::floor((peak_y - half_m) / res));
    const auto gy1 = static_cast<std::int64_t>(std::floor((peak_y + half_m) / res));
    const float* values = evidence.patch_values.data() + patch.values_offset;
    for (std::int64_t gy = gy0; gy <= gy1; ++gy) {
      for (std::int64_t gx = gx0; gx <= gx1; ++gx) {
        if (!layers.Contains(gx, gy)) continue;
        double r = 0.0;
        double a = 0.0;
        if (gx == peak_gx && gy == peak_gy) {
          r = patch.peak_range_m;  // the detection's own cell is sampled at the detection
          a = patch.peak_azimuth_rad;
        } else {
          const double dx = (static_cast<double>(gx) + 0.5) * res - pose.x_m;
          const double dy = (static_cast<double>(gy) + 0.5) * res - pose.y_m;
          const double u = c * dx + s * dy;
          const double v = -s * dx + c * dy;
          r = std::hypot(u, v);
          a = std::atan2(v, u);
        }
        const double fi = std::floor((r - patch.range0_m) / patch.range_step_m);
        const double fj = std::floor((a - patch.azimuth0_rad) / patch.azimuth_step_rad);
        if (fi < 0.0 || fj < 0.0 || fi >= patch.range_bins || fj >= patch.azimuth_bins) continue;
        const float value = values[static_cast<std::size_t>(fi) * patch.azimuth_bins + static_cast<std::size_t>(fj)];
        if (value == 0.0F) continue;
        const std::size_t slot = layers.Slot(gx, gy);
        std::uint32_t& index = slot_index_[slot];
        if (index >= touched_.size() || touched_[index].slot != slot) {
          index = static_cast<std::uint32_t>(touched_.size());
          touched_.push_back(Touched{static_cast<std::uint32_t>(slot), 0.0F, 0.0F, 0.0F, false, false});
        }
        Touched& t = touched_[index];
        if (patch.dynamic) {
          t.dynamic_max = t.has_dynamic ? std::max(t.dynamic_max, value) : value;
          t.has_dynamic = true;
        } else {
          t.static_max = t.has_static ? std::max(t.static_max, value) : value;
          t.has_static = true;
        }
      }
    }
  }
}

std::size_t PolarRasterizer::ApplyFree(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers,
                                       float limit) {
  const std::uint32_t bins = grid_.azimuth_bins;
  los2_.resize(bins);
  free2_.resize(bins);
  float reach_max = 0.0F;
  for (std::uint32_t k = 0; k < bins; ++k) {
    los2_[k] = evidence.los_reach_m[k] * evidence.los_reach_m[k];
    free2_[k] = evidence.free_reach_m[k] * evidence.free_reach_m[k];
    reach_max = std::max(reach_max, evidence.free_reach_m[k]);
  }
  if (reach_max <= 0.0F) return 0;

  const double res = layers.resolution_m();
  const std::int64_t side = layers.side_cells();
  const double c = std::cos(pose.yaw_rad);
  const double s = std::sin(pose.yaw_rad);
  const double px = pose.x_m / res;  // sensor in cell units
  const double py = pose.y_m / res;
  const double reach_cells = reach_max / res;
  // Wedge half-planes in cell units: A·dx + B·dy >= 0 for v >= u·tan_min and v <= u·tan_max.
  const double a0 = -s - tan_min_ * c, b0 = c - tan_min_ * s;
  const double a1 = tan_max_ * c + s, b1 = tan_max_ * s - c;
  const float range_inv = 1.0F / grid_.range_step_m;
  const auto range_last = static_cast<std::int32_t>(grid_.range_bins - 1);
  const float* flos = evidence.free_los_log_odds.data();
  const float* fnlos = evidence.free_nlos_log_odds.data();
  float* layer = layers.static_layer();
  const auto tmin = static_cast<float>(tan_min_);
  const auto tmax = static_cast<float>(tan_max_);
  const auto lut_scale = static_cast<float>(tan_lut_scale_);
  const auto lut_last = static_cast<std::int32_t>(kTanLutSize - 1);
  const std::uint32_t* lut = tan_to_bin_.data();

  const std::int64_t gy_begin =
      std::max(layers.origin_y(), static_cast<std::int64_t>(std::floor(py - reach_cells)) - 1);
  const std::int64_t gy_end =
      std::min(layers.origin_y() + side, static_cast<std::int64_t>(std::ceil(py + reach_cells)) + 1);
  std::size_t touched = 0;
  for (std::int64_t gy = gy_begin; gy < gy_end; ++gy) {
    const double dy = static_cast<double>(gy) + 0.5 - py;
    const double disc = reach_cells * reach_cells - dy * dy;
    if (disc < 0.0) continue;
    const double half = std::sqrt(disc);
    double lo = px - half - 0.5;
    double hi = px + half - 0.5;
    // Intersect with the wedge; each half-plane bounds dx = gx + 0.5 - px on one side.
    for (const auto& [a, b] : {std::pair<double, double>{a0, b0}, std::pair<double, double>{a1, b1}}) {
      const double rhs = -b * dy;  // a·dx >= rhs
      if (a > 1e-12) {
        lo = std::max(lo, px - 0.5 + rhs / a);
      } else if (a < -1e-12) {
        hi = std::min(hi, px - 0.5 + rhs / a);
      } else if (rhs > 0.0) {
        hi = lo - 1.0;
      }
    }
    std::int64_t gx0 = static_cast<std::int64_t>(std::floor(lo));  // one cell of slack each side,
    std::int64_t gx1 = static_cast<std::int64_t>(std::ceil(hi));   // the per-cell test decides
    gx0 = std::max(gx0, layers.origin_x());
    gx1 = std::min(gx1, layers.origin_x() + side - 1);
    if (gx0 > gx1) continue;

    const std::size_t row = static_cast<std::size_t>(PositiveMod(gy, side) * side);
    std::int64_t col = PositiveMod(gx0, side);
    const double dx0 = static_cast<double>(gx0) + 0.5 - px;
    auto u = static_cast<float>((c * dx0 + s * dy) * res);
    auto v = static_cast<float>((-s * dx0 + c * dy) * res);
    const auto du = static_cast<float>(c * res);
    const auto dv = static_cast<float>(-s * res);
    for (std::int64_t gx = gx0; gx <= gx1; ++gx) {
      if (u > 0.0F) {
        const float t = v / u;
        if (t >= tmin && t < tmax) {
          const std::int32_t k = std::min(static_cast<std::int32_t>((t - tmin) * lut_scale), lut_last);
          const std::uint32_t bin = lut[k];
          const float r2 = u * u + v * v;
          if (r2 <= free2_[bin]) {
            const std::int32_t rb = std::min(static_cast<std::int32_t>(std::sqrt(r2) * range_inv), range_last);
            const float e = r2 <= los2_[bin] ? flos[rb] : fnlos[rb];
            float& cell = layer[row + static_cast<std::size_t>(col)];
            cell = ClampLogOdds(cell + e, limit);
            ++touched;
          }
        }
      }
      u += du;
      v += dv;
      if (++col == side) col = 0;
    }
  }
  return touched;
}

}  // namespace parmg
