// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "parmg/core/scrolling_layers.hpp"

namespace parmg {

/// The widest ego view RenderEgoView draws: the diagonal of the widest window (16384 / √2).
inline constexpr std::int64_t kMaxEgoViewCells = 11585;

/// An ego-view probability grid: square, centred on the reference view, vehicle forward = up.
/// Cell (row, col) is at ego-frame x = (c - row)·res ahead and y = (c - col)·res to the left of the
/// reference view, c = (size - 1) / 2: row 0 is the farthest ahead, column 0 the farthest left.
struct EgoGrid {
  std::int64_t size_cells = 0;
  double resolution_m = 0.0;
  std::int64_t stamp_us = 0;
  double reference_x_m = 0.0;  ///< Reference view in the world frame.
  double reference_y_m = 0.0;
  double yaw_rad = 0.0;            ///< Vehicle heading in the world frame.
  std::vector<float> probability;  ///< size², row-major; 0.5 where nothing is known.

  [[nodiscard]] float at(std::int64_t row, std::int64_t col) const {
    return probability[static_cast<std::size_t>(row * size_cells + col)];
  }
};

/// Calls f(index, x, y) with the world position of every cell centre of 'view' (row-major index):
/// row 0 is the farthest forward, column 0 the farthest left, the reference in the centre cell.
template <typename F>
void ForEachViewCell(const EgoGrid& view, F&& f) {
  const std::int64_t n = view.size_cells;
  const double c = static_cast<double>(n - 1) / 2.0, res = view.resolution_m;
  const double cy = std::cos(view.yaw_rad), sy = std::sin(view.yaw_rad);
  for (std::int64_t r = 0; r < n; ++r) {
    const double fwd = (c - static_cast<double>(r)) * res;
    for (std::int64_t col = 0; col < n; ++col) {
      const double left = (c - static_cast<double>(col)) * res;
      f(static_cast<std::size_t>(r * n + col), view.reference_x_m + cy * fwd - sy * left,
        view.reference_y_m + sy * fwd + cy * left);
    }
  }
}

/// Samples the layers at every ego-view cell centre (nearest world cell; a dynamic mark shows where
/// it exceeds the static value) and writes probabilities; cells outside the window are 0.5.
/// Resizes 'out' only if its size changed. This is the one re-sampling of the accumulated state,
/// done only when a view is asked for. The window must be below 16384 cells per side and the view
/// at most kMaxEgoViewCells (the overlay's candidate cells rely on it); std::invalid_argument else.
/// Probabilities are Logistic(ShownLogOdds(static, dynamic)) (parmg/core/rules.hpp); the vector
/// kernels (AVX2, AVX-512) give bit-identical results.
void RenderEgoView(const ScrollingLayers& layers, double reference_x_m, double reference_y_m, double yaw_rad,
                   std::int64_t size_cells, EgoGrid& out);

}  // namespace parmg

namespace parmg {

/// A cell of the two-slice height-augmented map, in the ego frame of the view (x forward, y left,
/// metres from the reference view; z above the ground).
struct SlicePoint {
  float x_m;
  float y_m;
  float z_m;
  float probability;
};

/// Cell-state thresholds of RADAR_ISM.md section 7 (eq. 5.1): occupied p > occupied_above,
/// empty p < empty_below, unknown otherwise.
struct CellStateThresholds {
  float occupied_above = 0.55F;
  float empty_below = 0.45F;
};

/// Adaptive height augmentation (thesis 4.3.1) of the accumulated world-aligned layers: occupied
/// cells at z = occupied_z_m (the reference view's height above ground), empty cells at z = 0
/// (the road); unknown cells are left out. No re-sampling: one point per known window cell at its
/// world centre ((g + 0.5)·res), which is also the centre of an OctoMap voxel of the same
/// resolution. Clears 'out'.
void TwoSliceWorldCells(const ScrollingLayers& layers, float occupied_z_m, const CellStateThresholds& thresholds,
                        std::vector<SlicePoint>& out);

}  // namespace parmg
