// SPDX-License-Identifier: BSD-3-Clause
// Detections from one azimuth of a spinning radar's polar power image (docs/spinning-radar.md):
// CA-CFAR, OS-CFAR or the k strongest bins along range, each optionally thinned to the peak of
// every run of adjacent detected bins.
#pragma once

#include <cstdint>
#include <vector>

namespace parmg {

/// kPower is no detection: every bin of at least 'threshold', for a model that takes the power
/// row itself as evidence (plugins/power_row).
enum class PolarDetector { kCaCfar, kOsCfar, kKStrongest, kPower };

/// Power is in the image's own units (a byte per bin; Navtech's bytes are log power, so a
/// threshold in counts is a ratio).
struct PolarDetectConfig {
  PolarDetector detector = PolarDetector::kKStrongest;  ///< docs/spinning-radar.md: chosen on the Oxford sample
  int guard_bins = 4;       ///< CFAR: bins either side of the cell under test left out of the noise estimate
  int training_bins = 20;   ///< CFAR: bins either side, beyond the guard, that estimate the noise
  double threshold = 90.0;  ///< CFAR: counts above the noise estimate; k-strongest, power: the least power kept
  double os_rank = 0.75;    ///< OS-CFAR: the noise is this quantile of the training bins (0 lowest, 1 highest)
  int k_strongest = 12;     ///< k-strongest: bins kept per azimuth
  bool peaks_only = true;   ///< keep only the strongest bin of each run of adjacent detected bins (not kPower)
};

/// One detected range bin and its power.
struct PolarPeak {
  std::int32_t bin = 0;
  float power = 0.0F;
};

/// The detections of 'row' (bins [0, bins)) within bins [first_bin, last_bin), in range order,
/// into 'out' (cleared first). A CFAR window is cut where it leaves the row (the cells that remain
/// on either side estimate the noise); a cell with no training cell is not detected.
void DetectAlongRange(const std::uint8_t* row, std::int32_t bins, std::int32_t first_bin, std::int32_t last_bin,
                      const PolarDetectConfig& config, std::vector<PolarPeak>& out);

}  // namespace parmg
