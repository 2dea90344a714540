// SPDX-License-Identifier: BSD-3-Clause
// The ego view: the world-aligned layers resampled around the vehicle, by the output rule
// (parmg/core/rules.hpp); the per-row and per-mark loops are kernels (kernels/).
#include "parmg/core/ego_view.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "kernels/fast_round.hpp"
#include "kernels/kernels.hpp"
#include "parmg/core/rules.hpp"
#include "view_sampling.hpp"

namespace parmg {
namespace {

// Positions are window-relative cell coordinates in 16.16 fixed point: an add per step and a
// shift give the cell, exactly alike in the scalar and the vector code (and the metrics' pass,
// cell_stats.cpp).
constexpr double kOne = 65536.0;

}  // namespace

namespace detail {

ViewSampling SampleEgoView(const ScrollingLayers& layers, double reference_x_m, double reference_y_m, double yaw_rad,
                           std::int64_t size_cells, std::vector<std::int32_t>& row_fx,
                           std::vector<std::int32_t>& row_fy) {
  if (size_cells < 1 || size_cells > kMaxEgoViewCells || layers.side_cells() >= 16384) {
    throw std::invalid_argument("ego view: " + std::to_string(size_cells) + " cells in a window of " +
                                std::to_string(layers.side_cells()) + " (at most " + std::to_string(kMaxEgoViewCells) +
                                " in one below 16384)");
  }
  const double res = layers.resolution_m();
  const std::int64_t side = layers.side_cells();
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  const double centre = static_cast<double>(size_cells - 1) / 2.0;
  const double rx = reference_x_m / res - static_cast<double>(layers.origin_x());
  const double ry = reference_y_m / res - static_cast<double>(layers.origin_y());
  const ViewSampling v{kernels::ViewGeometry{static_cast<std::int32_t>(side),
                                             static_cast<std::int32_t>(PositiveMod(layers.origin_x(), side)),
                                             static_cast<std::int32_t>(PositiveMod(layers.origin_y(), side)),
                                             static_cast<std::int32_t>(std::lround(s * kOne)),
                                             static_cast<std::int32_t>(std::lround(-c * kOne))},
                       kernels::OverlayGeometry{rx, ry, c, s, centre, size_cells}};
  // Fixed-point position of output cell (row, 0); far outside the window it is clamped, which
  // keeps the arithmetic in range and the cells unknown.
  row_fx.resize(static_cast<std::size_t>(size_cells));
  row_fy.resize(static_cast<std::size_t>(size_cells));
  const double limit = 16384.0 * kOne;
  for (std::int64_t row = 0; row < size_cells; ++row) {
    const double fwd = centre - static_cast<double>(row);  // ego-frame forward of (row, 0)
    const double left = centre;                            // and its left
    // FastLround: std::llround without its call (two a row, every scan's metrics).
    row_fx[static_cast<std::size_t>(row)] =
        static_cast<std::int32_t>(kernels::FastLround(std::clamp((rx + c * fwd - s * left) * kOne, -limit, limit)));
    row_fy[static_cast<std::size_t>(row)] =
        static_cast<std::int32_t>(kernels::FastLround(std::clamp((ry + s * fwd + c * left) * kOne, -limit, limit)));
  }
  return v;
}

}  // namespace detail

void RenderEgoView(const ScrollingLayers& layers, double reference_x_m, double reference_y_m, double yaw_rad,
                   std::int64_t size_cells, EgoGrid& out) {
  thread_local std::vector<std::int32_t> row_fx, row_fy;  // row starts, reused by the overlay
  const detail::ViewSampling v =
      detail::SampleEgoView(layers, reference_x_m, reference_y_m, yaw_rad, size_cells, row_fx, row_fy);
  const kernels::ViewGeometry& g = v.g;
  out.size_cells = size_cells;
  out.resolution_m = layers.resolution_m();
  out.reference_x_m = reference_x_m;
  out.reference_y_m = reference_y_m;
  out.yaw_rad = yaw_rad;
  out.probability.resize(static_cast<std::size_t>(size_cells * size_cells));

  const float* st = layers.static_layer();
  const float* dy_layer = layers.dynamic_layer();
  // 1. The static layer, the bulk of the work: one read per output cell.
  const kernels::Table& k = kernels::Active();
  for (std::int64_t row = 0; row < size_cells; ++row) {
    const std::int32_t fx = row_fx[static_cast<std::size_t>(row)];
    const std::int32_t fy = row_fy[static_cast<std::size_t>(row)];
    float* dst = out.probability.data() + row * size_cells;
    const std::int64_t done = k.view_row(st, g, fx, fy, size_cells, dst);
    if (done < size_cells) {  // the vector kernels leave the last few columns to the scalar twin
      kernels::kScalar.view_row(st, g, fx + static_cast<std::int32_t>(done) * g.step_x,
                                fy + static_cast<std::int32_t>(done) * g.step_y, size_cells - done, dst + done);
    }
  }
  // 2. Dynamic marks over it: few cells, each mapped back to the output cells that sample it.
  //    A dynamic mark shows where the output rule says so; unmarked cells (0) hide nothing.
  const auto& slots = layers.active_dynamic_slots();
  const std::size_t done = k.overlay(slots.data(), 0, slots.size(), dy_layer, st, g, v.o, row_fx.data(), row_fy.data(),
                                     out.probability.data());
  kernels::kScalar.overlay(slots.data(), done, slots.size(), dy_layer, st, g, v.o, row_fx.data(), row_fy.data(),
                           out.probability.data());
}

}  // namespace parmg

namespace parmg {

void TwoSliceWorldCells(const ScrollingLayers& layers, float occupied_z_m, const CellStateThresholds& thresholds,
                        std::vector<SlicePoint>& out) {
  out.clear();
  const double res = layers.resolution_m();
  const std::int64_t side = layers.side_cells();
  for (std::int64_t gy = layers.origin_y(); gy < layers.origin_y() + side; ++gy) {
    for (std::int64_t gx = layers.origin_x(); gx < layers.origin_x() + side; ++gx) {
      const std::size_t slot = layers.Slot(gx, gy);
      const float l = ShownLogOdds(layers.static_layer()[slot], layers.dynamic_layer()[slot]);
      if (l == 0.0F) continue;
      const float p = Logistic(l);
      const bool occupied = p > thresholds.occupied_above;
      if (!occupied && !(p < thresholds.empty_below)) continue;
      out.push_back(SlicePoint{static_cast<float>((static_cast<double>(gx) + 0.5) * res),
                               static_cast<float>((static_cast<double>(gy) + 0.5) * res),
                               occupied ? occupied_z_m : 0.0F, p});
    }
  }
}

}  // namespace parmg
