// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "parmg/core/radar_scan.hpp"

namespace parmg {

/// Per-detection quality filters and range gate (RADAR_ISM.md section 1).
/// The allowed-value lists default to the nuScenes devkit's `RadarPointCloud` defaults.
struct RadarFilterConfig {
  bool quality_filters_enabled = true;                 ///< false disables the three lists below.
  std::vector<int> invalid_states = {0};               ///< Kept values of `invalid_state`.
  std::vector<int> dyn_props = {0, 1, 2, 3, 4, 5, 6};  ///< Kept values of `dyn_prop`.
  std::vector<int> ambig_states = {3};                 ///< Kept values of `ambig_state`.
  int max_pdh0 = 7;                                    ///< Keep `pdh0 <= max_pdh0`; 7 (100 % false alarm) keeps all.
  double max_range_m = 50.0;                           ///< Range gate on hypot(x, y); the thesis maps out to 50 m.
};

/// Why a detection was dropped; the first failing test wins, in this order.
enum class RadarRejectReason : unsigned char {
  kKept = 0,
  kNonFinite,
  kInvalidState,
  kDynProp,
  kAmbigState,
  kPdh0,
  kRange,
};

/// Counts of a filter pass, by reason.
struct RadarFilterStats {
  std::size_t input = 0;
  std::size_t kept = 0;
  std::size_t non_finite = 0;
  std::size_t invalid_state = 0;
  std::size_t dyn_prop = 0;
  std::size_t ambig_state = 0;
  std::size_t pdh0 = 0;
  std::size_t out_of_range = 0;
};

/// A compiled filter: value lists become 256-entry lookup tables, so a test is one load.
class RadarFilter {
 public:
  /// Throws std::invalid_argument naming the key if a list holds a value outside [-128, 127]
  /// or the range gate is not a positive finite number.
  explicit RadarFilter(const RadarFilterConfig& config);

  /// Classifies one detection; kKept if it passes every enabled test.
  [[nodiscard]] RadarRejectReason Classify(const RadarDetection& detection) const;

  /// Classifies one detection against the quality and finiteness tests only, not the range gate.
  [[nodiscard]] RadarRejectReason ClassifyQuality(const RadarDetection& detection) const;

  /// Copies the kept detections of 'in' to 'out' (cleared first) and returns the counts.
  RadarFilterStats Apply(const std::vector<RadarDetection>& in, std::vector<RadarDetection>& out) const;

  [[nodiscard]] const RadarFilterConfig& config() const { return config_; }

 private:
  using Table = std::array<bool, 256>;
  static bool Allowed(const Table& table, std::int8_t value) { return table[static_cast<unsigned char>(value)]; }

  RadarFilterConfig config_;
  Table invalid_state_ok_{};
  Table dyn_prop_ok_{};
  Table ambig_state_ok_{};
  double max_range_sq_m2_ = 0.0;
};

}  // namespace parmg
