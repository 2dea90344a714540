// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/core/accuracy.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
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

// A cell's sort key: its probability's bits made monotone (non-negative floats order as their
// bits; negative ones reversed below them), shifted up, with the label in bit 0.
std::uint64_t ScoredKey(float p, bool surface) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &p, sizeof bits);
  bits = (bits & 0x80000000U) != 0 ? ~bits : bits | 0x80000000U;
  return (std::uint64_t{bits} << 1) | (surface ? 1U : 0U);
}

// Sorts the keys (33 bits) by three passes of an LSD radix sort: the cells of a view, in linear time.
void SortKeys(std::vector<std::uint64_t>& keys, std::vector<std::uint64_t>& scratch) {
  constexpr int kBits = 11;
  constexpr std::size_t kBuckets = std::size_t{1} << kBits;
  scratch.resize(keys.size());
  std::vector<std::size_t> count(kBuckets);
  for (int pass = 0; pass < 3; ++pass) {
    const int shift = pass * kBits;
    std::fill(count.begin(), count.end(), 0);
    for (const std::uint64_t k : keys) ++count[(k >> shift) & (kBuckets - 1)];
    std::size_t sum = 0;
    for (std::size_t& c : count) {
      const std::size_t n = c;
      c = sum;
      sum += n;
    }
    for (const std::uint64_t k : keys) scratch[count[(k >> shift) & (kBuckets - 1)]++] = k;
    keys.swap(scratch);
  }
}

// Mann-Whitney U with mid-ranks for ties: P(p_pos > p_neg) + P(tie) / 2. NaN without both classes.
// The keys in ascending order of p (ties together); the rank sums in that order.
double RocAuc(std::vector<std::uint64_t>& keys) {
  std::vector<std::uint64_t> scratch;
  SortKeys(keys, scratch);
  double rank_sum_pos = 0.0;
  std::size_t positives = 0;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    std::size_t pos_here = 0;
    while (j < keys.size() && (keys[j] >> 1) == (keys[i] >> 1)) pos_here += keys[j++] & 1U;
    const double mid_rank = (static_cast<double>(i) + static_cast<double>(j) + 1.0) / 2.0;  // ranks i+1 .. j
    rank_sum_pos += mid_rank * static_cast<double>(pos_here);
    positives += pos_here;
    i = j;
  }
  const std::size_t negatives = keys.size() - positives;
  if (positives == 0 || negatives == 0) return std::numeric_limits<double>::quiet_NaN();
  const double p = static_cast<double>(positives);
  return (rank_sum_pos - p * (p + 1.0) / 2.0) / (p * static_cast<double>(negatives));
}

}  // namespace

AccuracyMetrics ScoreAgainstVisibleTruth(const std::vector<float>& probability, const std::vector<std::uint8_t>& labels,
                                         std::int64_t n, const CellStateThresholds& thresholds, int tolerance) {
  if (n < 0 || probability.size() != static_cast<std::size_t>(n * n) || labels.size() != probability.size())
    throw std::invalid_argument("ScoreAgainstVisibleTruth: grid sizes differ");
  const std::size_t cells = probability.size();
  std::vector<std::uint8_t> surface(cells), map_occ(cells);
  for (std::size_t i = 0; i < cells; ++i) {
    surface[i] = labels[i] == kVisibleSurface ? 1 : 0;
    map_occ[i] = probability[i] > thresholds.occupied_above ? 1 : 0;
  }
  const std::vector<std::uint8_t> surface_near = Dilate(surface, n, tolerance);
  const std::vector<std::uint8_t> occ_near = Dilate(map_occ, n, tolerance);

  AccuracyMetrics m;
  std::size_t occ_hits = 0, surface_hits = 0, free_hits = 0, occ_and_surface = 0, occ_on_free = 0;
  std::vector<std::uint64_t> scored;
  for (std::size_t i = 0; i < cells; ++i) {
    const std::uint8_t label = labels[i];
    if (label == kHidden) m.hidden_empty += probability[i] < thresholds.empty_below ? 1 : 0;
    if (label != kVisibleFree && label != kVisibleSurface) continue;
    const float p = probability[i];
    const bool occ = map_occ[i] != 0;
    const bool empty = p < thresholds.empty_below;
    const bool is_surface = label == kVisibleSurface;
    scored.push_back(ScoredKey(p, is_surface));
    m.map_known += (occ || empty) ? 1 : 0;
    if (occ) {
      ++m.map_occupied;
      occ_hits += surface_near[i];
      occ_and_surface += is_surface ? 1 : 0;
      occ_on_free += is_surface ? 0 : 1;
    }
    if (empty) {
      ++m.map_empty;
      free_hits += is_surface ? 0 : 1;
      m.surface_empty += is_surface ? 1 : 0;
    }
    if (is_surface) {
      ++m.visible_surface;
      surface_hits += occ_near[i];
    } else {
      ++m.visible_free;
    }
  }
  m.occupied_precision = Ratio(occ_hits, m.map_occupied);
  m.occupied_recall = Ratio(surface_hits, m.visible_surface);
  // F1: undefined only without surfaces; a map with no occupied cell has no hits, so 0.
  m.occupied_f1 = std::isnan(m.occupied_recall) ? std::numeric_limits<double>::quiet_NaN()
                  : std::isnan(m.occupied_precision) || m.occupied_precision + m.occupied_recall == 0.0
                      ? 0.0
                      : 2.0 * m.occupied_precision * m.occupied_recall / (m.occupied_precision + m.occupied_recall);
  m.free_precision = Ratio(free_hits, m.map_empty);
  m.free_recall = Ratio(free_hits, m.visible_free);
  m.leaked_free = Ratio(m.hidden_empty, m.hidden_empty + m.map_empty);
  m.coverage = Ratio(m.map_known, m.visible_surface + m.visible_free);
  // IoU over V without tolerance: |A ∩ B| / |A ∪ B|; for free, A ∪ B = map-empty ∪ visible free.
  m.iou_occupied = Ratio(occ_and_surface, occ_and_surface + occ_on_free + (m.visible_surface - occ_and_surface));
  m.iou_free = Ratio(free_hits, m.map_empty + m.visible_free - free_hits);
  m.miou = (m.iou_occupied + m.iou_free) / 2.0;
  m.roc_auc = RocAuc(scored);
  return m;
}

}  // namespace parmg
