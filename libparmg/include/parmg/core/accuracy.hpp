// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "parmg/core/ego_view.hpp"

namespace parmg {

/// What the ground truth says a sensor could see of a cell (docs/map-outputs.md, "Accuracy"):
/// ray-cast from the radars' poses over the scene so far, independent of the map being scored.
enum VisibleLabel : std::uint8_t {
  kUnseen = 0,          ///< no ray reached it: not scored
  kVisibleFree = 1,     ///< a ray passed through it before its first occupied cell
  kVisibleSurface = 2,  ///< the first occupied cell on a ray
  /// Within a ray's reach but never seen: behind the first occupied cell of every ray that reached
  /// it, or inside an object. Not scored, except by leaked_free. (3 is the ground truth's own.)
  kHidden = 4,
};

/// How a probability grid scores against the visible ground truth. V = the visible cells
/// (surface or free). A rate whose denominator is zero is NaN.
struct AccuracyMetrics {
  std::size_t visible_surface = 0;  ///< |surface|
  std::size_t visible_free = 0;     ///< |visible free|
  std::size_t map_occupied = 0;     ///< cells of V with p > occupied_above
  std::size_t map_empty = 0;        ///< cells of V with p < empty_below
  std::size_t map_known = 0;        ///< cells of V that are occupied or empty in the map
  std::size_t surface_empty = 0;    ///< surface cells the map calls empty (the worst error)
  std::size_t hidden_empty = 0;     ///< hidden cells the map calls empty
  /// Map-occupied cells of V with a surface cell within 'tolerance' cells (Chebyshev).
  double occupied_precision = 0.0;
  /// Surface cells with a map-occupied cell (anywhere) within the tolerance.
  double occupied_recall = 0.0;
  double occupied_f1 = 0.0;  ///< harmonic mean of the two above; 0 with surfaces but no map-occupied cell
  /// Map-empty cells of V that are visible free (no tolerance).
  double free_precision = 0.0;
  /// Visible free cells that are map-empty.
  double free_recall = 0.0;
  /// Free evidence where no sensor could see: hidden_empty / (hidden_empty + map_empty), the share
  /// of the map's empty cells within the radars' reach that lie behind surfaces or inside objects.
  /// Free precision cannot see these: it counts visible cells only.
  double leaked_free = 0.0;
  /// map_known / |V|.
  double coverage = 0.0;
  /// Intersection over union per class over V, no tolerance: occupied = map-occupied vs surface,
  /// free = map-empty vs visible free; miou is their mean.
  double iou_occupied = 0.0;
  double iou_free = 0.0;
  double miou = 0.0;
  /// Over every cell of V (unknown ones at their p, 0.5): the probability that a random surface
  /// cell has a higher p than a random visible free one, ties counting half.
  double roc_auc = 0.0;
};

/// Scores 'probability' (size² cells, row-major, 0.5 = unknown) against 'labels' (size²
/// VisibleLabel values). Throws std::invalid_argument when the sizes differ.
AccuracyMetrics ScoreAgainstVisibleTruth(const std::vector<float>& probability, const std::vector<std::uint8_t>& labels,
                                         std::int64_t size_cells, const CellStateThresholds& thresholds = {},
                                         int tolerance_cells = 1);

}  // namespace parmg
