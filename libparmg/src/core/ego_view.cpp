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
  for (std::int64_t row = 0; row < size_cells; ++row) {
    // Ego-frame offsets of (row, 0): forward (centre - row), left centre.
    const double fwd = centre - static_cast<double>(row);
    const double left = centre;
    auto fx = static_cast<std::int64_t>(std::llround((rx + c * fwd - s * left) * kOne));
    auto fy = static_cast<std::int64_t>(std::llround((ry + s * fwd + c * left) * kOne));
    for (std::int64_t col = 0; col < size_cells; ++col, fx += step_x, fy += step_y) {
      // Arithmetic shift is floor for negatives too; out-of-window cells fail the unsigned test.
      const auto gx = static_cast<std::uint64_t>(fx >> 32);
      const auto gy = static_cast<std::uint64_t>(fy >> 32);
      float p = 0.5F;
      if (gx < uside && gy < uside) {
        std::uint32_t cx = col_base + static_cast<std::uint32_t>(gx);
        cx = cx >= uside ? cx - uside : cx;
        std::uint32_t cy = row_base + static_cast<std::uint32_t>(gy);
        cy = cy >= uside ? cy - uside : cy;
        const std::size_t slot = static_cast<std::size_t>(cy) * uside + cx;
        // A dynamic mark shows over the static map; an unmarked dynamic cell (0) hides nothing.
        const float stat = st[slot];
        const float d = dy_layer[slot];
        const float l = d > stat && d > 0.0F ? d : stat;
        p = l == 0.0F ? 0.5F : table(l);
      }
      *dst++ = p;
    }
  }
}

}  // namespace parmg
