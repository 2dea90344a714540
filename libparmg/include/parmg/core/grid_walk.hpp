// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace parmg {

/// Walks the square cells of edge 'size' (cell (i, j) covers [i·size, (i+1)·size) × [j·size,
/// (j+1)·size)) that the ray (x0, y0) + t·(dx, dy), (dx, dy) a unit vector, passes through for t in
/// [ta, tb), in order, every one of them, corners included (Amanatides & Woo). Calls
/// visit(i, j, t_enter, t_exit) for each; stops early and returns true when visit does.
template <typename Visit>
bool WalkGridCells(double x0, double y0, double dx, double dy, double size, double ta, double tb, Visit&& visit) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double u = (x0 + dx * ta) / size, v = (y0 + dy * ta) / size;
  auto i = static_cast<std::int64_t>(std::floor(u)), j = static_cast<std::int64_t>(std::floor(v));
  const std::int64_t si = dx > 0 ? 1 : -1, sj = dy > 0 ? 1 : -1;
  const double step_i = dx != 0.0 ? std::abs(size / dx) : kInf, step_j = dy != 0.0 ? std::abs(size / dy) : kInf;
  // Distance along the ray, from ta, to the next column and row edge.
  double next_i = dx > 0   ? (static_cast<double>(i + 1) - u) * step_i
                  : dx < 0 ? (u - static_cast<double>(i)) * step_i
                           : kInf;
  double next_j = dy > 0   ? (static_cast<double>(j + 1) - v) * step_j
                  : dy < 0 ? (v - static_cast<double>(j)) * step_j
                           : kInf;
  for (double t = ta; t < tb;) {
    const double t_exit = std::min(ta + std::min(next_i, next_j), tb);
    if (visit(i, j, t, t_exit)) return true;
    t = t_exit;
    if (next_i < next_j) {
      next_i += step_i;
      i += si;
    } else {
      next_j += step_j;
      j += sj;
    }
  }
  return false;
}

}  // namespace parmg
