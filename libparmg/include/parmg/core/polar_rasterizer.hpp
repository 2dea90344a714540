// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstddef>
#include <cstdint>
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

/// Rasterises one sensor's polar evidence into the world-aligned layers: each affected cell is
/// visited once per scan, its centre mapped to the sensor's (range, azimuth) and looked up in the
/// evidence. Per-sensor tables (an azimuth lookup by tan θ) are built once from the model's grid;
/// scratch buffers are kept, so a warmed-up rasteriser does not allocate.
class PolarRasterizer {
 public:
  /// 'grid' is the sensor model's raster; its azimuth range must lie within (-90°, 90°).
  explicit PolarRasterizer(const PolarGrid& grid);

  /// Adds the evidence of one scan to 'layers' (static: occupied static + free; dynamic: occupied
  /// dynamic; the dynamic layer must already be decayed to this scan's time), clamping every
  /// touched cell to [-limit, limit]. Occupied evidence replaces free evidence in its cells.
  RasterStats Apply(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers, float limit);

 private:
  struct Touched {
    std::uint32_t slot;
    float saved_static;
    float static_max;
    float dynamic_max;
    bool has_static;
    bool has_dynamic;
  };

  void CollectOccupied(const PolarEvidence& evidence, const SensorPose2D& pose, const ScrollingLayers& layers);
  std::size_t ApplyFree(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers, float limit);

  PolarGrid grid_;
  double tan_min_ = 0.0;
  double tan_max_ = 0.0;
  double tan_lut_scale_ = 0.0;
  std::vector<std::uint32_t> tan_to_bin_;  // azimuth bin of atan(t) for t in [tan_min, tan_max)
  // Scratch, reused across scans.
  std::vector<float> los2_;
  std::vector<float> free2_;
  std::vector<std::uint32_t> slot_index_;  // sparse set over layer slots -> index into touched_
  std::vector<Touched> touched_;
};

}  // namespace parmg
