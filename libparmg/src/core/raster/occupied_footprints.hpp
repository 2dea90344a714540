// SPDX-License-Identifier: BSD-3-Clause
// Step 1 of a scan (thesis §4.2, the occupied area): each detection's footprint, an annular
// sector of the polar raster, sampled at the centres of the map cells it covers.
#pragma once

#include <cstdint>
#include <vector>

#include "../kernels/fast_round.hpp"
#include "../kernels/kernels.hpp"
#include "parmg/core/polar_rasterizer.hpp"
#include "touched_cells.hpp"

namespace parmg::raster {

using kernels::FastCeil;
using kernels::FastFloor;

class OccupiedFootprints {
 public:
  /// Every footprint's cells into 'touched' (cleared first) with the maximum value per cell and
  /// layer. A cell takes the value of the patch bin holding its centre; the detection's own cell
  /// takes the value at the detection.
  void Collect(const PolarEvidence& evidence, const SensorPose2D& pose, const ScrollingLayers& layers,
               const kernels::Table& kernels, TouchedCells& touched);

 private:
  struct Box {  // a patch in the map plane, for one scan
    double peak_x, peak_y, x_lo, x_hi, y_lo, y_hi;
    double d0x, d0y, d1x, d1y;  // directions of its edges in the world
    bool isolated;              // its box meets no other patch's
  };
  void BuildBoxes(const PolarEvidence& evidence, const SensorPose2D& pose, double resolution_m);
  // The candidate cells of one patch, as runs along the rows (into spans_); returns their count.
  std::size_t BuildSpans(const OccupiedPatch& patch, const Box& box, const SensorPose2D& pose,
                         const ScrollingLayers& layers);

  std::vector<Box> boxes_;
  std::vector<std::uint32_t> by_x_;  // the boxes in order of x_lo (BuildBoxes' overlap sweep)
  std::vector<kernels::PatchSpan> spans_;
  std::vector<std::int32_t> hit_spans_, hit_cols_;  // the kernel's output: span, column, value
  std::vector<float> hit_values_;
};

}  // namespace parmg::raster
