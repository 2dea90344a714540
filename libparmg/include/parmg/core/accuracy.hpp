// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "parmg/core/ego_view.hpp"

namespace parmg {

/// How a probability grid scores against ground truth (docs/map-outputs.md, "Accuracy").
/// Ground truth labels each cell occupied or free; its *surface* cells are the occupied ones with a
/// free 4-neighbour (the cells a sensor can see; a building's interior is not scored). A rate
/// whose denominator is zero is NaN.
struct AccuracyMetrics {
  std::size_t map_occupied = 0;      ///< p > occupied_above
  std::size_t map_empty = 0;         ///< p < empty_below
  std::size_t surface_observed = 0;  ///< surface cells with a map-known cell within the tolerance
  std::size_t scored_cells = 0;      ///< cells in the ROC AUC: map-known, free or surface
  /// Map-occupied cells with a ground-truth occupied cell within 'tolerance' cells (Chebyshev).
  double occupied_precision = 0.0;
  /// Observed surface cells with a map-occupied cell within the tolerance.
  double occupied_recall = 0.0;
  /// Map-empty cells whose ground truth is free (no tolerance).
  double free_precision = 0.0;
  /// Probability that a random scored occupied cell has a higher p than a random scored free
  /// one (ties count half): the area under the ROC curve of p as an occupancy classifier.
  double roc_auc = 0.0;
};

/// Scores 'probability' (size² cells, row-major, 0.5 = unknown) against 'occupied' (size² labels,
/// non-zero = occupied). "Map-known" means p differs from 0.5.
AccuracyMetrics ScoreAgainstGroundTruth(const std::vector<float>& probability,
                                        const std::vector<std::uint8_t>& occupied, std::int64_t size_cells,
                                        const CellStateThresholds& thresholds = {}, int tolerance_cells = 1);

}  // namespace parmg
