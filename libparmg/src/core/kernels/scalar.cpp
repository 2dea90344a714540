// SPDX-License-Identifier: BSD-3-Clause
// The scalar kernels: the reference every vector twin matches bit for bit, and the only ones in a
// build without SIMD (-DPARMG_SIMD=OFF, any CPU).
#include <algorithm>
#include <cmath>

#include "fast_atan.hpp"
#include "fast_round.hpp"
#include "kernels.hpp"
#include "parmg/core/rules.hpp"
#include "wedge_interval.hpp"

namespace parmg::kernels {
namespace {

// Per cell: r² from the cell centre, inside the free reach or left alone, the table value of its
// range bin (line of sight or past it), UpdateLogOdds (or, evidential, AddFreeEvidence and
// EvidentialLogOdds).
template <bool kTest, bool kEvidence>
std::size_t FreeCells(const FreeRow& a, std::int64_t c0, std::int64_t c1) {
  std::size_t filled = 0;
  for (std::int64_t c = c0; c < c1; ++c) {
    const float qx = static_cast<float>(c) * a.resolution + a.qx_origin;
    const float r2 = qx * qx + a.qy2;
    if (kTest && !(r2 <= a.free2[c])) continue;
    const std::int32_t idx = std::min(static_cast<std::int32_t>(std::sqrt(r2) * a.inv_step), a.last_index);
    const float v = a.table[2 * idx + (kTest && r2 > a.los2[c] ? 1 : 0)];
    float& cell = a.row[c + a.offset];
    if (kEvidence) {
      // Never hit: the cell's free evidence is its value. Else the free layer's, discounted.
      const std::int64_t i = c + a.offset;
      if (a.hit_row[i] == 0) {
        cell = AddFreeEvidence(cell, v, a.limit);
      } else {
        const float f = AddFreeEvidence(a.free_row[i], v, a.limit);
        a.free_row[i] = f;
        cell = EvidentialLogOdds(a.occupied_row[i], a.discount_row[i], f, a.limit);
      }
    } else {
      cell = UpdateLogOdds(cell, v, a.limit);
    }
    ++filled;
  }
  return filled;
}

void SetReaches(float* free2, float* los2, std::int64_t c0, std::int64_t c1, float free2_value, float los2_value) {
  std::fill(free2 + c0, free2 + c1, free2_value);
  std::fill(los2 + c0, los2 + c1, los2_value);
}

// The cell ↔ bin rule: a cell belongs to the patch bin that holds its centre, in the patch's
// polar raster (range bins, then azimuth bins; the bin's lower edges inclusive).
std::size_t SampleSpans(const PatchRow& p, const PatchSpan* spans, std::size_t count, std::int32_t* hit_span,
                        std::int32_t* hit_col, float* hit_value) {
  std::size_t hits = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const PatchSpan& span = spans[k];
    for (std::int32_t i = 0; i < span.n; ++i) {
      const float qx = span.qx0 + static_cast<float>(i) * p.resolution;
      const float u = p.cos_yaw * qx + p.sin_yaw * span.qy;
      const float v = -p.sin_yaw * qx + p.cos_yaw * span.qy;
      const float r = std::sqrt(u * u + v * v);
      const float a = detail::FastAtan2(v, u);
      const float fi = (r - p.range0) * p.inv_range_step;
      const float fj = (a - p.azimuth0) * p.inv_azimuth_step;
      if (!(fi >= 0.0F && fj >= 0.0F && fi < p.range_bins && fj < p.azimuth_bins)) continue;
      const float value = p.values[static_cast<std::size_t>(fi) * p.azimuth_bins_u + static_cast<std::size_t>(fj)];
      if (value == 0.0F) continue;
      hit_span[hits] = static_cast<std::int32_t>(k);
      hit_col[hits] = i;
      hit_value[hits++] = value;
    }
  }
  return hits;
}

inline bool Inside(std::int32_t gx, std::int32_t gy, std::int32_t side) {
  return static_cast<std::uint32_t>(gx) < static_cast<std::uint32_t>(side) &&
         static_cast<std::uint32_t>(gy) < static_cast<std::uint32_t>(side);
}

inline std::size_t SlotOf(std::int32_t gx, std::int32_t gy, const ViewGeometry& g) {
  std::int32_t cx = g.col_base + gx;
  cx -= cx >= g.side ? g.side : 0;
  std::int32_t cy = g.row_base + gy;
  cy -= cy >= g.side ? g.side : 0;
  return static_cast<std::size_t>(cy) * static_cast<std::size_t>(g.side) + static_cast<std::size_t>(cx);
}

std::int64_t ViewRow(const float* layer, const ViewGeometry& g, std::int32_t fx, std::int32_t fy, std::int64_t size,
                     float* dst) {
  for (std::int64_t col = 0; col < size; ++col, fx += g.step_x, fy += g.step_y) {
    const std::int32_t gx = fx >> 16, gy = fy >> 16;
    dst[col] = Inside(gx, gy, g.side) ? Logistic(layer[SlotOf(gx, gy, g)]) : 0.5F;
  }
  return size;
}

std::int64_t ViewStats(const std::uint32_t* records, const StatsRun& run, std::int32_t fx, std::int32_t fy,
                       std::int64_t size, RecordSums& sums) {
  std::uint64_t entropy = 0, occupied = 0, empty = 0;
  for (std::int64_t col = 0; col < size; ++col, fx += run.step_x, fy += run.step_y) {
    const std::uint32_t r = records[(fy >> 16) * run.side + (fx >> 16) + run.offset];
    entropy += r & kRecordEntropyMask;
    occupied += (r >> kRecordOccupiedShift) & kRecordFlagMask;
    empty += r >> kRecordEmptyShift;
  }
  sums.entropy += entropy, sums.occupied += occupied, sums.empty += empty;
  return size;
}

}  // namespace

// Per wedge of the row: its edges' crossings clamped to a cell outside the window, each edge's
// bound (at or after the start crossing when the start edge points down, up to and including it
// when up; after the end crossing when the end edge points up, before it when down), the disc.
std::size_t RowIntervalsScalar(const WedgeRows& w, const RowQuery& q, std::int64_t* lo_out, std::int64_t* hi_out,
                               std::int64_t* wedge_out) {
  const double crossing_lo = q.win_lo - 1.0, crossing_hi = q.win_hi + 1.0;
  const auto win_lo = static_cast<std::int64_t>(q.win_lo), win_hi = static_cast<std::int64_t>(q.win_hi);
  std::size_t n = 0;
  for (std::size_t i = 0; i < 8 * w.blocks; ++i) {
    const auto bit = static_cast<std::uint8_t>(1U << (i % 8));
    if ((w.valid[i / 8] & bit) == 0 || q.gy < w.gy_begin[i] || q.gy >= w.gy_end[i] || !(q.qy2_low <= w.free2[i])) {
      continue;
    }
    std::int64_t lo = 0, hi = 0;
    WedgeInterval(Crossing(w.start_slope[i], q.qy, q.sx_cells, crossing_lo, crossing_hi),
                  Crossing(w.end_slope[i], q.qy, q.sx_cells, crossing_lo, crossing_hi),
                  (w.start_bounds_hi[i / 8] & bit) != 0, (w.end_bounds_lo[i / 8] & bit) != 0, win_lo, win_hi, lo, hi);
    ClipToDisc(w.free2[i], q.qy2, q.res, q.inv_res, q.sx_cells, lo, hi);
    if (lo >= hi) continue;
    lo_out[n] = lo, hi_out[n] = hi;
    wedge_out[n++] = static_cast<std::int64_t>(i);
  }
  return n;
}

std::size_t OverlayScalar(const std::uint32_t* slots, std::size_t begin, std::size_t count, const float* dynamic_layer,
                          const float* static_layer, const ViewGeometry& g, const OverlayGeometry& o,
                          const std::int32_t* row_fx, const std::int32_t* row_fy, float* out) {
  const std::int64_t size_cells = o.size_cells;
  const double c = o.cos_yaw, s = o.sin_yaw;
  for (std::size_t i = begin; i < count; ++i) {
    const std::uint32_t slot = slots[i];
    if (i + 16 < count) {  // scattered over both layers: ask for them well ahead
      __builtin_prefetch(dynamic_layer + slots[i + 16]);
      __builtin_prefetch(static_layer + slots[i + 16]);
    }
    const float d = dynamic_layer[slot];
    if (!DynamicShows(static_layer[slot], d)) continue;
    const std::uint32_t ring_y = slot / static_cast<std::uint32_t>(g.side);
    auto gx = static_cast<std::int32_t>(slot - ring_y * static_cast<std::uint32_t>(g.side)) - g.col_base;
    auto gy = static_cast<std::int32_t>(ring_y) - g.row_base;
    gx += gx < 0 ? g.side : 0;
    gy += gy < 0 ? g.side : 0;
    const double dxw = static_cast<double>(gx) + 0.5 - o.rx, dyw = static_cast<double>(gy) + 0.5 - o.ry;
    const double row_c = o.centre - (c * dxw + s * dyw);  // output cell of the world cell's centre
    const double col_c = o.centre - (-s * dxw + c * dyw);
    // Output cells sample points on a unit lattice; those inside the world cell lie within
    // √2/2 of its centre (a unit square turned any way fits in that disc), give or take the
    // fixed-point steps' drift along a row (< 2^-17 cells per step per axis: < 0.125 cells over
    // kMaxEgoViewCells): 0.85 covers both and still spans at most 2 x 2 cells.
    constexpr double kReach = 0.85;
    constexpr std::int64_t kOffset = 1 << 20;  // makes truncation a floor for the clamped range
    auto ceil_of = [](double x) { return kOffset - static_cast<std::int64_t>(kOffset - x); };
    auto floor_of = [](double x) { return static_cast<std::int64_t>(x + kOffset) - kOffset; };
    const std::int64_t r0 = std::max<std::int64_t>(0, ceil_of(row_c - kReach));
    const std::int64_t r1 = std::min<std::int64_t>(size_cells - 1, floor_of(row_c + kReach));
    const std::int64_t c0 = std::max<std::int64_t>(0, ceil_of(col_c - kReach));
    const std::int64_t c1 = std::min<std::int64_t>(size_cells - 1, floor_of(col_c + kReach));
    const float shown = Logistic(d);
    for (std::int64_t row = r0; row <= r1; ++row) {
      float* out_row = out + row * size_cells;
      std::int32_t fx = row_fx[static_cast<std::size_t>(row)] + static_cast<std::int32_t>(c0) * g.step_x;
      std::int32_t fy = row_fy[static_cast<std::size_t>(row)] + static_cast<std::int32_t>(c0) * g.step_y;
      for (std::int64_t col = c0; col <= c1; ++col, fx += g.step_x, fy += g.step_y) {
        // Written either way (its own value or the mark): hits are unpredictable, a branch costs more.
        const bool hit = (fx >> 16) == gx && (fy >> 16) == gy;
        out_row[col] = hit ? shown : out_row[col];
      }
    }
  }
  return count;
}

const Table kScalar = {"scalar",
                       FreeCells<false, false>,
                       FreeCells<true, false>,
                       FreeCells<false, true>,
                       FreeCells<true, true>,
                       SetReaches,
                       RowIntervalsScalar,
                       SampleSpans,
                       ViewRow,
                       OverlayScalar,
                       ViewStats};

}  // namespace parmg::kernels
