// SPDX-License-Identifier: BSD-3-Clause
// The free area's wedges: where they are, which rows they reach and which cells of a row they hold.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "../kernels/fast_round.hpp"
#include "free_area.hpp"

namespace parmg {

void PolarRasterizer::RangeTables::Refresh(const PolarEvidence& evidence, const PolarGrid& grid) {
  // Bit for bit (memcmp: a float == loop is several times slower, and runs every scan).
  auto same = [](const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
  };
  if (same(source_los, evidence.free_los_log_odds) && same(source_nlos, evidence.free_nlos_log_odds)) return;
  source_los = evidence.free_los_log_odds;
  source_nlos = evidence.free_nlos_log_odds;
  by_range.resize(2 * static_cast<std::size_t>(grid.range_bins));
  for (std::size_t i = 0; i < grid.range_bins; ++i) {
    by_range[2 * i] = source_los[i];
    by_range[2 * i + 1] = source_nlos[i];
  }
  inv_step = 1.0F / grid.range_step_m;
  last_index = static_cast<std::int32_t>(grid.range_bins - 1);
  nlos_is_zero = std::all_of(source_nlos.begin(), source_nlos.end(), [](float v) { return v == 0.0F; });
  nlos_equals_los = source_nlos == source_los;
}

}  // namespace parmg

namespace parmg::raster {

using kernels::FastCeil;
using kernels::FastFloor;

FreeArea::FreeArea(const PolarGrid& grid) {
  edge_rad_.resize(grid.azimuth_bins + 1);
  edge_cos_.resize(grid.azimuth_bins + 1);
  edge_sin_.resize(grid.azimuth_bins + 1);
  for (std::uint32_t k = 0; k <= grid.azimuth_bins; ++k) {
    edge_rad_[k] = grid.azimuth_min_rad + static_cast<double>(k) * static_cast<double>(grid.azimuth_step_rad);
    edge_cos_[k] = std::cos(edge_rad_[k]);
    edge_sin_[k] = std::sin(edge_rad_[k]);
  }
}

// Where the evidence past line of sight equals the evidence in it (the thesis's penetration 1),
// the line-of-sight reach changes nothing: wedges split only where the free reach changes. A
// LiDAR-style model gives nothing past line of sight: those cells are left alone, not added 0.
// With negative information a bin is either wholly in line of sight or wholly past it, and each
// kind gets a pass of its own.
void FreeArea::BuildWedges(const PolarEvidence& evidence, Bins bins) {
  wedges_.clear();
  const bool one_table = bins == Bins::kOneTable;
  const auto count = static_cast<std::uint32_t>(edge_rad_.size() - 1);
  auto reach_of = [&](std::uint32_t k) {
    const float los = evidence.los_reach_m[k], fr = evidence.free_reach_m[k];
    switch (bins) {
      case Bins::kLineOfSightPart:
        return std::min(los, fr);
      case Bins::kWhollyInLineOfSight:
        return los > 0.0F ? fr : 0.0F;
      case Bins::kWhollyPastLineOfSight:
        return los > 0.0F ? 0.0F : fr;
      default:
        return fr;
    }
  };
  std::uint32_t k = 0;
  while (k < count) {
    const float los = evidence.los_reach_m[k];
    const float fr = evidence.free_reach_m[k];
    const float reach = reach_of(k);
    const bool wholly = bins == Bins::kWhollyInLineOfSight || bins == Bins::kWhollyPastLineOfSight;
    std::uint32_t end = k + 1;
    if (wholly) {
      while (end < count && reach_of(end) == reach) ++end;
    } else {
      while (end < count && (one_table || evidence.los_reach_m[end] == los) && evidence.free_reach_m[end] == fr) ++end;
    }
    if (reach > 0.0F) wedges_.push_back(Wedge{k, end, one_table || wholly ? reach : los, reach});
    k = end;
  }
}

// Each wedge's edges in the world, the rows it can reach (its apex, the ends of its edges and the
// arc's extremes) and how its edges bound a row.
void FreeArea::OrientWedges(const SensorPose2D& pose, const Scan& scan, std::int64_t& rows_begin,
                            std::int64_t& rows_end) {
  edge_dx_.resize(edge_rad_.size());
  edge_dy_.resize(edge_rad_.size());
  edge_cot_.resize(edge_rad_.size());
  // Rotated by the sensor's heading: four products per edge instead of a cos and a sin, and only
  // the wedges' edges (a few per detection, of hundreds of bin edges).
  const double cy = std::cos(pose.yaw_rad), sy = std::sin(pose.yaw_rad);
  auto direction = [&](std::size_t k) {
    edge_dx_[k] = cy * edge_cos_[k] - sy * edge_sin_[k];
    edge_dy_[k] = sy * edge_cos_[k] + cy * edge_sin_[k];
    edge_cot_[k] = edge_dy_[k] != 0.0 ? edge_dx_[k] / edge_dy_[k] : 0.0;  // edge crosses row qy at qx = cot·qy
  };
  for (const Wedge& w : wedges_) direction(w.first_edge), direction(w.last_edge);
  rows_begin = INT64_MAX, rows_end = INT64_MIN;
  for (Wedge& w : wedges_) {
    const double r_free = w.free_m;
    double y_lo = scan.sy, y_hi = scan.sy;
    auto extend = [&](double y) { y_lo = std::min(y_lo, y), y_hi = std::max(y_hi, y); };
    extend(scan.sy + r_free * edge_dy_[w.first_edge]);
    extend(scan.sy + r_free * edge_dy_[w.last_edge]);
    const double b0 = edge_rad_[w.first_edge] + pose.yaw_rad, b1 = edge_rad_[w.last_edge] + pose.yaw_rad;
    for (int q = -4; q <= 4; q += 2) {  // world angles ±π/2 (+2πk): the arc's top and bottom
      const double a = (q + 1) * (M_PI / 2.0);
      if (a > b0 && a < b1) extend(scan.sy + r_free * std::sin(a));
    }
    w.gy_begin = std::max(scan.wy0, FastFloor(y_lo * scan.inv_res));
    w.gy_end = std::min(scan.wy0 + scan.side, FastFloor(y_hi * scan.inv_res) + 1);
    rows_begin = std::min(rows_begin, w.gy_begin);
    rows_end = std::max(rows_end, w.gy_end);
    const double d0y = edge_dy_[w.first_edge], d1y = edge_dy_[w.last_edge];
    w.start_bounds_hi = d0y > 0.0;  // start edge pointing up: qx <= crossing; down: qx >= crossing
    w.end_bounds_lo = d1y > 0.0;    // end edge pointing up: qx > crossing; down: qx < crossing
    w.level_edge = d0y == 0.0 || d1y == 0.0;
    w.start_slope = edge_cot_[w.first_edge] * scan.inv_res;  // crossing, in cells, per metre of qy
    w.end_slope = edge_cot_[w.last_edge] * scan.inv_res;
    w.free2 = w.free_m * w.free_m;
    w.los2 = w.los_m * w.los_m;
  }
}

// The wedges' row constants side by side for the interval kernel; a wedge with an edge along the
// rows takes the general test instead (Interval).
void FreeArea::BuildWedgeRows() {
  const std::size_t blocks = (wedges_.size() + 7) / 8;
  for (auto* v : {&soa_.start_slope, &soa_.end_slope, &soa_.free2}) v->assign(8 * blocks, 0.0);
  for (auto* v : {&soa_.gy_begin, &soa_.gy_end}) v->assign(8 * blocks, 0);
  for (auto* v : {&soa_.valid, &soa_.start_bounds_hi, &soa_.end_bounds_lo}) v->assign(blocks, 0);
  level_wedges_.clear();
  for (std::size_t i = 0; i < wedges_.size(); ++i) {
    const Wedge& w = wedges_[i];
    if (w.level_edge) {
      level_wedges_.push_back(static_cast<std::uint32_t>(i));
      continue;
    }
    const auto bit = static_cast<std::uint8_t>(1U << (i % 8));
    soa_.start_slope[i] = w.start_slope, soa_.end_slope[i] = w.end_slope, soa_.free2[i] = w.free2;
    soa_.gy_begin[i] = w.gy_begin, soa_.gy_end[i] = w.gy_end;
    soa_.valid[i / 8] |= bit;
    if (w.start_bounds_hi) soa_.start_bounds_hi[i / 8] |= bit;
    if (w.end_bounds_lo) soa_.end_bounds_lo[i / 8] |= bit;
  }
  soa_view_ = kernels::WedgeRows{soa_.start_slope.data(),     soa_.end_slope.data(),     soa_.free2.data(),
                                 soa_.gy_begin.data(),        soa_.gy_end.data(),        soa_.valid.data(),
                                 soa_.start_bounds_hi.data(), soa_.end_bounds_lo.data(), blocks};
  entry_lo_.resize(wedges_.size() + 8), entry_hi_.resize(wedges_.size() + 8), entry_wedge_.resize(wedges_.size() + 8);
}

void FreeArea::BuildWholeRows(const Scan& scan, std::int64_t rows_begin, std::int64_t rows_end) {
  scratch_events_.clear();
  edge_list_.clear();
  whole_bits_.assign((wedges_.size() + 63) / 64, 0);
  break_bits_.assign(whole_bits_.size(), 0);
  for (std::uint32_t i = 0; i < wedges_.size(); ++i) {
    if (i + 1 == wedges_.size() || wedges_[i].last_edge != wedges_[i + 1].first_edge) {
      break_bits_[i >> 6] |= std::uint64_t{1} << (i & 63U);
    }
  }
  const double margin = 0.01 * scan.res;
  for (std::uint32_t i = 0; i < wedges_.size(); ++i) {
    const Wedge& w = wedges_[i];
    if (w.gy_begin >= w.gy_end) continue;
    std::int64_t whole_begin = 0, whole_end = 0;
    const double d0y = edge_dy_[w.first_edge], d1y = edge_dy_[w.last_edge];
    const bool up = d0y > 0.0 && d1y > 0.0, down = d0y < 0.0 && d1y < 0.0;
    if (!w.level_edge && (up || down)) {
      // Both edges cross the rows on one side: a row's farthest cell of the wedge lies at an edge
      // crossing, |qy| / |sin| from the sensor, so the wedge is whole up to |qy| = reach · min |sin|
      // (less a margin well above the rounding of the per-cell test); rows through the sensor never are.
      const double q = static_cast<double>(w.free_m) * std::min(std::abs(d0y), std::abs(d1y)) * (1.0 - 1e-5) - margin;
      if (q > margin) {
        const double q_lo = up ? margin : -q, q_hi = up ? q : -margin;  // row centres qy = (gy + 0.5)·res - y
        whole_begin = std::max(w.gy_begin, FastCeil((q_lo + scan.sy) * scan.inv_res - 0.5));
        whole_end = std::min(w.gy_end, FastFloor((q_hi + scan.sy) * scan.inv_res - 0.5) + 1);
      }
    }
    scratch_events_.push_back(RowEvent{w.gy_begin, i, 0});
    if (whole_begin < whole_end) {
      scratch_events_.push_back(RowEvent{whole_begin, i, 1});
      scratch_events_.push_back(RowEvent{whole_end, i, 2});
    }
    scratch_events_.push_back(RowEvent{w.gy_end, i, 3});
  }
  // By row, then kind: a counting sort over the scan's rows (all events lie in [begin, end]).
  const auto key = [&](const RowEvent& e) { return static_cast<std::size_t>(4 * (e.gy - rows_begin) + e.kind); };
  event_counts_.assign(static_cast<std::size_t>(4 * (rows_end - rows_begin + 1)) + 1, 0);
  for (const RowEvent& e : scratch_events_) ++event_counts_[key(e) + 1];
  for (std::size_t k = 1; k < event_counts_.size(); ++k) event_counts_[k] += event_counts_[k - 1];
  events_.resize(scratch_events_.size());
  for (const RowEvent& e : scratch_events_) events_[event_counts_[key(e)]++] = e;
}

std::uint32_t FreeArea::WholeRunEnd(std::uint32_t first) const {
  const auto n = static_cast<std::uint32_t>(wedges_.size());
  for (std::size_t word = first >> 6; word < whole_bits_.size(); ++word) {
    // Bit p: wedge p + 1 is whole (from this word and the next).
    const std::uint64_t next_whole =
        (whole_bits_[word] >> 1) | (word + 1 < whole_bits_.size() ? whole_bits_[word + 1] << 63 : 0);
    std::uint64_t stop = ~next_whole | break_bits_[word];
    if (word == (first >> 6)) stop &= ~std::uint64_t{0} << (first & 63U);
    if (stop != 0)
      return std::min(n - 1, static_cast<std::uint32_t>(word << 6) + static_cast<std::uint32_t>(__builtin_ctzll(stop)));
  }
  return n - 1;
}

void FreeArea::ApplyEvent(const RowEvent& event) {
  const std::uint32_t w = event.wedge;
  const std::uint64_t bit = std::uint64_t{1} << (w & 63U);
  auto at = std::lower_bound(edge_list_.begin(), edge_list_.end(), w);
  switch (event.kind) {
    case 0:  // reaches the row: an edge wedge
      edge_list_.insert(at, w);
      break;
    case 1:  // whole from here on
      edge_list_.erase(at);
      whole_bits_[w >> 6] |= bit;
      break;
    case 2:  // an edge wedge again
      whole_bits_[w >> 6] &= ~bit;
      edge_list_.insert(at, w);
      break;
    default:  // past its last row
      edge_list_.erase(at);
      break;
  }
}

std::uint32_t FreeArea::NextWhole(std::uint32_t from) const {
  const auto n = static_cast<std::uint32_t>(wedges_.size());
  for (std::uint32_t word = from >> 6; from < n && word < whole_bits_.size(); ++word) {
    const std::uint64_t bits = whole_bits_[word] & (~std::uint64_t{0} << (from & 63U));
    if (bits != 0) return std::min(n, (word << 6) + static_cast<std::uint32_t>(__builtin_ctzll(bits)));
    from = (word + 1) << 6;
  }
  return n;
}

}  // namespace parmg::raster
