// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdint>
#include <vector>

#include "parmg/core/ego_view.hpp"
#include "parmg/core/metrics.hpp"
#include "parmg/core/scrolling_layers.hpp"

namespace parmg {

/// What one cell of probability 'p' adds to a grid's metrics (ComputeMetrics), as one 32-bit
/// integer: its binary entropy in units of 2^-29 bit (rounded to nearest; 0 for p exactly 0 or 1)
/// in bits [0, 30), bit 30 set if occupied, bit 31 if empty. Sums of records are exact in any order
/// (and so alike for every kernel); the mean entropy they give is within EntropyBound of ComputeMetrics'.
std::uint32_t CellStatsRecord(float probability, const CellStateThresholds& thresholds = {});

/// A bound on |RecordMetrics(g).entropy - ComputeMetrics(g).entropy| for a grid of 'cells' cells:
/// the records' rounding (2^-30 bit a cell) plus ComputeMetrics' own (a double sum of 'cells' terms,
/// each with a few roundings: (cells + 8)·2^-53 of a mean of at most 1 bit).
double EntropyBound(std::size_t cells);

/// The metrics of 'cells' cells from the sums of their records' fields.
GridMetrics MetricsFromRecords(std::uint64_t entropy_field_sum, std::uint64_t occupied, std::uint64_t empty,
                               std::size_t cells);

/// ComputeMetrics by the records: the same counts, the entropy within EntropyBound.
GridMetrics RecordMetrics(const std::vector<float>& probability, const CellStateThresholds& thresholds = {});

/// The metrics of an ego view without drawing it (docs/architecture.md, "Metrics of every scan"):
/// a record (CellStatsRecord) per window slot of the probability the slot shows
/// (Logistic(ShownLogOdds(static, dynamic)), as RenderEgoView draws it), kept up to date through
/// the layers' change log, summed over the slots an ego view samples, sampled exactly as
/// RenderEgoView samples them. EgoViewMetrics equals RecordMetrics of the rendered view.
class ShownCellStats {
 public:
  explicit ShownCellStats(const CellStateThresholds& thresholds = {}) : thresholds_(thresholds) {}

  /// Brings the records up to date with the layers and clears their change log (which this turns
  /// on). The first call, and one after Clear or for another window size, reads every slot.
  void Update(ScrollingLayers& layers);

  /// The metrics of RenderEgoView(layers, reference_x_m, reference_y_m, yaw_rad, size_cells), from
  /// the records as of the last Update (which must have seen the layers' last change).
  [[nodiscard]] GridMetrics EgoViewMetrics(const ScrollingLayers& layers, double reference_x_m, double reference_y_m,
                                           double yaw_rad, std::int64_t size_cells) const;

  /// Slots re-read by the last Update, for tests and benchmarks.
  [[nodiscard]] std::size_t last_update_slots() const { return last_update_slots_; }

 private:
  // Re-reads the slots [slot, slot + count) of one ring row.
  void RefreshRun(const ScrollingLayers& layers, std::size_t slot, std::size_t count);

  static constexpr int kMemoBits = 16;
  struct MemoEntry {
    std::uint32_t record = 0;
    std::uint32_t bits = 0;
    bool valid = false;
  };

  CellStateThresholds thresholds_;
  std::vector<std::uint32_t, LayerAllocator<std::uint32_t>> records_;
  std::int64_t side_ = 0;
  std::size_t last_update_slots_ = 0;
  std::vector<MemoEntry> memo_ = std::vector<MemoEntry>(std::size_t{1} << kMemoBits);
  mutable std::vector<std::int32_t> row_fx_, row_fy_;
};

}  // namespace parmg
