// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include "parmg/core/ego_view.hpp"

namespace parmg {

/// The map metrics of the thesis (chapter 5, RADAR_ISM.md section 7) over one grid.
struct GridMetrics {
  std::size_t cells = 0;
  std::size_t occupied = 0;  ///< p > occupied_above (0.55)
  std::size_t empty = 0;     ///< p < empty_below (0.45)
  std::size_t unknown = 0;   ///< otherwise
  double sparsity = 0.0;     ///< unknown / cells (eq. 5.2)
  double entropy =
      0.0;  ///< mean binary entropy in bits over all cells, cells with p exactly 0 or 1 left out (eq. 5.4-5.5)
};

/// The binary entropy of p in bits (p in (0, 1)): a cell's term of GridMetrics::entropy.
inline double BinaryEntropyBits(double p) {
  return -p * std::log2(p) - (1.0 - p) * std::log2(1.0 - p);
}

/// Metrics of a probability grid.
GridMetrics ComputeMetrics(const std::vector<float>& probability, const CellStateThresholds& thresholds = {});

/// The raw-detection baseline: the detections (ego-view metres, x forward, y left of the
/// reference view) projected on an empty grid of the view's size and resolution, detection cells
/// p = 1, all others 0.5. Returns its metrics; detections outside the grid are ignored.
GridMetrics RawDetectionMetrics(const std::vector<std::pair<float, float>>& detections_xy_m, std::int64_t size_cells,
                                double resolution_m, const CellStateThresholds& thresholds = {});

}  // namespace parmg
