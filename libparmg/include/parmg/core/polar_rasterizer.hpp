// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "parmg/core/scrolling_layers.hpp"
#include "parmg/model/polar_evidence.hpp"

namespace parmg {

/// A sensor's pose in the map plane: position in metres and heading (yaw) in radians.
struct SensorPose2D {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
};

/// What one rasterisation touched.
struct RasterStats {
  std::size_t free_cells = 0;      ///< Cells that received free evidence.
  std::size_t occupied_cells = 0;  ///< Cells that received occupied evidence (static or dynamic).
};

/// Rasterises one sensor's polar evidence into the world-aligned layers, each affected cell once
/// per scan. The free area is a union of wedges (runs of azimuth bins with equal reaches); each
/// wedge is filled row by row over the cell interval it covers, so per cell the work is a table
/// lookup by squared range and an add. A cell belongs to the bin whose edges bracket the
/// azimuth of its centre; adjacent wedges share their edge, so no cell is counted twice.
/// Occupied patches are small and sampled per cell. Scratch buffers are kept: a warmed-up
/// rasteriser does not allocate. The method in the order of chapter 4: src/core/raster/.
class PolarRasterizer {
 public:
  /// Free evidence by squared range, built from a model's free-evidence tables. Sensors whose
  /// models give the same tables can share one, which keeps it in cache.
  struct RangeTables;
  [[nodiscard]] static std::shared_ptr<RangeTables> NewRangeTables();

  /// 'grid' is the sensor model's raster; its azimuth range must lie within (-89°, 89°).
  /// 'shared' (optional) holds range tables shared with other rasterisers of the same grid.
  explicit PolarRasterizer(const PolarGrid& grid, std::shared_ptr<RangeTables> shared = nullptr);
  ~PolarRasterizer();
  PolarRasterizer(PolarRasterizer&&) noexcept;
  PolarRasterizer& operator=(PolarRasterizer&&) noexcept;

  /// Adds the evidence of one scan to 'layers' (static: occupied static + free; dynamic: occupied
  /// dynamic; the dynamic layer must already be decayed to this scan's time), each touched cell by UpdateLogOdds
  /// (parmg/core/rules.hpp). Occupied evidence replaces free evidence in its cells.
  RasterStats Apply(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers, float limit);

  /// Appends to 'out' the layer slots that the last Apply gave static occupied evidence.
  void StaticHitSlots(std::vector<std::uint32_t>& out) const;

 private:
  struct State;  // the method's pieces and their scratch (src/core/raster/)
  std::unique_ptr<State> state_;
};

}  // namespace parmg
