// SPDX-License-Identifier: BSD-3-Clause
// The metrics of ego views from a record per window slot (parmg/core/cell_stats.hpp); the sum over
// a view's row is a kernel (kernels/).
#include "parmg/core/cell_stats.hpp"

#include <cmath>
#include <cstring>
#include <utility>

#include "kernels/kernels.hpp"
#include "parmg/core/rules.hpp"
#include "view_sampling.hpp"

namespace parmg {

std::uint32_t CellStatsRecord(float probability, const CellStateThresholds& thresholds) {
  const float p = probability;
  // ComputeMetrics' entropy of a cell, in double from the float p, then in fixed point.
  const double h = p > 0.0F && p < 1.0F ? BinaryEntropyBits(p) : 0.0;
  // Rounded to nearest (h >= 0, and h·2^29 + 0.5 is exact in double): llround without its call.
  auto record = static_cast<std::uint32_t>(h * static_cast<double>(kernels::kUnknownRecord) + 0.5);
  if (p > thresholds.occupied_above) {
    record |= std::uint32_t{1} << kernels::kRecordOccupiedShift;
  } else if (p < thresholds.empty_below) {
    record |= std::uint32_t{1} << kernels::kRecordEmptyShift;
  }
  return record;
}

double EntropyBound(std::size_t cells) {
  return std::ldexp(1.0, -(kernels::kRecordEntropyBits + 1)) + std::ldexp(static_cast<double>(cells) + 8.0, -53);
}

GridMetrics MetricsFromRecords(std::uint64_t entropy_field_sum, std::uint64_t occupied, std::uint64_t empty,
                               std::size_t cells) {
  GridMetrics m;
  m.cells = cells;
  m.occupied = occupied;
  m.empty = empty;
  m.unknown = cells - occupied - empty;
  if (cells > 0) {
    m.sparsity = static_cast<double>(m.unknown) / static_cast<double>(cells);
    m.entropy =
        std::ldexp(static_cast<double>(entropy_field_sum), -kernels::kRecordEntropyBits) / static_cast<double>(cells);
  }
  return m;
}

GridMetrics RecordMetrics(const std::vector<float>& probability, const CellStateThresholds& thresholds) {
  std::uint64_t entropy = 0, occupied = 0, empty = 0;
  for (const float p : probability) {
    const std::uint32_t r = CellStatsRecord(p, thresholds);
    entropy += r & kernels::kRecordEntropyMask;
    occupied += (r >> kernels::kRecordOccupiedShift) & kernels::kRecordFlagMask;
    empty += r >> kernels::kRecordEmptyShift;
  }
  return MetricsFromRecords(entropy, occupied, empty, probability.size());
}

void ShownCellStats::RefreshRun(const ScrollingLayers& layers, std::size_t slot, std::size_t count) {
  const float* st = layers.static_layer();
  const float* dy = layers.dynamic_layer();
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t s = slot + k;
    const float l = ShownLogOdds(st[s], dy[s]);
    std::uint32_t bits = 0;
    std::memcpy(&bits, &l, sizeof bits);
    // Cells that took the same evidence hold the same value, and a slot noted changed may have kept
    // its own: a record is computed once per value while it stays in the memo (direct-mapped by the
    // value's bits, -0 and NaN included).
    MemoEntry& m = memo_[(bits * 0x9E3779B1U) >> (32 - kMemoBits)];
    if (m.bits != bits || !m.valid) {
      m.bits = bits;
      m.valid = true;
      m.record = CellStatsRecord(Logistic(l), thresholds_);
    }
    records_[s] = m.record;
  }
}

void ShownCellStats::Update(ScrollingLayers& layers) {
  const auto cells = static_cast<std::size_t>(layers.side_cells() * layers.side_cells());
  const bool all = records_.size() != cells || layers.all_changed();
  if (records_.size() != cells) {
    side_ = layers.side_cells();
    records_.assign(cells, kernels::kUnknownRecord);
  }
  std::size_t read = 0;
  if (all) {
    for (std::int64_t row = 0; row < side_; ++row)
      RefreshRun(layers, static_cast<std::size_t>(row * side_), static_cast<std::size_t>(side_));
    read = cells;
  } else {
    for (const ScrollingLayers::ChangedRun& run : layers.changed_runs()) {
      RefreshRun(layers, run.slot, run.count);
      read += run.count;
    }
  }
  layers.EnableChangeLog();
  layers.ClearChangeLog();
  last_update_slots_ = read;
}

GridMetrics ShownCellStats::EgoViewMetrics(const ScrollingLayers& layers, double reference_x_m, double reference_y_m,
                                           double yaw_rad, std::int64_t size_cells) const {
  const detail::ViewSampling v =
      detail::SampleEgoView(layers, reference_x_m, reference_y_m, yaw_rad, size_cells, row_fx_, row_fy_);
  const kernels::ViewGeometry& g = v.g;
  const kernels::Table& k = kernels::Active();
  kernels::RecordSums sums;
  std::uint64_t outside = 0;  // cells outside the window: unknown
  const std::uint32_t* records = records_.data();
  const std::int64_t side = g.side;
  for (std::int64_t row = 0; row < size_cells; ++row) {
    const std::int64_t fx0 = row_fx_[static_cast<std::size_t>(row)], fy0 = row_fy_[static_cast<std::size_t>(row)];
    // The row in runs between the columns where a cell's window column or row crosses the
    // window's edges or the ring's wrap: both are linear in the output column, so each crossing
    // is one column, found exactly in integers (the kernels' own arithmetic shift is a floor).
    std::int64_t cuts[6];
    std::size_t n_cuts = 0;
    auto cut_at = [&](std::int64_t f, std::int64_t step, std::int64_t t) {
      // The first column where (f + col·step) >> 16 >= t starts (step > 0) or stops holding.
      const std::int64_t target = t * 65536 - f;  // f + col·step >= target + f
      std::int64_t c = 0;
      if (step > 0) {
        c = target <= 0 ? 0 : (target + step - 1) / step;
      } else if (step < 0) {
        c = target > 0 ? 0 : -target / -step + 1;
      } else {
        return;
      }
      if (c > 0 && c < size_cells) cuts[n_cuts++] = c;
    };
    cut_at(fx0, g.step_x, 0);
    cut_at(fx0, g.step_x, side - g.col_base);
    cut_at(fx0, g.step_x, side);
    cut_at(fy0, g.step_y, 0);
    cut_at(fy0, g.step_y, side - g.row_base);
    cut_at(fy0, g.step_y, side);
    for (std::size_t i = 1; i < n_cuts; ++i) {  // at most six: by insertion
      for (std::size_t j = i; j > 0 && cuts[j - 1] > cuts[j]; --j) std::swap(cuts[j - 1], cuts[j]);
    }
    std::int64_t begin = 0;
    for (std::size_t i = 0; i <= n_cuts; ++i) {
      const std::int64_t end = i < n_cuts ? cuts[i] : size_cells;
      if (end <= begin) continue;
      const auto fx = static_cast<std::int32_t>(fx0 + begin * g.step_x);
      const auto fy = static_cast<std::int32_t>(fy0 + begin * g.step_y);
      const std::int32_t gx = fx >> 16, gy = fy >> 16;
      const std::int64_t n = end - begin;
      if (gx < 0 || gy < 0 || gx >= side || gy >= side) {
        outside += static_cast<std::uint64_t>(n);
      } else {
        // Ring slot = wrapped(row_base + gy)·side + wrapped(col_base + gx) = gy·side + gx + offset.
        const std::int64_t wrap_x = g.col_base + gx >= side ? side : 0, wrap_y = g.row_base + gy >= side ? side : 0;
        const kernels::StatsRun run{
            g.side, static_cast<std::int32_t>((g.row_base - wrap_y) * side + g.col_base - wrap_x), g.step_x, g.step_y};
        const std::int64_t done = k.view_stats(records, run, fx, fy, n, sums);
        if (done < n) {
          kernels::kScalar.view_stats(records, run, fx + static_cast<std::int32_t>(done) * g.step_x,
                                      fy + static_cast<std::int32_t>(done) * g.step_y, n - done, sums);
        }
      }
      begin = end;
    }
  }
  sums.entropy += outside * kernels::kUnknownRecord;
  return MetricsFromRecords(sums.entropy, sums.occupied, sums.empty, static_cast<std::size_t>(size_cells * size_cells));
}

}  // namespace parmg
