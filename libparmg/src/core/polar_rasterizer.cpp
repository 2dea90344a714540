// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/core/polar_rasterizer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "parmg/core/log_odds.hpp"

namespace parmg {
namespace {

constexpr double kMaxHalfFovRad = 89.0 * M_PI / 180.0;

// floor/ceil without a libm call (x86-64's baseline SSE2 has no rounding instruction).
inline std::int64_t FastFloor(double x) {
  const auto t = static_cast<std::int64_t>(x);
  return t - (static_cast<double>(t) > x ? 1 : 0);
}
inline std::int64_t FastCeil(double x) {
  const auto t = static_cast<std::int64_t>(x);
  return t + (static_cast<double>(t) < x ? 1 : 0);
}

}  // namespace

PolarRasterizer::PolarRasterizer(const PolarGrid& grid, std::shared_ptr<RangeTables> shared)
    : grid_(grid), tables_(shared ? std::move(shared) : std::make_shared<RangeTables>()) {
  const double a0 = grid.azimuth_min_rad;
  const double a1 = grid.azimuth_max_rad();
  if (!(grid.azimuth_bins > 0 && grid.azimuth_step_rad > 0.0F && grid.range_bins > 0 && grid.range_step_m > 0.0F)) {
    throw std::invalid_argument("sensor model grid: bins and steps must be positive");
  }
  if (a0 < -kMaxHalfFovRad || a1 > kMaxHalfFovRad) {
    throw std::invalid_argument("sensor model grid: azimuth range must lie within (-89°, 89°)");
  }
  edge_rad_.resize(grid.azimuth_bins + 1);
  for (std::uint32_t k = 0; k <= grid.azimuth_bins; ++k) {
    edge_rad_[k] = a0 + static_cast<double>(k) * static_cast<double>(grid.azimuth_step_rad);
  }
  // Squared-range step: 1 m x the range bin keeps the table finer than a range bin beyond 0.5 m.
  tables_->step_m2 = static_cast<double>(grid.range_step_m) * 1.0;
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
  const auto cf = static_cast<float>(c);
  const auto sf = static_cast<float>(s);
  for (const OccupiedPatch& patch : evidence.patches) {
    const double r0 = patch.range0_m, a0 = patch.azimuth0_rad;
    const double peak_r = patch.peak_range_m, peak_a = patch.peak_azimuth_rad;
    const double r_end = r0 + static_cast<double>(patch.range_step_m) * patch.range_bins;
    const double a_end = a0 + static_cast<double>(patch.azimuth_step_rad) * patch.azimuth_bins;
    // The detection in the map plane, and the axis-aligned box of the patch's annular sector:
    // its corners, plus the outer arc's extreme points where the arc crosses a world axis.
    const double pu = peak_r * std::cos(peak_a);
    const double pv = peak_r * std::sin(peak_a);
    const double peak_x = pose.x_m + c * pu - s * pv;
    const double peak_y = pose.y_m + s * pu + c * pv;
    double x_lo = peak_x, x_hi = peak_x, y_lo = peak_y, y_hi = peak_y;
    auto extend = [&](double r, double a) {
      const double x = pose.x_m + r * std::cos(a + pose.yaw_rad);
      const double y = pose.y_m + r * std::sin(a + pose.yaw_rad);
      x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x), y_lo = std::min(y_lo, y), y_hi = std::max(y_hi, y);
    };
    const double r_in = std::max(0.0, r0);
    extend(r_in, a0), extend(r_in, a_end), extend(r_end, a0), extend(r_end, a_end);
    for (int quadrant = -4; quadrant <= 4; ++quadrant) {
      const double a = quadrant * (M_PI / 2.0) - pose.yaw_rad;  // sensor azimuth of a world axis
      if (a > a0 && a < a_end) extend(r_end, a);
    }
    const auto peak_gx = static_cast<std::int64_t>(std::floor(peak_x / res));
    const auto peak_gy = static_cast<std::int64_t>(std::floor(peak_y / res));
    const auto gy0 = static_cast<std::int64_t>(std::floor(y_lo / res));
    const auto gy1 = static_cast<std::int64_t>(std::floor(y_hi / res));
    const float* values = evidence.patch_values.data() + patch.values_offset;
    const float inv_range_step = 1.0F / patch.range_step_m;
    const float inv_azimuth_step = 1.0F / patch.azimuth_step_rad;
    const auto range_bins = static_cast<float>(patch.range_bins);
    const auto azimuth_bins = static_cast<float>(patch.azimuth_bins);
    // Per row, only the cells near the annular sector: the outer disc, the inner disc's gap and
    // the two edges bound the candidates (with a cell of slack); the per-cell test decides.
    const double e0 = a0 + pose.yaw_rad, e1 = a_end + pose.yaw_rad;
    const double d0x = std::cos(e0), d0y = std::sin(e0), d1x = std::cos(e1), d1y = std::sin(e1);
    const double inv_res = 1.0 / res;
    auto visit = [&](std::int64_t gx, std::int64_t gy, bool at_peak) {
      if (!layers.Contains(gx, gy)) return;
      float r = 0.0F;
      float a = 0.0F;
      if (at_peak) {
        r = patch.peak_range_m;  // the detection's own cell is sampled at the detection
        a = patch.peak_azimuth_rad;
      } else {
        const auto dx = static_cast<float>((static_cast<double>(gx) + 0.5) * res - pose.x_m);
        const auto dy = static_cast<float>((static_cast<double>(gy) + 0.5) * res - pose.y_m);
        const float u = cf * dx + sf * dy;
        const float v = -sf * dx + cf * dy;
        r = std::sqrt(u * u + v * v);
        a = std::atan2(v, u);
      }
      const float fi = (r - patch.range0_m) * inv_range_step;
      const float fj = (a - patch.azimuth0_rad) * inv_azimuth_step;
      if (!(fi >= 0.0F && fj >= 0.0F && fi < range_bins && fj < azimuth_bins)) return;
      const float value = values[static_cast<std::size_t>(fi) * patch.azimuth_bins + static_cast<std::size_t>(fj)];
      if (value == 0.0F) return;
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
    };
    visit(peak_gx, peak_gy, true);
    for (std::int64_t gy = gy0; gy <= gy1; ++gy) {
      const double qy = (static_cast<double>(gy) + 0.5) * res - pose.y_m;
      const double qy2 = qy * qy;
      if (qy2 > r_end * r_end + 2.0 * res * r_end + res * res) continue;
      const double outer = std::sqrt(std::max(0.0, (r_end + res) * (r_end + res) - qy2));
      double lo = std::max(-outer, x_lo - pose.x_m - res), hi = std::min(outer, x_hi - pose.x_m + res);
      if (d0y > 0.0) hi = std::min(hi, d0x / d0y * qy + res);
      if (d0y < 0.0) lo = std::max(lo, d0x / d0y * qy - res);
      if (d1y > 0.0) lo = std::max(lo, d1x / d1y * qy - res);
      if (d1y < 0.0) hi = std::min(hi, d1x / d1y * qy + res);
      if (lo > hi) continue;
      // The inner disc's gap (cells nearer than range0 hold nothing).
      const double inner_r = r0 - res;
      const double inner = inner_r > 0.0 && inner_r * inner_r > qy2 ? std::sqrt(inner_r * inner_r - qy2) : -1.0;
      const std::array<std::pair<double, double>, 2> spans = {
          {{lo, inner < 0.0 ? hi : std::min(hi, -inner)}, {inner < 0.0 ? hi + 1.0 : std::max(lo, inner), hi}}};
      for (const auto& [span_lo, span_hi] : spans) {
        if (span_lo > span_hi) continue;
        const auto gx_begin = static_cast<std::int64_t>(std::floor((span_lo + pose.x_m) * inv_res));
        const auto gx_end = static_cast<std::int64_t>(std::floor((span_hi + pose.x_m) * inv_res));
        for (std::int64_t gx = gx_begin; gx <= gx_end; ++gx) {
          if (gx != peak_gx || gy != peak_gy) visit(gx, gy, false);
        }
      }
    }
  }
}

void PolarRasterizer::BuildRuns(const PolarEvidence& evidence) {
  runs_.clear();
  const std::uint32_t bins = grid_.azimuth_bins;
  std::uint32_t k = 0;
  while (k < bins) {
    const float los = evidence.los_reach_m[k];
    const float fr = evidence.free_reach_m[k];
    std::uint32_t end = k + 1;
    while (end < bins && evidence.los_reach_m[end] == los && evidence.free_reach_m[end] == fr) ++end;
    if (fr > 0.0F) runs_.push_back(Run{k, end, los, fr, 0, 0});
    k = end;
  }
}

void PolarRasterizer::RefreshRangeTables(const PolarEvidence& evidence) {
  RangeTables& t = *tables_;
  if (t.source_los == evidence.free_los_log_odds && t.source_nlos == evidence.free_nlos_log_odds) return;
  t.source_los = evidence.free_los_log_odds;
  t.source_nlos = evidence.free_nlos_log_odds;
  const double max_range = grid_.max_range_m();
  const auto n = static_cast<std::size_t>(std::ceil(max_range * max_range / t.step_m2)) + 1;
  t.los.resize(n);
  t.nlos.resize(n);
  const auto last = static_cast<std::size_t>(grid_.range_bins - 1);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = std::sqrt((static_cast<double>(i) + 0.5) * t.step_m2);
    const auto rb = std::min(static_cast<std::size_t>(r / grid_.range_step_m), last);
    t.los[i] = t.source_los[rb];
    t.nlos[i] = t.source_nlos[rb];
  }
  t.inv_step = static_cast<float>(1.0 / t.step_m2);
  // A LiDAR-style model gives nothing past line of sight: skip those cells rather than add 0.
  t.nlos_is_zero = std::all_of(t.source_nlos.begin(), t.source_nlos.end(), [](float v) { return v == 0.0F; });
}

std::size_t PolarRasterizer::FillInterval(float* row, std::int64_t side, std::int64_t col0, std::int64_t count,
                                          double qx0, double qy2, const float* table, float limit) const {
  if (count <= 0) return 0;
  const float inv_step = tables_->inv_step;
  const auto last = static_cast<std::int32_t>(tables_->los.size() - 1);
  const std::int64_t first_run = std::min(count, side - col0);
  double qx = qx0;
  const double step = row_resolution_m_;
  std::size_t filled = 0;
  for (const auto& [begin, n] : {std::pair<std::int64_t, std::int64_t>{col0, first_run},
                                 std::pair<std::int64_t, std::int64_t>{0, count - first_run}}) {
    float* __restrict cell = row + begin;
    for (std::int64_t i = 0; i < n; ++i, qx += step) {
      const auto r2 = static_cast<float>(qx * qx + qy2);
      const std::int32_t idx = std::min(static_cast<std::int32_t>(r2 * inv_step), last);
      cell[i] = ClampLogOdds(cell[i] + table[idx], limit);
    }
    filled += static_cast<std::size_t>(n);
  }
  return filled;
}

std::size_t PolarRasterizer::ApplyFree(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers,
                                       float limit) {
  BuildRuns(evidence);
  if (runs_.empty()) return 0;
  RefreshRangeTables(evidence);

  const double res = layers.resolution_m();
  row_resolution_m_ = res;
  const std::int64_t side = layers.side_cells();
  const std::int64_t wx0 = layers.origin_x(), wy0 = layers.origin_y();
  float* layer = layers.static_layer();
  const double sx = pose.x_m, sy = pose.y_m;
  // World direction of every bin edge: computed once, shared by the two wedges it separates.
  edge_dx_.resize(edge_rad_.size());
  edge_dy_.resize(edge_rad_.size());
  edge_cot_.resize(edge_rad_.size());
  for (std::size_t k = 0; k < edge_rad_.size(); ++k) {
    edge_dx_[k] = std::cos(edge_rad_[k] + pose.yaw_rad);
    edge_dy_[k] = std::sin(edge_rad_[k] + pose.yaw_rad);
    edge_cot_[k] = edge_dy_[k] != 0.0 ? edge_dx_[k] / edge_dy_[k] : 0.0;  // edge crosses row qy at qx = cot·qy
  }
  // Cell gx has its centre at qx = (gx + 0.5)·res - sx: these map qx bounds to cell indices.
  const double inv_res = 1.0 / res;
  const double sx_cells = sx * inv_res - 0.5;
  auto first_at_or_after = [&](double qx) { return FastCeil(qx * inv_res + sx_cells); };
  auto first_after = [&](double qx) { return FastFloor(qx * inv_res + sx_cells) + 1; };
  const std::int64_t col_base = PositiveMod(wx0, side);
  const std::int64_t row_base = PositiveMod(wy0, side);

  // Rows of every wedge: its apex, the ends of its edges and the arc's extremes.
  std::int64_t rows_begin = INT64_MAX, rows_end = INT64_MIN;
  for (Run& run : runs_) {
    const double r_free = run.free_m;
    double y_lo = sy, y_hi = sy;
    auto extend = [&](double y) { y_lo = std::min(y_lo, y), y_hi = std::max(y_hi, y); };
    extend(sy + r_free * edge_dy_[run.first_edge]);
    extend(sy + r_free * edge_dy_[run.last_edge]);
    const double b0 = edge_rad_[run.first_edge] + pose.yaw_rad, b1 = edge_rad_[run.last_edge] + pose.yaw_rad;
    for (int q = -4; q <= 4; q += 2) {  // world angles ±π/2 (+2πk): the arc's top and bottom
      const double a = (q + 1) * (M_PI / 2.0);
      if (a > b0 && a < b1) extend(sy + r_free * std::sin(a));
    }
    run.gy_begin = std::max(wy0, FastFloor(y_lo * inv_res));
    run.gy_end = std::min(wy0 + side, FastFloor(y_hi * inv_res) + 1);
    rows_begin = std::min(rows_begin, run.gy_begin);
    rows_end = std::max(rows_end, run.gy_end);
  }

  // Row by row, the wedges in azimuth order: each row's cells are filled left to right or right
  // to left in one sweep, so the layer streams through the cache once per scan.
  std::size_t touched = 0;
  for (std::int64_t gy = rows_begin; gy < rows_end; ++gy) {
    for (const Run& run : runs_) {
      if (gy < run.gy_begin || gy >= run.gy_end) continue;
      const double r_free = run.free_m, r_los = run.los_m;
      const double d0x = edge_dx_[run.first_edge], d0y = edge_dy_[run.first_edge], cot0 = edge_cot_[run.first_edge];
      const double d1x = edge_dx_[run.last_edge], d1y = edge_dy_[run.last_edge], cot1 = edge_cot_[run.last_edge];
      const double qy = (static_cast<double>(gy) + 0.5) * res - sy;
      const double qy2 = qy * qy;
      if (qy2 > r_free * r_free) continue;
      // Cells with centre in: cross(d0, q) >= 0 (start edge, inclusive), cross(q, d1) > 0 (end
      // edge, exclusive), |q| <= r_free. Each edge bound is the same expression for both wedges.
      // Where both edges cross the row inside the disc, the disc bounds nothing: no sqrt.
      constexpr double kNone = std::numeric_limits<double>::infinity();
      double x_lo = -kNone, x_hi = kNone;  // edge crossings bounding qx, if any
      bool lo_inclusive = true, hi_inclusive = true;
      if (d0y > 0.0) {
        x_hi = cot0 * qy;  // qx <= crossing
      } else if (d0y < 0.0) {
        x_lo = cot0 * qy;  // qx >= crossing
      } else if (d0x * qy < 0.0) {
        continue;
      }
      if (d1y > 0.0) {
        x_lo = std::max(x_lo, cot1 * qy);  // qx > crossing
        lo_inclusive = x_lo != cot1 * qy ? lo_inclusive : false;
      } else if (d1y < 0.0) {
        if (cot1 * qy <= x_hi) {
          x_hi = cot1 * qy;  // qx < crossing
          hi_inclusive = false;
        }
      } else if (-qy * d1x <= 0.0) {
        continue;
      }
      const double r_free2 = r_free * r_free;
      const bool inside_disc = x_lo * x_lo + qy2 <= r_free2 && x_hi * x_hi + qy2 <= r_free2;
      std::int64_t lo = 0, hi = 0;  // [lo, hi)
      if (inside_disc) {
        lo = lo_inclusive ? first_at_or_after(x_lo) : first_after(x_lo);
        hi = hi_inclusive ? first_after(x_hi) : first_at_or_after(x_hi);
      } else {
        const double half = std::sqrt(r_free2 - qy2);
        lo = first_at_or_after(-half);
        hi = first_after(half);
        if (x_lo > -kNone) lo = std::max(lo, lo_inclusive ? first_at_or_after(x_lo) : first_after(x_lo));
        if (x_hi < kNone) hi = std::min(hi, hi_inclusive ? first_after(x_hi) : first_at_or_after(x_hi));
      }
      lo = std::max(lo, wx0);
      hi = std::min(hi, wx0 + side);
      if (lo >= hi) continue;
      const std::int64_t ring_row = row_base + (gy - wy0);
      float* row = layer + static_cast<std::size_t>((ring_row >= side ? ring_row - side : ring_row) * side);
      auto qx_of = [&](std::int64_t gx) { return (static_cast<double>(gx) + 0.5) * res - sx; };
      auto col_of = [&](std::int64_t gx) {  // ring column of a window cell, no division
        const std::int64_t c = col_base + (gx - wx0);
        return c >= side ? c - side : c;
      };
      // Line of sight where |q| <= r_los: the middle of [lo, hi); the rest is past a nearer target.
      std::int64_t los_lo = hi, los_hi = hi;
      const double r_los2 = r_los * r_los;
      if (inside_disc && r_los >= r_free) {
        los_lo = lo;  // the whole interval is in line of sight
      } else if (x_lo * x_lo + qy2 <= r_los2 && x_hi * x_hi + qy2 <= r_los2) {
        los_lo = lo;
      } else if (r_los2 >= qy2) {
        const double half_los = std::sqrt(r_los * r_los - qy2);
        los_lo = std::clamp(first_at_or_after(-half_los), lo, hi);
        los_hi = std::clamp(first_after(half_los), los_lo, hi);
      }
      touched +=
          FillInterval(row, side, col_of(los_lo), los_hi - los_lo, qx_of(los_lo), qy2, tables_->los.data(), limit);
      if (!tables_->nlos_is_zero) {
        touched += FillInterval(row, side, col_of(lo), los_lo - lo, qx_of(lo), qy2, tables_->nlos.data(), limit);
        touched +=
            FillInterval(row, side, col_of(los_hi), hi - los_hi, qx_of(los_hi), qy2, tables_->nlos.data(), limit);
      }
    }
  }
  return touched;
}

}  // namespace parmg
