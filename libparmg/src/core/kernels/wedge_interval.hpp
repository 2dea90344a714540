// SPDX-License-Identifier: BSD-3-Clause
// A wedge's interval of cells in one row of the free area, the scalar rule that the row kernel
// (kernels/*.cpp, RowIntervals) and the rasteriser's other paths (raster/free_area.cpp) share.
// Scalar code only (see kernels.hpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "fast_round.hpp"

namespace parmg::kernels {

/// Where an edge of 'slope' (cells per metre of qy) crosses row qy, in cells: slope·qy + sx_cells,
/// clamped to [lo, hi], just outside the window (a near-level edge's slope is huge; the clamp
/// keeps it in range and changes no interval).
inline double Crossing(double slope, double qy, double sx_cells, double lo, double hi) {
  return std::min(std::max(slope * qy + sx_cells, lo), hi);
}

/// The cells [lo, hi) of window columns [win_lo, win_hi) between a wedge's edges, crossing the
/// row at y0 (start) and y1 (end) cells: at or after y0 when the start edge points down, up to
/// and including it when up; after y1 when the end edge points up, before it when down. Both
/// wedges that share an edge compute its bound from the same crossing, so no cell is in two.
inline void WedgeInterval(double y0, double y1, bool start_bounds_hi, bool end_bounds_lo, std::int64_t win_lo,
                          std::int64_t win_hi, std::int64_t& lo, std::int64_t& hi) {
  const std::int64_t f0 = FastFloor(y0), f1 = FastFloor(y1);
  const std::int64_t after0 = f0 + 1, at_or_after0 = f0 + (static_cast<double>(f0) != y0 ? 1 : 0);
  const std::int64_t after1 = f1 + 1, at_or_after1 = f1 + (static_cast<double>(f1) != y1 ? 1 : 0);
  lo = std::max(win_lo, start_bounds_hi ? win_lo : at_or_after0);
  hi = std::min(win_hi, start_bounds_hi ? after0 : win_hi);
  lo = std::max(lo, end_bounds_lo ? after1 : win_lo);
  hi = std::min(hi, end_bounds_lo ? win_hi : at_or_after1);
}

/// A long interval (more than 24 cells, e.g. a wedge along the row) cut to the reach disc with
/// some slack; the free-cell kernel's per-cell r² test still decides.
inline void ClipToDisc(double free2, double qy2, double res, double inv_res, double sx_cells, std::int64_t& lo,
                       std::int64_t& hi) {
  if (hi - lo <= 24) return;
  const double half = std::sqrt(std::max(0.0, free2 - qy2) + 1e-6 * free2) + 1e-3 * res;
  lo = std::max(lo, FastCeil(-half * inv_res + sx_cells));
  hi = std::min(hi, FastFloor(half * inv_res + sx_cells) + 1);
}

}  // namespace parmg::kernels
