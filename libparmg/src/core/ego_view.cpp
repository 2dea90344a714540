// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/core/ego_view.hpp"

#include <cmath>

#include "parmg/core/log_odds.hpp"

namespace parmg {
namespace {
constexpr float kTableStepsPerLogOdd = 64.0F;
}  // namespace

ProbabilityTable::ProbabilityTable(float limit)
    : limit_(limit), scale_(kTableStepsPerLogOdd), last_(2.0F * limit * kTableStepsPerLogOdd) {
  const auto n = static_cast<std::size_t>(std::ceil(last_)) + 2;
  table_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    table_[i] = static_cast<float>(Probability(static_cast<double>(i) / kTableStepsPerLogOdd - limit));
  }
  last_ = static_cast<float>(n - 2);
}

void RenderEgoView(const ScrollingLayers& layers, const ProbabilityTable& table, double reference_x_m,
                   double reference_y_m, double yaw_rad, std::int64_t size_cells, EgoGrid& out) {
  const double res = layers.resolution_m();
  out.size_cells = size_cells;
  out.resolution_m = res;
  out.reference_x_m = reference_x_m;
  out.reference_y_m = reference_y_m;
  out.yaw_rad = yaw_rad;
  out.probability.resize(static_cast<std::size_t>(size_cells * size_cells));

  const std::int64_t side = layers.side_cells();
  const float* st = layers.static_layer();
  const float* dy_layer = layers.dynamic_layer();
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  const double centre = static_cast<double>(size_cells - 1) / 2.0;
  // Window-relative cell coordinates (world / res - origin) in 32.32 fixed point: one add per
  // step and a shift give the cell, with no float-to-int conversion or floor in the loop.
  const double rx = reference_x_m / res - static_cast<double>(layers.origin_x());
  const double ry = reference_y_m / res - static_cast<double>(layers.origin_y());
  constexpr double kOne = 4294967296.0;  // 2^32
  const auto col_base = static_cast<std::uint32_t>(PositiveMod(layers.origin_x(), side));
  const auto row_base = static_cast<std::uint32_t>(PositiveMod(layers.origin_y(), side));
  const auto uside = static_cast<std::uint32_t>(side);
  // One step right in the image is one cell to the vehicle's right: world (s, -c).
  const auto step_x = static_cast<std::int64_t>(std::llround(s * kOne));
  const auto step_y = static_cast<std::int64_t>(std::llround(-c * kOne));
  float* dst = out.probability.data();
  // Fixed-point position of output cell (row, 0); the same expression serves the overlay below.
  auto row_start = [&](std::int64_t row, std::int64_t& fx, std::int64_t& fy) {
    const double fwd = centre - static_cast<double>(row);  // ego-frame forward of (row, 0)
    const double left = centre;                            // and its left
    fx = static_cast<std::int64_t>(std::llround((rx + c * fwd - s * left) * kOne));
    fy = static_cast<std::int64_t>(std::llround((ry + s * fwd + c * left) * kOne));
  };
  auto slot_of = [&](std::uint64_t gx, std::uint64_t gy) {
    std::uint32_t cx = col_base + static_cast<std::uint32_t>(gx);
    cx = cx >= uside ? cx - uside : cx;
    std::uint32_t cy = row_base + static_cast<std::uint32_t>(gy);
    cy = cy >= uside ? cy - uside : cy;
    return static_cast<std::size_t>(cy) * uside + cx;
  };
  // 1. The static layer, the bulk of the work: one read per output cell.
  for (std::int64_t row = 0; row < size_cells; ++row) {
    std::int64_t fx = 0, fy = 0;
    row_start(row, fx, fy);
    for (std::int64_t col = 0; col < size_cells; ++col, fx += step_x, fy += step_y) {
      // Arithmetic shift is floor for negatives too; out-of-window cells fail the unsigned test.
      const auto gx = static_cast<std::uint64_t>(fx >> 32);
      const auto gy = static_cast<std::uint64_t>(fy >> 32);
      float p = 0.5F;
      if (gx < uside && gy < uside) {
        p = table(st[slot_of(gx, gy)]);
      }
      *dst++ = p;
    }
  }
  // 2. Dynamic marks over it: few cells, each mapped back to the output cells that sample it.
  //    A dynamic mark shows where it exceeds the static value; unmarked cells (0) hide nothing.
  for (const std::uint32_t slot : layers.active_dynamic_slots()) {
    const float d = dy_layer[slot];
    if (!(d > 0.0F) || !(d > st[slot])) continue;
    auto gx = static_cast<std::int64_t>(slot % uside) - static_cast<std::int64_t>(col_base);
    auto gy = static_cast<std::int64_t>(slot / uside) - static_cast<std::int64_t>(row_base);
    gx += gx < 0 ? side : 0;
    gy += gy < 0 ? side : 0;
    const double dxw = static_cast<double>(gx) + 0.5 - rx, dyw = static_cast<double>(gy) + 0.5 - ry;
    const double row_c = centre - (c * dxw + s * dyw);  // output cell of the world cell's centre
    const double col_c = centre - (-s * dxw + c * dyw);
    const auto r0 = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(row_c - 0.75)));
    const auto r1 = std::min<std::int64_t>(size_cells - 1, static_cast<std::int64_t>(std::ceil(row_c + 0.75)));
    const auto c0 = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(col_c - 0.75)));
    const auto c1 = std::min<std::int64_t>(size_cells - 1, static_cast<std::int64_t>(std::ceil(col_c + 0.75)));
    for (std::int64_t row = r0; row <= r1; ++row) {
      std::int64_t fx0 = 0, fy0 = 0;
      row_start(row, fx0, fy0);
      for (std::int64_t col = c0; col <= c1; ++col) {
        const std::int64_t fx = fx0 + col * step_x, fy = fy0 + col * step_y;
        if ((fx >> 32) == gx && (fy >> 32) == gy) {
          out.probability[static_cast<std::size_t>(row * size_cells + col)] = table(d);
        }
      }
    }
  }
}

}  // namespace parmg

namespace parmg {

void TwoSliceCells(const EgoGrid& view, float occupied_z_m, const CellStateThresholds& thresholds,
                   std::vector<SlicePoint>& out) {
  out.clear();
  const double centre = static_cast<double>(view.size_cells - 1) / 2.0;
  for (std::int64_t row = 0; row < view.size_cells; ++row) {
    for (std::int64_t col = 0; col < view.size_cells; ++col) {
      const float p = view.at(row, col);
      const bool occupied = p > thresholds.occupied_above;
      if (!occupied && !(p < thresholds.empty_below)) continue;
      out.push_back(SlicePoint{static_cast<float>((centre - static_cast<double>(row)) * view.resolution_m),
                               static_cast<float>((centre - static_cast<double>(col)) * view.resolution_m),
                               occupied ? occupied_z_m : 0.0F, p});
    }
  }
}

}  // namespace parmg
