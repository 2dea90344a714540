// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/core/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace parmg {

GridMetrics ComputeMetrics(const std::vector<float>& probability, const CellStateThresholds& thresholds) {
  GridMetrics m;
  m.cells = probability.size();
  double entropy_sum = 0.0;
  for (const float p : probability) {
    if (p > thresholds.occupied_above) {
      ++m.occupied;
    } else if (p < thresholds.empty_below) {
      ++m.empty;
    } else {
      ++m.unknown;
    }
    if (p > 0.0F && p < 1.0F) entropy_sum += BinaryEntropyBits(p);
  }
  if (m.cells > 0) {
    m.sparsity = static_cast<double>(m.unknown) / static_cast<double>(m.cells);
    m.entropy = entropy_sum / static_cast<double>(m.cells);
  }
  return m;
}

GridMetrics RawDetectionMetrics(const std::vector<std::pair<float, float>>& detections_xy_m, std::int64_t size_cells,
                                double resolution_m, const CellStateThresholds& thresholds) {
  // Distinct detection cells; the grid itself need not be built: every other cell is p = 0.5
  // (unknown, entropy 1 bit), a detection cell p = 1 (occupied, left out of the entropy sum).
  const double centre = static_cast<double>(size_cells - 1) / 2.0;
  thread_local std::vector<std::int64_t> cells;  // every scan of parmg map: no allocation once warm
  cells.clear();
  for (const auto& [x, y] : detections_xy_m) {
    const double row = std::round(centre - x / resolution_m);
    const double col = std::round(centre - y / resolution_m);
    if (row < 0 || col < 0 || row >= static_cast<double>(size_cells) || col >= static_cast<double>(size_cells))
      continue;
    cells.push_back(static_cast<std::int64_t>(row) * size_cells + static_cast<std::int64_t>(col));
  }
  std::sort(cells.begin(), cells.end());
  const auto distinct = static_cast<std::size_t>(std::unique(cells.begin(), cells.end()) - cells.begin());
  GridMetrics m;
  m.cells = static_cast<std::size_t>(size_cells * size_cells);
  const bool one_is_occupied = 1.0F > thresholds.occupied_above;
  m.occupied = one_is_occupied ? distinct : 0;
  m.unknown = m.cells - distinct;
  m.sparsity = m.cells > 0 ? static_cast<double>(m.unknown) / static_cast<double>(m.cells) : 0.0;
  m.entropy = m.cells > 0 ? static_cast<double>(m.unknown) / static_cast<double>(m.cells) : 0.0;  // 1 bit each
  return m;
}

}  // namespace parmg
