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
  // In window-relative cell units: world x / res - origin_x.
  const double rx = reference_x_m / res - static_cast<double>(layers.origin_x());
  const double ry = reference_y_m / res - static_cast<double>(layers.origin_y());
  const std::int64_t col_base = PositiveMod(layers.origin_x(), side);
  const std::int64_t row_base = PositiveMod(layers.origin_y(), side);
  // One step right in the image is one cell to the vehicle's right: world (s, -c); one step down
  // is one cell backwards: world (-c, -s).
  const double step_col_x = s, step_col_y = -c;
  float* dst = out.probability.data();
  for (std::int64_t row = 0; row < size_cells; ++row) {
    // Ego-frame offsets of (row, 0): forward (centre - row), left centre.
    const double fwd = centre - static_cast<double>(row);
    const double left = centre;
    double wx = rx + c * fwd - s * left;
    double wy = ry + s * fwd + c * left;
    for (std::int64_t col = 0; col < size_cells; ++col) {
      const auto gx = static_cast<std::int64_t>(std::floor(wx));
      const auto gy = static_cast<std::int64_t>(std::floor(wy));
      float p = 0.5F;
      if (gx >= 0 && gx < side && gy >= 0 && gy < side) {
        std::int64_t cx = col_base + gx;
        if (cx >= side) cx -= side;
        std::int64_t cy = row_base + gy;
        if (cy >= side) cy -= side;
        const auto slot = static_cast<std::size_t>(cy * side + cx);
        // A dynamic mark shows over the static map; an unmarked dynamic cell (0) hides nothing.
        const float d = dy_layer[slot];
        const float l = d > st[slot] && d > 0.0F ? d : st[slot];
        p = l == 0.0F ? 0.5F : table(l);
      }
      *dst++ = p;
      wx += step_col_x;
      wy += step_col_y;
    }
  }
}

}  // namespace parmg
