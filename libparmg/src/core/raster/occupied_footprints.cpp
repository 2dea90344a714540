// SPDX-License-Identifier: BSD-3-Clause
#include "occupied_footprints.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

namespace parmg::raster {

// Each patch's detection in the map plane and the axis-aligned box of its annular sector: the
// corners, plus the outer arc's extreme points where the arc crosses a world axis. A patch whose
// box (with a cell of slack) meets no other's has cells no other patch has: they skip the index
// that merges overlapping ones.
void OccupiedFootprints::BuildBoxes(const PolarEvidence& evidence, const SensorPose2D& pose, double res) {
  const double c = std::cos(pose.yaw_rad);
  const double s = std::sin(pose.yaw_rad);
  const std::size_t n_patches = evidence.patches.size();
  boxes_.resize(n_patches);
  for (std::size_t i = 0; i < n_patches; ++i) {
    const OccupiedPatch& patch = evidence.patches[i];
    Box& b = boxes_[i];
    const double r0 = patch.range0_m, a0 = patch.azimuth0_rad;
    const double r_end = r0 + static_cast<double>(patch.range_step_m) * patch.range_bins;
    const double a_end = a0 + static_cast<double>(patch.azimuth_step_rad) * patch.azimuth_bins;
    const double pu = static_cast<double>(patch.peak_range_m) * std::cos(static_cast<double>(patch.peak_azimuth_rad));
    const double pv = static_cast<double>(patch.peak_range_m) * std::sin(static_cast<double>(patch.peak_azimuth_rad));
    b.peak_x = pose.x_m + c * pu - s * pv;
    b.peak_y = pose.y_m + s * pu + c * pv;
    b.x_lo = b.x_hi = b.peak_x, b.y_lo = b.y_hi = b.peak_y;
    const double e0 = a0 + pose.yaw_rad, e1 = a_end + pose.yaw_rad;  // world azimuths of its edges
    b.d0x = std::cos(e0), b.d0y = std::sin(e0), b.d1x = std::cos(e1), b.d1y = std::sin(e1);
    auto extend_xy = [&](double x, double y) {
      b.x_lo = std::min(b.x_lo, x), b.x_hi = std::max(b.x_hi, x), b.y_lo = std::min(b.y_lo, y),
      b.y_hi = std::max(b.y_hi, y);
    };
    const double r_in = std::max(0.0, r0);
    extend_xy(pose.x_m + r_in * b.d0x, pose.y_m + r_in * b.d0y);
    extend_xy(pose.x_m + r_in * b.d1x, pose.y_m + r_in * b.d1y);
    extend_xy(pose.x_m + r_end * b.d0x, pose.y_m + r_end * b.d0y);
    extend_xy(pose.x_m + r_end * b.d1x, pose.y_m + r_end * b.d1y);
    for (int quadrant = -4; quadrant <= 4; ++quadrant) {
      const double a = quadrant * (M_PI / 2.0) - pose.yaw_rad;  // sensor azimuth of a world axis
      if (a > a0 && a < a_end) {
        extend_xy(pose.x_m + r_end * std::cos(a + pose.yaw_rad), pose.y_m + r_end * std::sin(a + pose.yaw_rad));
      }
    }
    b.isolated = true;
  }
  // Which boxes meet another (with the slack): a sweep in order of x_lo, so each box is tested
  // only against those that start before it ends. For a pair in that order a.x_lo <= b.x_lo <=
  // b.x_hi, so "a.x_lo - slack <= b.x_hi" always holds and the sweep stops at the first b with
  // b.x_lo - slack > a.x_hi: the same pairs as testing all of them, in O(n log n + overlaps)
  // (a power row's 1,400 one-bin patches a sector made the all-pairs test most of its time).
  const double slack = 2.0 * res;
  by_x_.resize(n_patches);
  for (std::size_t i = 0; i < n_patches; ++i) by_x_[i] = static_cast<std::uint32_t>(i);
  std::sort(by_x_.begin(), by_x_.end(), [&](std::uint32_t i, std::uint32_t j) {
    return boxes_[i].x_lo != boxes_[j].x_lo ? boxes_[i].x_lo < boxes_[j].x_lo : i < j;
  });
  for (std::size_t i = 0; i < n_patches; ++i) {
    Box& a = boxes_[by_x_[i]];
    for (std::size_t j = i + 1; j < n_patches; ++j) {
      Box& b = boxes_[by_x_[j]];
      if (b.x_lo - slack > a.x_hi) break;
      if (a.y_lo - slack <= b.y_hi && b.y_lo - slack <= a.y_hi) a.isolated = b.isolated = false;
    }
  }
}

// Per row, only the cells near the annular sector: the outer disc, the inner disc's gap and the
// two edges bound the candidates (with a cell of slack); the kernel's per-cell test decides.
std::size_t OccupiedFootprints::BuildSpans(const OccupiedPatch& patch, const Box& box, const SensorPose2D& pose,
                                           const ScrollingLayers& layers) {
  const double res = layers.resolution_m(), inv_res = 1.0 / res;
  const std::int64_t side = layers.side_cells();
  const double r0 = patch.range0_m;
  const double r_end = r0 + static_cast<double>(patch.range_step_m) * patch.range_bins;
  const double d0x = box.d0x, d0y = box.d0y, d1x = box.d1x, d1y = box.d1y;
  const double cot0 = d0y != 0.0 ? d0x / d0y : 0.0, cot1 = d1y != 0.0 ? d1x / d1y : 0.0;
  const std::int64_t win_x0 = layers.origin_x(), win_x1 = layers.origin_x() + side;
  spans_.clear();
  std::size_t cells = 0;
  const std::int64_t gy_first = std::max(FastFloor(box.y_lo / res), layers.origin_y());
  const std::int64_t gy_last = std::min(FastFloor(box.y_hi / res), layers.origin_y() + side - 1);
  for (std::int64_t gy = gy_first; gy <= gy_last; ++gy) {
    const double qy = (static_cast<double>(gy) + 0.5) * res - pose.y_m;
    const double qy2 = qy * qy;
    if (qy2 > r_end * r_end + 2.0 * res * r_end + res * res) continue;
    const auto row_slot = static_cast<std::uint32_t>(PositiveMod(gy, side) * side);
    const double outer = std::sqrt(std::max(0.0, (r_end + res) * (r_end + res) - qy2));
    double lo = std::max(-outer, box.x_lo - pose.x_m - res), hi = std::min(outer, box.x_hi - pose.x_m + res);
    if (d0y > 0.0) hi = std::min(hi, cot0 * qy + res);
    if (d0y < 0.0) lo = std::max(lo, cot0 * qy - res);
    if (d1y > 0.0) lo = std::max(lo, cot1 * qy - res);
    if (d1y < 0.0) hi = std::min(hi, cot1 * qy + res);
    if (lo > hi) continue;
    // The inner disc's gap (cells nearer than range0 hold nothing).
    const double inner_r = r0 - res;
    const double inner = inner_r > 0.0 && inner_r * inner_r > qy2 ? std::sqrt(inner_r * inner_r - qy2) : -1.0;
    const std::array<std::pair<double, double>, 2> parts = {
        {{lo, inner < 0.0 ? hi : std::min(hi, -inner)}, {inner < 0.0 ? hi + 1.0 : std::max(lo, inner), hi}}};
    for (const auto& [part_lo, part_hi] : parts) {
      if (part_lo > part_hi) continue;
      const auto gx_begin = std::max(win_x0, FastFloor((part_lo + pose.x_m) * inv_res));
      const auto gx_end = std::min(win_x1 - 1, FastFloor((part_hi + pose.x_m) * inv_res));
      if (gx_begin > gx_end) continue;
      const auto n = static_cast<std::int32_t>(gx_end - gx_begin + 1);
      spans_.push_back(kernels::PatchSpan{
          gx_begin, gy, n, static_cast<float>((static_cast<double>(gx_begin) + 0.5) * res - pose.x_m),
          static_cast<float>(qy), row_slot, static_cast<std::int32_t>(PositiveMod(gx_begin, side))});
      cells += static_cast<std::size_t>(n);
    }
  }
  return cells;
}

void OccupiedFootprints::Collect(const PolarEvidence& evidence, const SensorPose2D& pose, const ScrollingLayers& layers,
                                 const kernels::Table& kernels, TouchedCells& touched) {
  touched.Clear();
  const double res = layers.resolution_m();
  const auto side32 = static_cast<std::int32_t>(layers.side_cells());
  BuildBoxes(evidence, pose, res);
  const auto cos_yaw = static_cast<float>(std::cos(pose.yaw_rad)), sin_yaw = static_cast<float>(std::sin(pose.yaw_rad));
  for (std::size_t i = 0; i < evidence.patches.size(); ++i) {
    const OccupiedPatch& patch = evidence.patches[i];
    const Box& box = boxes_[i];
    const auto peak_gx = FastFloor(box.peak_x / res);
    const auto peak_gy = FastFloor(box.peak_y / res);
    auto add = [&](std::uint32_t slot, float value) {
      (box.isolated ? touched.AddUnique(slot) : touched.Find(slot)).Take(value, patch.dynamic);
    };
    kernels::PatchRow row{};
    row.resolution = static_cast<float>(res);
    row.cos_yaw = cos_yaw, row.sin_yaw = sin_yaw;
    row.range0 = patch.range0_m, row.inv_range_step = 1.0F / patch.range_step_m;
    row.range_bins = static_cast<float>(patch.range_bins);
    row.azimuth0 = patch.azimuth0_rad, row.inv_azimuth_step = 1.0F / patch.azimuth_step_rad;
    row.azimuth_bins = static_cast<float>(patch.azimuth_bins), row.azimuth_bins_u = patch.azimuth_bins;
    row.values = evidence.patch_values.data() + patch.values_offset;
    // The detection's own cell is sampled at the detection.
    if (layers.Contains(peak_gx, peak_gy)) {
      const float fi = (patch.peak_range_m - patch.range0_m) * row.inv_range_step;
      const float fj = (patch.peak_azimuth_rad - patch.azimuth0_rad) * row.inv_azimuth_step;
      if (fi >= 0.0F && fj >= 0.0F && fi < row.range_bins && fj < row.azimuth_bins) {
        const float value =
            row.values[static_cast<std::size_t>(fi) * patch.azimuth_bins + static_cast<std::size_t>(fj)];
        if (value != 0.0F) add(static_cast<std::uint32_t>(layers.Slot(peak_gx, peak_gy)), value);
      }
    }
    const std::size_t cells = BuildSpans(patch, box, pose, layers);
    if (hit_cols_.size() < cells + 16) {
      hit_spans_.resize(cells + 16), hit_cols_.resize(cells + 16), hit_values_.resize(cells + 16);
    }
    const std::size_t hits = kernels.sample_spans(row, spans_.data(), spans_.size(), hit_spans_.data(),
                                                  hit_cols_.data(), hit_values_.data());
    for (std::size_t h = 0; h < hits; ++h) {
      const kernels::PatchSpan& span = spans_[static_cast<std::size_t>(hit_spans_[h])];
      if (span.gx_begin + hit_cols_[h] == peak_gx && span.gy == peak_gy) continue;
      const std::int32_t col = span.ring_col + hit_cols_[h];  // a span wraps around the ring at most once
      add(span.row_slot + static_cast<std::uint32_t>(col >= side32 ? col - side32 : col), hit_values_[h]);
    }
  }
}

}  // namespace parmg::raster
