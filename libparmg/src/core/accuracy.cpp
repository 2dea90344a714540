// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/core/accuracy.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace parmg {
namespace {

// A cell map dilated by 'k' cells (Chebyshev): out[i] = any(in[j]) over the (2k+1)² block; separable.
std::vector<std::uint8_t> Dilate(const std::vector<std::uint8_t>& in, std::int64_t n, int k) {
  std::vector<std::uint8_t> rows(in.size(), 0), out(in.size(), 0);
  for (std::int64_t r = 0; r < n; ++r) {
    for (std::int64_t c = 0; c < n; ++c) {
      if (!in[static_cast<std::size_t>(r * n + c)]) continue;
      for (std::int64_t d = std::max<std::int64_t>(0, c - k); d <= std::min(n - 1, c + k); ++d)
        rows[static_cast<std::size_t>(r * n + d)] = 1;
    }
  }
  for (std::int64_t r = 0; r < n; ++r) {
    for (std::int64_t c = 0; c < n; ++c) {
      if (!rows[static_cast<std::size_t>(r * n + c)]) continue;
      for (std::int64_t d = std::max<std::int64_t>(0, r - k); d <= std::min(n - 1, r + k); ++d)
        out[static_cast<std::size_t>(d * n + c)] = 1;
    }
  }
  return out;
}

double Ratio(std::size_t a, std::size_t b) {
  return b == 0 ? std::numeric_limits<double>::quiet_NaN() : static_cast<double>(a) / static_cast<double>(b);
}

}  // namespace

AccuracyMetrics ScoreAgainstGroundTruth(const std::vector<float>& probability,
                                        const std::vector<std::uint8_t>& occupied, std::int64_t n,
                                        const CellStateThresholds& thresholds, int tolerance) {
  const auto cells = static_cast<std::size_t>(n * n);
  if (n < 0 || probability.size() != cells || occupied.size() != cells)
    throw std::invalid_argument("ScoreAgainstGroundTruth: grid sizes differ");
  auto at = [n](std::int64_t r, std::int64_t c) { return static_cast<std::size_t>(r * n + c); };
  std::vector<std::uint8_t> gt(cells), surface(cells, 0), map_occ(cells), known(cells);
  for (std::size_t i = 0; i < cells; ++i) {
    gt[i] = occupied[i] != 0 ? 1 : 0;
    map_occ[i] = probability[i] > thresholds.occupied_above ? 1 : 0;
    known[i] = probability[i] != 0.5F ? 1 : 0;
  }
  for (std::int64_t r = 0; r < n; ++r) {
    for (std::int64_t c = 0; c < n; ++c) {
      if (!gt[at(r, c)]) continue;
      const bool free_next = (r > 0 && !gt[at(r - 1, c)]) || (r + 1 < n && !gt[at(r + 1, c)]) ||
                             (c > 0 && !gt[at(r, c - 1)]) || (c + 1 < n && !gt[at(r, c + 1)]);
      surface[at(r, c)] = free_next ? 1 : 0;
    }
  }
  const std::vector<std::uint8_t> gt_near = Dilate(gt, n, tolerance);
  const std::vector<std::uint8_t> occ_near = Dilate(map_occ, n, tolerance);
  const std::vector<std::uint8_t> known_near = Dilate(known, n, tolerance);

  AccuracyMetrics m;
  std::size_t occ_hits = 0, surface_hits = 0, free_hits = 0;
  std::vector<std::pair<float, std::uint8_t>> scored;
  for (std::size_t i = 0; i < cells; ++i) {
    const float p = probability[i];
    if (map_occ[i]) {
      ++m.map_occupied;
      occ_hits += gt_near[i];
    }
    if (p < thresholds.empty_below) {
      ++m.map_empty;
      free_hits += gt[i] ? 0 : 1;
    }
    if (surface[i] && known_near[i]) {
      ++m.surface_observed;
      surface_hits += occ_near[i];
    }
    if (known[i] && (!gt[i] || surface[i])) scored.emplace_back(p, gt[i]);
  }
  m.occupied_precision = Ratio(occ_hits, m.map_occupied);
  m.occupied_recall = Ratio(surface_hits, m.surface_observed);
  m.free_precision = Ratio(free_hits, m.map_empty);
  m.scored_cells = scored.size();

  // Mann-Whitney U with mid-ranks for ties.
  std::sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  double rank_sum_pos = 0.0;
  std::size_t positives = 0;
  for (std::size_t i = 0; i < scored.size();) {
    std::size_t j = i;
    std::size_t pos_here = 0;
    while (j < scored.size() && scored[j].first == scored[i].first) pos_here += scored[j++].second;
    const double mid_rank = (static_cast<double>(i) + static_cast<double>(j) + 1.0) / 2.0;  // ranks i+1 .. j
    rank_sum_pos += mid_rank * static_cast<double>(pos_here);
    positives += pos_here;
    i = j;
  }
  const std::size_t negatives = scored.size() - positives;
  if (positives == 0 || negatives == 0) {
    m.roc_auc = std::numeric_limits<double>::quiet_NaN();
  } else {
    const double p = static_cast<double>(positives);
    m.roc_auc = (rank_sum_pos - p * (p + 1.0) / 2.0) / (p * static_cast<double>(negatives));
  }
  return m;
}

}  // namespace parmg
