// SPDX-License-Identifier: BSD-3-Clause
// Detection along range (parmg/core/polar_detect.hpp): the tests of each cell, then the peaks.
#include "parmg/core/polar_detect.hpp"

#include <algorithm>
#include <numeric>

namespace parmg {
namespace {

// CA-CFAR: the mean of the training cells on both sides, by prefix sums.
void CaCfar(const std::uint8_t* row, std::int32_t bins, std::int32_t first, std::int32_t last,
            const PolarDetectConfig& c, std::vector<PolarPeak>& out) {
  std::vector<std::int64_t> sum(static_cast<std::size_t>(bins) + 1, 0);
  for (std::int32_t i = 0; i < bins; ++i) sum[i + 1] = sum[i] + row[i];
  auto window = [&](std::int32_t b, std::int32_t e, std::int64_t& total, std::int32_t& n) {
    b = std::max(b, 0), e = std::min(e, bins);
    if (b < e) total += sum[e] - sum[b], n += e - b;
  };
  for (std::int32_t i = first; i < last; ++i) {
    std::int64_t total = 0;
    std::int32_t n = 0;
    window(i - c.guard_bins - c.training_bins, i - c.guard_bins, total, n);
    window(i + c.guard_bins + 1, i + c.guard_bins + 1 + c.training_bins, total, n);
    if (n == 0) continue;
    const double noise = static_cast<double>(total) / n;
    if (row[i] > noise + c.threshold) out.push_back({i, static_cast<float>(row[i])});
  }
}

// OS-CFAR: the os_rank quantile of the training cells (the rank floor(os_rank·(n - 1)) from the lowest).
void OsCfar(const std::uint8_t* row, std::int32_t bins, std::int32_t first, std::int32_t last,
            const PolarDetectConfig& c, std::vector<PolarPeak>& out) {
  std::vector<std::uint8_t> cells;
  cells.reserve(2 * static_cast<std::size_t>(c.training_bins));
  auto add = [&](std::int32_t b, std::int32_t e) {
    for (std::int32_t j = std::max(b, 0); j < std::min(e, bins); ++j) cells.push_back(row[j]);
  };
  for (std::int32_t i = first; i < last; ++i) {
    cells.clear();
    add(i - c.guard_bins - c.training_bins, i - c.guard_bins);
    add(i + c.guard_bins + 1, i + c.guard_bins + 1 + c.training_bins);
    if (cells.empty()) continue;
    const auto k = static_cast<std::size_t>(c.os_rank * static_cast<double>(cells.size() - 1));
    std::nth_element(cells.begin(), cells.begin() + static_cast<std::ptrdiff_t>(k), cells.end());
    if (row[i] > cells[k] + c.threshold) out.push_back({i, static_cast<float>(row[i])});
  }
}

// k-strongest: the k bins of most power at least 'threshold' (ties: the nearer bin), in range order.
void KStrongest(const std::uint8_t* row, std::int32_t first, std::int32_t last, const PolarDetectConfig& c,
                std::vector<PolarPeak>& out) {
  std::vector<std::int32_t> idx;
  for (std::int32_t i = first; i < last; ++i) {
    if (row[i] >= c.threshold) idx.push_back(i);
  }
  const auto k = std::min<std::size_t>(idx.size(), static_cast<std::size_t>(std::max(c.k_strongest, 0)));
  std::partial_sort(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(k), idx.end(),
                    [&](std::int32_t a, std::int32_t b) { return row[a] != row[b] ? row[a] > row[b] : a < b; });
  idx.resize(k);
  std::sort(idx.begin(), idx.end());
  for (const std::int32_t i : idx) out.push_back({i, static_cast<float>(row[i])});
}

// power: every bin of at least 'threshold', in range order.
void AtLeast(const std::uint8_t* row, std::int32_t first, std::int32_t last, const PolarDetectConfig& c,
             std::vector<PolarPeak>& out) {
  for (std::int32_t i = first; i < last; ++i) {
    if (row[i] >= c.threshold) out.push_back({i, static_cast<float>(row[i])});
  }
}

// The strongest of each run of adjacent detected bins (ties: the nearest).
void KeepPeaks(std::vector<PolarPeak>& peaks) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < peaks.size(); ++i) {
    if (n > 0 && peaks[i].bin == peaks[i - 1].bin + 1) {
      if (peaks[i].power > peaks[n - 1].power) peaks[n - 1] = peaks[i];
    } else {
      peaks[n++] = peaks[i];
    }
  }
  peaks.resize(n);
}

}  // namespace

void DetectAlongRange(const std::uint8_t* row, std::int32_t bins, std::int32_t first_bin, std::int32_t last_bin,
                      const PolarDetectConfig& config, std::vector<PolarPeak>& out) {
  out.clear();
  const std::int32_t first = std::max(first_bin, 0), last = std::min(last_bin, bins);
  if (first >= last) return;
  // Step 1: each cell's test.
  switch (config.detector) {
    case PolarDetector::kCaCfar:
      CaCfar(row, bins, first, last, config, out);
      break;
    case PolarDetector::kOsCfar:
      OsCfar(row, bins, first, last, config, out);
      break;
    case PolarDetector::kKStrongest:
      KStrongest(row, first, last, config, out);
      break;
    case PolarDetector::kPower:
      AtLeast(row, first, last, config, out);
      return;  // the row itself: every bin stays
  }
  // Step 2: one detection per run of adjacent bins.
  if (config.peaks_only) KeepPeaks(out);
}

}  // namespace parmg
