// SPDX-License-Identifier: BSD-3-Clause
// The innermost loops of the rasteriser and the ego view, once per instruction set: scalar.cpp
// (any CPU), avx2.cpp and avx512.cpp (x86-64, each compiled with its own -m flags). The method
// around them (raster/, ego_view.cpp) picks one Table per call through Active() and is written
// once. Every kernel of a row runs the scalar twin's float operations in the same order, lane by
// lane (the files are compiled with -ffp-contract=off), so all tables give the same bits; the
// rule each one applies is named in parmg/core/rules.hpp.
//
// The vector files are compiled for a CPU the program may not run on: they must not define or
// instantiate anything the linker could share with other files (inline functions, templates of
// the standard library). They include this header, <immintrin.h> and the constants of rules.hpp
// and fast_atan.hpp only, and keep their helpers in an anonymous namespace.
#pragma once

#include <cstddef>
#include <cstdint>

namespace parmg::kernels {

/// One row of the free area: window columns [c0, c1) with their squared reaches in 'free2'/'los2'
/// (indexed by window column, readable up to c1 + 15), the layer cell of column c at row[c + offset].
struct FreeRow {
  float* row;
  std::int64_t offset;
  const float* free2;
  const float* los2;
  const float* table;  // (line of sight, past it) pairs of free log-odds by range bin
  std::int32_t last_index;
  float inv_step;
  float resolution;
  float qx_origin;  // x of window column 0's centre relative to the sensor
  float qy2;
  float limit;
  // The evidential layers' cells of the same row, indexed like 'row' (ScrollingLayers::
  // EnableEvidence; the *_evidence kernels only): whether hit (readable 16 bytes past the row's
  // cells), and where it was, free evidence, occupied evidence, discount.
  const std::uint8_t* hit_row = nullptr;
  float* free_row = nullptr;
  const float* occupied_row = nullptr;
  const float* discount_row = nullptr;
};

/// One occupied patch seen from the rows of the map: where cells fall in the patch's raster.
struct PatchRow {
  float resolution;
  float cos_yaw, sin_yaw;
  float range0, inv_range_step, range_bins;
  float azimuth0, inv_azimuth_step, azimuth_bins;
  std::uint32_t azimuth_bins_u;
  const float* values;  // range-major, azimuth_bins per range bin
};

/// One row's run of candidate cells of an occupied patch.
struct PatchSpan {
  std::int64_t gx_begin, gy;
  std::int32_t n;
  float qx0, qy;           // the first cell's centre relative to the sensor
  std::uint32_t row_slot;  // the layers' slot of ring column 0 in this row
  std::int32_t ring_col;   // the ring column of gx_begin: slots without a division per cell
};

/// The free area's wedges side by side, eight per block (block b holds wedges 8b ... 8b + 7; a
/// bit per wedge of a block in the byte arrays), with what bounds their interval in a row.
struct WedgeRows {
  const double* start_slope;  // an edge's crossing of row qy, in cells: slope·qy + sx_cells
  const double* end_slope;
  const double* free2;  // the free reach squared
  const std::int64_t* gy_begin;
  const std::int64_t* gy_end;  // the rows the wedge can reach, [begin, end)
  const std::uint8_t* valid;   // wedges of the block to do (a wedge with a level edge is not)
  const std::uint8_t* start_bounds_hi;
  const std::uint8_t* end_bounds_lo;
  std::size_t blocks;
};

/// One row of the free area, for the wedges' intervals.
struct RowQuery {
  std::int64_t gy;
  double qy, qy2, qy2_low;  // qy² a little low: a wedge whose free2 is below it misses the row
  double sx_cells, inv_res, res;
  double win_lo, win_hi;  // the window's columns [lo, hi)
};

/// The ego view's sampling of the world window (16.16 fixed-point positions, window-relative).
struct ViewGeometry {
  std::int32_t side;
  std::int32_t col_base;  // ring column of the window's first column
  std::int32_t row_base;
  std::int32_t step_x;  // one column right in the image: one cell to the vehicle's right
  std::int32_t step_y;
};

/// The ego view's placement, for mapping world cells back onto it (the dynamic overlay).
struct OverlayGeometry {
  double rx, ry, cos_yaw, sin_yaw, centre;
  std::int64_t size_cells;
};

/// Free evidence into window columns [c0, c1) of a row (UpdateLogOdds per cell, the table value
/// of the cell's range bin); returns the cells updated. 'Clipped': every cell is free and in line
/// of sight (the caller clipped the span), the reach arrays are not read. 'Tested': a cell is
/// updated only within free2, and takes the past-line-of-sight value beyond los2.
using FreeCellsFn = std::size_t (*)(const FreeRow& row, std::int64_t c0, std::int64_t c1);
/// A wedge's squared reaches into columns [c0, c1) of the row's per-column arrays.
using SetReachesFn = void (*)(float* free2, float* los2, std::int64_t c0, std::int64_t c1, float free2_value,
                              float los2_value);
/// Samples a patch at the cells of its row spans: every cell whose centre falls inside the patch
/// raster with a non-zero value, as (span, column in span, value), spans then columns in order.
/// The outputs need 16 spare slots past the cell count.
using SampleSpansFn = std::size_t (*)(const PatchRow& patch, const PatchSpan* spans, std::size_t count,
                                      std::int32_t* hit_span, std::int32_t* hit_col, float* hit_value);
/// The intervals [lo, hi) of world columns that the wedges reaching row q.gy cover, clipped to the
/// window and, for long ones (more than 24 cells), to the reach disc with a little slack (the
/// free-cell kernel's per-cell test decides); in wedge order, with each interval's wedge. The
/// outputs need 8 spare slots past the wedge count.
using RowIntervalsFn = std::size_t (*)(const WedgeRows& w, const RowQuery& q, std::int64_t* lo, std::int64_t* hi,
                                       std::int64_t* wedge);
/// Logistic of the layer at output columns [0, n) of an ego-view row (0.5 outside the window),
/// n <= size; returns n (the scalar twin finishes the row from there).
using ViewRowFn = std::int64_t (*)(const float* layer, const ViewGeometry& g, std::int32_t fx, std::int32_t fy,
                                   std::int64_t size, float* dst);
/// Dynamic marks slots[begin, n) onto the ego view, where the output rule shows them; returns n
/// (the scalar twin does the rest).
using OverlayFn = std::size_t (*)(const std::uint32_t* slots, std::size_t begin, std::size_t count,
                                  const float* dynamic_layer, const float* static_layer, const ViewGeometry& g,
                                  const OverlayGeometry& o, const std::int32_t* row_fx, const std::int32_t* row_fy,
                                  float* out);

/// The sums of the shown-cell records (parmg/core/cell_stats.hpp) an ego-view row samples: the
/// entropy field, the occupied and the empty counts. Integers, so every table gives the same sums.
struct RecordSums {
  std::uint64_t entropy = 0, occupied = 0, empty = 0;
};
/// A run of an ego-view row that stays inside the window and on one side of the ring's wrap in
/// each axis: its cells sample slot (fy >> 16)·side + (fx >> 16) + offset, fx and fy stepping by
/// (step_x, step_y) a cell.
struct StatsRun {
  std::int32_t side, offset, step_x, step_y;
};
/// Adds the records of cells [0, n) of a run starting at (fx, fy) to 'sums', n <= size; returns n
/// (the scalar twin finishes the run from there).
using ViewStatsFn = std::int64_t (*)(const std::uint32_t* records, const StatsRun& run, std::int32_t fx,
                                     std::int32_t fy, std::int64_t size, RecordSums& sums);
/// The record fields (CellStatsRecord): entropy in units of 2^-29 bit in bits [0, 30), the
/// occupied flag at bit 30 and the empty flag at bit 31.
inline constexpr int kRecordEntropyBits = 29;
inline constexpr std::uint32_t kRecordEntropyMask = (std::uint32_t{1} << 30) - 1;
inline constexpr int kRecordOccupiedShift = 30;
inline constexpr int kRecordEmptyShift = 31;
inline constexpr std::uint32_t kRecordFlagMask = 1;
inline constexpr std::uint32_t kUnknownRecord = std::uint32_t{1} << kRecordEntropyBits;  // p = 0.5: 1 bit

struct Table {
  const char* name;
  FreeCellsFn free_cells_clipped;
  FreeCellsFn free_cells_tested;
  FreeCellsFn free_cells_clipped_evidence;
  FreeCellsFn free_cells_tested_evidence;
  SetReachesFn set_reaches;
  RowIntervalsFn row_intervals;
  SampleSpansFn sample_spans;
  ViewRowFn view_row;
  OverlayFn overlay;
  ViewStatsFn view_stats;
};

extern const Table kScalar;  // scalar.cpp
// The scalar kernels that vector tables reuse where no twin pays, by name: a table of addresses
// of functions is constant-initialised (no code of a vector file runs before main).
std::size_t RowIntervalsScalar(const WedgeRows& w, const RowQuery& q, std::int64_t* lo, std::int64_t* hi,
                               std::int64_t* wedge);
std::size_t OverlayScalar(const std::uint32_t* slots, std::size_t begin, std::size_t count, const float* dynamic_layer,
                          const float* static_layer, const ViewGeometry& g, const OverlayGeometry& o,
                          const std::int32_t* row_fx, const std::int32_t* row_fy, float* out);
#if PARMG_SIMD
// AVX2's evidential free cells, which the AVX-512 table uses too (an AVX-512 CPU has AVX2).
std::size_t FreeCellsEvidenceClippedAvx2(const FreeRow& a, std::int64_t c0, std::int64_t c1);
std::size_t FreeCellsEvidenceTestedAvx2(const FreeRow& a, std::int64_t c0, std::int64_t c1);
extern const Table kAvx2;    // avx2.cpp
extern const Table kAvx512;  // avx512.cpp
#endif

/// The widest table the CPU has and LimitSimd allows (parmg/core/simd.hpp).
const Table& Active();

}  // namespace parmg::kernels
