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
/// rasteriser does not allocate.
class PolarRasterizer {
 public:
  /// Free evidence by squared range, built from a model's free-evidence tables. Sensors whose
  /// models give the same tables can share one, which keeps it in cache.
  struct RangeTables {
    float inv_step = 0.0F;  // 1 / range bin
    std::int32_t last_index = 0;
    std::vector<float> by_range;                 // (line of sight, past it) pairs by range bin
    std::vector<float> source_los, source_nlos;  // the per-range-bin tables they were built from
    bool nlos_is_zero = false;
    bool nlos_equals_los = false;  // then line of sight does not matter
  };

  /// The wedges' per-row constants side by side, eight per block (for the vector code).
  struct WedgeSoA {
    std::vector<double> start_slope, end_slope, free2;
    std::vector<std::int64_t> gy_begin, gy_end;
    std::vector<std::uint8_t> valid, start_bounds_hi, end_bounds_lo;  // one bit per wedge of a block
  };

  /// One row's run of candidate cells of an occupied patch (for the vector code).
  struct PatchSpan {
    std::int64_t gx_begin, gy;
    std::int32_t n;
    float qx0, qy;           // the first cell's centre relative to the sensor
    std::uint32_t row_slot;  // the layers' slot of ring column 0 in this row
    std::int32_t ring_col;   // the ring column of gx_begin: slots without a division per cell
  };

  /// 'grid' is the sensor model's raster; its azimuth range must lie within (-90°, 90°).
  /// 'shared' (optional) holds range tables shared with other rasterisers of the same grid.
  explicit PolarRasterizer(const PolarGrid& grid, std::shared_ptr<RangeTables> shared = nullptr);

  /// Adds the evidence of one scan to 'layers' (static: occupied static + free; dynamic: occupied
  /// dynamic; the dynamic layer must already be decayed to this scan's time, or its decay deferred), clamping every
  /// touched cell to [-limit, limit]. Occupied evidence replaces free evidence in its cells.
  RasterStats Apply(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers, float limit);

  /// Appends to 'out' the layer slots that the last Apply gave static occupied evidence.
  void StaticHitSlots(std::vector<std::uint32_t>& out) const {
    for (const Touched& t : touched_) {
      if (t.has_static) out.push_back(t.slot);
    }
  }

 private:
  struct Touched {
    std::uint32_t slot = 0;
    std::uint32_t hash_bucket = 0;  // where slot_hash_ points at it
    float saved_static = 0.0F;
    float static_max = 0.0F;
    float dynamic_max = 0.0F;
    bool has_static = false;
    bool has_dynamic = false;
  };
  static constexpr std::uint32_t kEmptyBucket = 0xFFFFFFFFU;
  Touched& TouchedCell(std::uint32_t slot);     // the entry of 'slot', added if new
  Touched& NewTouchedCell(std::uint32_t slot);  // a new entry, of a cell no other patch has (not in the table)
  std::uint32_t Insert(std::uint32_t slot, std::uint32_t index);
  // Fibonacci hashing: the product's high bits, which depend on every bit of the slot.
  [[nodiscard]] std::uint32_t Bucket(std::uint32_t slot) const { return (slot * 0x9E3779B1U) >> hash_shift_; }
  std::uint32_t hash_shift_ = 31;  // set with the table

  void CollectOccupied(const PolarEvidence& evidence, const SensorPose2D& pose, const ScrollingLayers& layers);
  std::size_t ApplyFree(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers, float limit);

  // A run of azimuth bins with the same reaches: a wedge of the free area.
  struct Run {
    std::uint32_t first_edge;  // the wedge is [edge(first_edge), edge(last_edge))
    std::uint32_t last_edge;
    float los_m;
    float free_m;
    std::int64_t gy_begin = 0;  // rows the wedge can reach, [begin, end)
    std::int64_t gy_end = 0;
    // Set per scan, for the row loop:
    bool start_bounds_hi = false, end_bounds_lo = false, level_edge = false;
    double start_slope = 0.0, end_slope = 0.0;  // edge crossing in cells per metre of qy
    float free2 = 0.0F, los2 = 0.0F;            // reaches squared
  };
  void BuildRuns(const PolarEvidence& evidence);

  // With one reach per wedge: in which rows each wedge lies wholly within its reach ("whole":
  // no clipping, and adjacent whole wedges form one interval, that of their outer edges) and in
  // which it reaches the row only in part (an "edge" wedge), as events along the rows.
  struct RowEvent {
    std::int64_t gy;
    std::uint32_t wedge;
    std::uint8_t kind;  // in this order at one row: 0 reaches, 1 whole, 2 no longer whole, 3 gone
  };
  void BuildWholeRows(double sensor_y_m, double resolution_m, std::int64_t rows_begin, std::int64_t rows_end);
  void ApplyEvent(const RowEvent& event);
  [[nodiscard]] bool IsWhole(std::uint32_t wedge) const {
    return ((whole_bits_[wedge >> 6] >> (wedge & 63U)) & 1U) != 0;
  }
  [[nodiscard]] std::uint32_t NextWhole(std::uint32_t from) const;  // the first whole wedge >= from, or the count
  // The last wedge of the run of whole ones from 'first': the next is not whole or not adjacent.
  [[nodiscard]] std::uint32_t WholeRunEnd(std::uint32_t first) const;
  void RefreshRangeTables(const PolarEvidence& evidence);

  PolarGrid grid_;
  std::vector<double> edge_rad_;             // azimuth of every bin edge, sensor frame
  std::vector<double> edge_cos_, edge_sin_;  // and its direction
  // Rebuilt only when a model's free-evidence tables change.
  std::shared_ptr<RangeTables> tables_;
  // Scratch, reused across scans.
  std::vector<Run> runs_;
  std::vector<double> edge_dx_, edge_dy_;  // world direction of every bin edge for this scan
  std::vector<double> edge_cot_;
  std::vector<std::uint32_t> by_first_row_, active_;  // wedges by first row; those that reach this row
  std::vector<float> row_free2_, row_los2_;           // per window column of the row being filled
  WedgeSoA wedges_;
  std::vector<std::uint32_t> level_wedges_;                      // wedges with an edge along the rows (scalar code)
  std::vector<std::int64_t> entry_lo_, entry_hi_, entry_wedge_;  // one row's intervals
  std::vector<RowEvent> events_, scratch_events_;                // by row, then kind
  std::vector<std::uint32_t> edge_list_;                         // edge wedges of the row, in azimuth order
  std::vector<std::uint64_t> whole_bits_;                        // whole wedges of the row
  std::vector<std::uint64_t> break_bits_;                        // wedges without a neighbour after them
  std::vector<std::uint32_t> event_counts_;                      // for sorting the events
  std::vector<std::uint32_t> slot_hash_;  // open-addressed: slot -> index into touched_ (kEmptyBucket: none)
  std::vector<Touched> touched_;
  struct PatchBox {  // a patch in the map plane, for one scan
    double peak_x, peak_y, x_lo, x_hi, y_lo, y_hi;
    double d0x, d0y, d1x, d1y;  // directions of its edges in the world
    bool isolated;              // its box meets no other patch's
  };
  std::vector<PatchBox> boxes_;
  // One patch's candidate row spans, and the cells with evidence: span, column, value.
  std::vector<PatchSpan> patch_spans_;
  std::vector<std::int32_t> hit_spans_, hit_cols_;
  std::vector<float> hit_values_;
};

}  // namespace parmg
