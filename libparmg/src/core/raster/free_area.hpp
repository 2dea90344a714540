// SPDX-License-Identifier: BSD-3-Clause
// Step 2 of a scan (thesis §4.2, the empty area): every map cell inside the free reach of its
// azimuth bin gets the free evidence of its range bin, once per scan.
#pragma once

#include <cstdint>
#include <vector>

#include "../kernels/kernels.hpp"
#include "../kernels/wedge_interval.hpp"
#include "parmg/core/polar_rasterizer.hpp"

namespace parmg {

struct PolarRasterizer::RangeTables {
  float inv_step = 0.0F;  // 1 / range bin
  std::int32_t last_index = 0;
  std::vector<float> by_range;                 // (line of sight, past it) pairs by range bin
  std::vector<float> source_los, source_nlos;  // the per-range-bin tables they were built from
  bool nlos_is_zero = false;
  bool nlos_equals_los = false;  // then line of sight does not matter

  /// Rebuilds the pairs when the model's tables differ (bit for bit) from the last ones.
  void Refresh(const PolarEvidence& evidence, const PolarGrid& grid);
  /// One reach per wedge: nothing past line of sight, or the same evidence past it as in it.
  [[nodiscard]] bool OneReach() const { return nlos_is_zero || nlos_equals_los; }
};

}  // namespace parmg

namespace parmg::raster {

/// The free area is a union of wedges: runs of azimuth bins with the same reaches. A cell belongs
/// to the bin whose edges bracket the azimuth of its centre (the start edge inclusive); adjacent
/// wedges share their edge, so no cell is counted twice. Each wedge is filled row by row over the
/// interval of cells it covers, so per cell the work is a table lookup by squared range and an add.
class FreeArea {
 public:
  explicit FreeArea(const PolarGrid& grid);

  /// Adds the scan's free evidence to the static layer; returns the cells updated.
  std::size_t Apply(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers, float limit,
                    const PolarRasterizer::RangeTables& tables, const kernels::Table& kernels);

 private:
  // A wedge: bins [first_edge, last_edge) with one line-of-sight and one free reach.
  struct Wedge {
    std::uint32_t first_edge;
    std::uint32_t last_edge;
    float los_m;
    float free_m;
    std::int64_t gy_begin = 0;  // rows the wedge can reach, [begin, end)
    std::int64_t gy_end = 0;
    // How its edges bound a row: cross(d0, q) >= 0 at the start edge (inclusive), cross(q, d1) > 0
    // at the end edge (exclusive). An edge pointing up bounds qx from above at the start edge.
    bool start_bounds_hi = false, end_bounds_lo = false, level_edge = false;
    double start_slope = 0.0, end_slope = 0.0;  // edge crossing in cells per metre of qy
    float free2 = 0.0F, los2 = 0.0F;            // reaches squared
  };
  // This scan's placement of the window and the sensor.
  struct Scan {
    double res, inv_res, sx, sy, sx_cells;  // sx_cells: the sensor's x in cells, less half a cell
    std::int64_t side, wx0, wy0, col_base, row_base;
    double crossing_lo, crossing_hi;  // an edge crossing is clamped to just outside the window
    bool one_reach;
  };
  // One row being filled.
  struct Row {
    std::int64_t gy;
    double qy, qy2;
    float qy2_low;              // qy² a little low: a wedge whose free2 is below it misses the row
    float* cells;               // the static layer's ring row
    const float* ahead;         // a row a few rows on, prefetched while this one is filled
    std::int64_t span0, span1;  // the span of adjacent intervals not filled yet (window columns)
  };

  // wedges.cpp: the wedges of a scan and their rows; free_area.cpp: their interval in a row.
  // Which bins a pass fills, and with which reach: every bin with its two reaches; every bin
  // with its free reach (the same table past line of sight as in it); every bin up to its line of
  // sight (nothing past it); the bins wholly in line of sight; the bins wholly past it.
  enum class Bins { kAll, kOneTable, kLineOfSightPart, kWhollyInLineOfSight, kWhollyPastLineOfSight };
  static bool EachBinHasOneTable(const PolarEvidence& evidence);
  std::size_t Pass(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers, float limit,
                   const PolarRasterizer::RangeTables& tables, const kernels::Table& kernels, Bins bins,
                   bool one_reach);
  void BuildWedges(const PolarEvidence& evidence, Bins bins);
  void OrientWedges(const SensorPose2D& pose, const Scan& scan, std::int64_t& rows_begin, std::int64_t& rows_end);
  void BuildWedgeRows();  // the wedges' row constants for the interval kernel
  void Interval(const Wedge& wedge, double qy, const Scan& scan, std::int64_t& lo, std::int64_t& hi) const;
  // Where an edge of the given slope crosses row qy, in cells, clamped to just outside the window.
  static double Crossing(double slope, double qy, const Scan& scan) {
    return kernels::Crossing(slope, qy, scan.sx_cells, scan.crossing_lo, scan.crossing_hi);
  }
  void LevelInterval(const Wedge& wedge, double qy, const Scan& scan, std::int64_t& lo, std::int64_t& hi) const;
  // With one reach per wedge: in which rows each wedge lies wholly within its reach ("whole": no
  // clipping, and adjacent whole wedges form one interval, that of their outer edges) and in
  // which it reaches the row only in part (an "edge" wedge), as events along the rows.
  void BuildWholeRows(const Scan& scan, std::int64_t rows_begin, std::int64_t rows_end);
  struct RowEvent {
    std::int64_t gy;
    std::uint32_t wedge;
    std::uint8_t kind;  // in this order at one row: 0 reaches, 1 whole, 2 no longer whole, 3 gone
  };
  void ApplyEvent(const RowEvent& event);
  [[nodiscard]] std::uint32_t NextWhole(std::uint32_t from) const;  // the first whole wedge >= from, or the count
  // The last wedge of the run of whole ones from 'first': the next is not whole or not adjacent.
  [[nodiscard]] std::uint32_t WholeRunEnd(std::uint32_t first) const;

  // free_area.cpp: the rows.
  void FillOneReachRow(Row& row, const Scan& scan, std::size_t& next_event);
  void FillTestedRow(Row& row, const Scan& scan);
  void Take(Row& row, const Scan& scan, const Wedge& wedge, std::int64_t lo, std::int64_t hi);
  void AddSpan(Row& row, const Scan& scan, std::int64_t c0, std::int64_t c1);
  void Flush(Row& row, const Scan& scan, std::int64_t c0, std::int64_t c1);

  // Per grid: every bin edge's azimuth and direction in the sensor frame.
  std::vector<double> edge_rad_, edge_cos_, edge_sin_;
  // Per scan.
  std::vector<Wedge> wedges_;
  std::vector<double> edge_dx_, edge_dy_, edge_cot_;  // world direction of the wedges' edges
  struct {  // the wedges' row constants side by side (kernels::WedgeRows views them)
    std::vector<double> start_slope, end_slope, free2;
    std::vector<std::int64_t> gy_begin, gy_end;
    std::vector<std::uint8_t> valid, start_bounds_hi, end_bounds_lo;
  } soa_;
  kernels::WedgeRows soa_view_{};
  std::vector<std::uint32_t> level_wedges_;                      // wedges with an edge along the rows
  std::vector<std::int64_t> entry_lo_, entry_hi_, entry_wedge_;  // one row's intervals
  std::vector<float> row_free2_, row_los2_;                      // per window column of the row being filled
  std::vector<RowEvent> events_, scratch_events_;                // by row, then kind
  std::vector<std::uint32_t> edge_list_;                         // edge wedges of the row, in azimuth order
  std::vector<std::uint64_t> whole_bits_;                        // whole wedges of the row
  std::vector<std::uint64_t> break_bits_;                        // wedges without a neighbour after them
  std::vector<std::uint32_t> event_counts_;                      // for sorting the events
  kernels::FreeRow args_{};                                      // the kernels' view of the row
  const kernels::Table* kernels_ = nullptr;
  ScrollingLayers* layers_ = nullptr;  // for its change log and the evidential layers
  bool evidence_ = false;              // the layers are evidential: the *_evidence kernels
  std::size_t filled_ = 0;
};

}  // namespace parmg::raster
