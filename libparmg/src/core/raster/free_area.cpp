// SPDX-License-Identifier: BSD-3-Clause
// The free area row by row: the wedges' intervals in each row, merged into spans of adjacent
// cells, each span updated by the kernel in one pass.
#include "free_area.hpp"

#include <algorithm>
#include <cmath>

#include "../kernels/fast_round.hpp"
#include "../kernels/wedge_interval.hpp"

namespace parmg::raster {

using kernels::FastCeil;
using kernels::FastFloor;

// Window columns [c0, c1) into the row's current span if adjacent, else the span is filled first.
[[gnu::always_inline]] inline void FreeArea::AddSpan(Row& row, const Scan& scan, std::int64_t c0, std::int64_t c1) {
  if (c0 == row.span1) {
    row.span1 = c1;
  } else if (c1 == row.span0) {
    row.span0 = c0;
  } else {
    Flush(row, scan, row.span0, row.span1);
    row.span0 = c0, row.span1 = c1;
  }
}

// The wedge's interval in row qy, [lo, hi) in world columns clipped to the window. Each edge bound
// is the same expression for both wedges that share the edge, so no cell is counted twice. An
// edge crosses the row at slope·qy + sx_cells cells, clamped to just outside the window (a
// near-level edge's slope is huge; the clamp keeps it in range and changes no interval).
[[gnu::always_inline]] inline void FreeArea::Interval(const Wedge& w, double qy, const Scan& scan, std::int64_t& lo,
                                                      std::int64_t& hi) const {
  if (w.level_edge) {  // an edge along the row: the general test (rare)
    LevelInterval(w, qy, scan, lo, hi);
    return;
  }
  kernels::WedgeInterval(Crossing(w.start_slope, qy, scan), Crossing(w.end_slope, qy, scan), w.start_bounds_hi,
                         w.end_bounds_lo, scan.wx0, scan.wx0 + scan.side, lo, hi);
}

// An edge along the row: the general test, each edge's crossing in cells exactly as the ordinary
// path computes it for the wedge next door.
void FreeArea::LevelInterval(const Wedge& w, double qy, const Scan& scan, std::int64_t& lo, std::int64_t& hi) const {
  const std::int64_t win_lo = scan.wx0, win_hi = scan.wx0 + scan.side;
  lo = win_lo, hi = win_hi;
  for (const auto& [edge, start] : {std::pair<std::uint32_t, bool>{w.first_edge, true}, {w.last_edge, false}}) {
    // The crossing in cells exactly as the ordinary path computes it for the wedge next door.
    const double dy = edge_dy_[edge], y = Crossing(edge_cot_[edge] * scan.inv_res, qy, scan);
    if (dy > 0.0) {
      start ? hi = std::min(hi, FastFloor(y) + 1) : lo = std::max(lo, FastFloor(y) + 1);
    } else if (dy < 0.0) {
      start ? lo = std::max(lo, FastCeil(y)) : hi = std::min(hi, FastCeil(y));
    } else if (start ? edge_dx_[edge] * qy < 0.0 : -qy * edge_dx_[edge] <= 0.0) {
      lo = hi;
    }
  }
}

std::size_t FreeArea::Apply(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers,
                            float limit, const PolarRasterizer::RangeTables& tables, const kernels::Table& kernels) {
  // With one reach per wedge (the evidence past line of sight is the same as in it, or none),
  // each wedge's interval is clipped to the cells within its reach, by the per-cell test itself
  // (r² is unimodal along a row, so they are contiguous); the spans then hold only free cells in
  // line of sight, and no per-column reaches are needed.
  if (tables.OneReach()) {
    const bool los_only = tables.nlos_is_zero;
    const Bins bins = los_only ? Bins::kLineOfSightPart : tables.nlos_equals_los ? Bins::kOneTable : Bins::kAll;
    return Pass(evidence, pose, layers, limit, tables, kernels, bins, true);
  }
  // A bin wholly in line of sight or wholly past it (negative information: a beam's bin, or one
  // without a detection): two passes with one reach per wedge, one with each table.
  if (EachBinHasOneTable(evidence)) {
    return Pass(evidence, pose, layers, limit, tables, kernels, Bins::kWhollyInLineOfSight, true) +
           Pass(evidence, pose, layers, limit, tables, kernels, Bins::kWhollyPastLineOfSight, true);
  }
  return Pass(evidence, pose, layers, limit, tables, kernels, Bins::kAll, false);
}

bool FreeArea::EachBinHasOneTable(const PolarEvidence& evidence) {
  for (std::size_t k = 0; k < evidence.los_reach_m.size(); ++k) {
    const float los = evidence.los_reach_m[k];
    if (los != 0.0F && los != evidence.free_reach_m[k]) return false;
  }
  return true;
}

std::size_t FreeArea::Pass(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers,
                           float limit, const PolarRasterizer::RangeTables& tables, const kernels::Table& kernels,
                           Bins bins, bool one_reach) {
  BuildWedges(evidence, bins);
  if (wedges_.empty()) return 0;
  Scan scan{};
  scan.res = layers.resolution_m(), scan.inv_res = 1.0 / scan.res;
  scan.sx = pose.x_m, scan.sy = pose.y_m;
  scan.sx_cells = scan.sx * scan.inv_res - 0.5;  // cell gx has its centre at qx = (gx + 0.5)·res - sx
  scan.side = layers.side_cells(), scan.wx0 = layers.origin_x(), scan.wy0 = layers.origin_y();
  scan.col_base = PositiveMod(scan.wx0, scan.side), scan.row_base = PositiveMod(scan.wy0, scan.side);
  scan.crossing_lo = static_cast<double>(scan.wx0) - 1.0;
  scan.crossing_hi = static_cast<double>(scan.wx0 + scan.side) + 1.0;
  scan.one_reach = one_reach;
  std::int64_t rows_begin = 0, rows_end = 0;
  OrientWedges(pose, scan, rows_begin, rows_end);
  if (rows_begin >= rows_end) return 0;  // no wedge reaches a row of the window

  kernels_ = &kernels;
  layers_ = &layers;
  evidence_ = layers.evidential();
  filled_ = 0;
  row_free2_.resize(static_cast<std::size_t>(scan.side) + 16);
  row_los2_.resize(static_cast<std::size_t>(scan.side) + 16);
  args_ = kernels::FreeRow{};
  args_.free2 = row_free2_.data();
  args_.los2 = row_los2_.data();
  // The one-reach kernel reads the first of each (line of sight, past it) pair: shifted by one,
  // the pairs' second.
  args_.table = tables.by_range.data() + (bins == Bins::kWhollyPastLineOfSight ? 1 : 0);
  args_.last_index = tables.last_index;
  args_.inv_step = tables.inv_step;
  args_.resolution = static_cast<float>(scan.res);
  args_.qx_origin = static_cast<float>((static_cast<double>(scan.wx0) + 0.5) * scan.res - scan.sx);
  args_.limit = limit;
  std::size_t next_event = 0;
  if (scan.one_reach) {
    BuildWholeRows(scan, rows_begin, rows_end);
  } else {
    BuildWedgeRows();
  }
  float* layer = layers.static_layer();
  for (std::int64_t gy = rows_begin; gy < rows_end; ++gy) {
    Row row{};
    row.gy = gy;
    row.qy = (static_cast<double>(gy) + 0.5) * scan.res - scan.sy;
    row.qy2 = row.qy * row.qy;
    const auto qyf = static_cast<float>(row.qy);
    args_.qy2 = qyf * qyf;
    row.qy2_low = static_cast<float>(row.qy2 * 0.999999);
    const std::int64_t ring_row = scan.row_base + (gy - scan.wy0);
    row.cells = layer + static_cast<std::size_t>((ring_row >= scan.side ? ring_row - scan.side : ring_row) * scan.side);
    // The layer is larger than the L2 cache and a row's spans are short: the same columns a few
    // rows on are asked for while this row is filled.
    constexpr std::int64_t kAhead = 2;            // rows
    std::int64_t ahead_ring = ring_row + kAhead;  // in [0, 2·side + kAhead): no division per row
    while (ahead_ring >= scan.side) ahead_ring -= scan.side;
    row.ahead = layer + static_cast<std::size_t>(ahead_ring * scan.side);
    row.span0 = row.span1 = -1;  // no span yet
    if (scan.one_reach) {
      FillOneReachRow(row, scan, next_event);
    } else {
      FillTestedRow(row, scan);
    }
    Flush(row, scan, row.span0, row.span1);
  }
  return filled_;
}

// Wedges and runs of whole wedges in azimuth order: the edge wedges of the row (the list), merged
// with the runs of adjacent whole ones (the bits). A run's interval is that of its outer edges.
void FreeArea::FillOneReachRow(Row& row, const Scan& scan, std::size_t& next_event) {
  while (next_event < events_.size() && events_[next_event].gy <= row.gy) ApplyEvent(events_[next_event++]);
  std::size_t b = 0;
  std::uint32_t w = NextWhole(0);
  const auto n = static_cast<std::uint32_t>(wedges_.size());
  while (b < edge_list_.size() || w < n) {
    std::int64_t lo = 0, hi = 0;
    if (b < edge_list_.size() && (w >= n || edge_list_[b] < w)) {
      const Wedge& wedge = wedges_[edge_list_[b++]];
      if (row.qy2_low > wedge.free2) continue;
      Interval(wedge, row.qy, scan, lo, hi);
      if (lo < hi) Take(row, scan, wedge, lo, hi);
      continue;
    }
    const std::uint32_t v = WholeRunEnd(w);  // the run of whole wedges w..v, each sharing an edge with the next
    Wedge outer = wedges_[w];
    outer.last_edge = wedges_[v].last_edge, outer.end_slope = wedges_[v].end_slope;
    outer.end_bounds_lo = wedges_[v].end_bounds_lo;
    Interval(outer, row.qy, scan, lo, hi);
    if (lo < hi) AddSpan(row, scan, lo - scan.wx0, hi - scan.wx0);
    w = NextWhole(v + 1);
  }
}

// The wedges' intervals by the kernel (eight at a time where it can), then those with an edge
// along the rows by the general test; a long interval is bounded by the reach disc, with some
// slack, and the free-cell kernel's per-cell r² test decides.
void FreeArea::FillTestedRow(Row& row, const Scan& scan) {
  const kernels::RowQuery q{row.gy,
                            row.qy,
                            row.qy2,
                            row.qy2_low,
                            scan.sx_cells,
                            scan.inv_res,
                            scan.res,
                            static_cast<double>(scan.wx0),
                            static_cast<double>(scan.wx0 + scan.side)};
  const std::size_t n = kernels_->row_intervals(soa_view_, q, entry_lo_.data(), entry_hi_.data(), entry_wedge_.data());
  for (std::size_t i = 0; i < n; ++i) {
    const Wedge& wedge = wedges_[static_cast<std::size_t>(entry_wedge_[i])];
    const std::int64_t c0 = entry_lo_[i] - scan.wx0, c1 = entry_hi_[i] - scan.wx0;
    kernels_->set_reaches(row_free2_.data(), row_los2_.data(), c0, c1, wedge.free2, wedge.los2);
    AddSpan(row, scan, c0, c1);
  }
  for (const std::uint32_t r : level_wedges_) {
    const Wedge& wedge = wedges_[r];
    if (row.gy < wedge.gy_begin || row.gy >= wedge.gy_end || row.qy2_low > wedge.free2) continue;
    std::int64_t lo = 0, hi = 0;
    Interval(wedge, row.qy, scan, lo, hi);
    kernels::ClipToDisc(wedge.free2, row.qy2, scan.res, scan.inv_res, scan.sx_cells, lo, hi);
    if (lo < hi) Take(row, scan, wedge, lo, hi);
  }
}

// One wedge's interval [lo, hi) of world columns in a row: clipped to its reach (one reach per
// wedge), or its reaches into the row's per-column arrays; then into the spans.
void FreeArea::Take(Row& row, const Scan& scan, const Wedge& wedge, std::int64_t lo, std::int64_t hi) {
  std::int64_t c0 = lo - scan.wx0, c1 = hi - scan.wx0;
  if (!scan.one_reach) {
    kernels_->set_reaches(row_free2_.data(), row_los2_.data(), c0, c1, wedge.free2, wedge.los2);
    AddSpan(row, scan, c0, c1);
    return;
  }
  // Whether window column c is within squared reach 'free2': the kernel's own per-cell test.
  auto within = [&](std::int64_t c) {
    const float qx = static_cast<float>(c) * args_.resolution + args_.qx_origin;
    return qx * qx + args_.qy2 <= wedge.free2;
  };
  const bool first_in = within(c0), last_in = within(c1 - 1);
  if (!(first_in && last_in)) {
    // The cells within reach: around the column nearest the sensor, out to the disc's edge
    // (estimated in double, then settled with the per-cell test).
    const double half = std::sqrt(std::max(0.0, static_cast<double>(wedge.free2) - row.qy2));
    const double foot = -static_cast<double>(args_.qx_origin) * scan.inv_res;  // column where qx = 0
    std::int64_t b = first_in ? c0 : std::min(c1, std::max(c0, FastCeil(foot - half * scan.inv_res)));
    std::int64_t e = last_in ? c1 : std::max(b, std::min(c1, FastFloor(foot + half * scan.inv_res) + 1));
    if (!first_in) {
      while (b > c0 && within(b - 1)) --b;
      while (b < e && !within(b)) ++b;
    }
    if (!last_in) {
      while (e < c1 && within(e)) ++e;
      while (e > b && !within(e - 1)) --e;
    }
    if (b >= e) return;
    c0 = b, c1 = e;
  }
  AddSpan(row, scan, c0, c1);
}

// A span of adjacent wedges' intervals, window columns [c0, c1): one kernel pass over each part
// of it on either side of the ring's wrap.
void FreeArea::Flush(Row& row, const Scan& scan, std::int64_t c0, std::int64_t c1) {
  if (c0 >= c1) return;
  const std::int64_t side = scan.side, col_base = scan.col_base;
  const std::int64_t wrap = side - col_base;  // window columns from here on sit at the ring's start
  args_.row = row.cells;
  if (evidence_) {
    const std::ptrdiff_t at = row.cells - layers_->static_layer();
    args_.hit_row = layers_->hit_layer() + at;
    args_.free_row = layers_->free_layer() + at;
    args_.occupied_row = layers_->occupied_layer() + at;
    args_.discount_row = layers_->discount_layer() + at;
  }
  const std::int64_t parts[2][3] = {{c0, std::min(c1, wrap), col_base}, {std::max(c0, wrap), c1, col_base - side}};
  for (const auto& [b, e, offset] : parts) {
    if (b >= e) continue;
    for (std::int64_t c = b; c < e; c += 16) __builtin_prefetch(row.ahead + c + offset, 1);
    args_.offset = offset;
    filled_ += (scan.one_reach
                    ? (evidence_ ? kernels_->free_cells_clipped_evidence : kernels_->free_cells_clipped)
                    : (evidence_ ? kernels_->free_cells_tested_evidence : kernels_->free_cells_tested))(args_, b, e);
    layers_->NoteChanged(static_cast<std::size_t>(row.cells - layers_->static_layer() + b + offset),
                         static_cast<std::size_t>(e - b));
  }
}

}  // namespace parmg::raster
