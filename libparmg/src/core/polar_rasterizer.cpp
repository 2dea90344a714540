// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/core/polar_rasterizer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include <immintrin.h>
#include <limits>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "avx512_diagnostics.hpp"
#include "fast_atan.hpp"
#include "parmg/core/log_odds.hpp"
#include "parmg/core/simd.hpp"

namespace parmg {
namespace {

constexpr double kMaxHalfFovRad = 89.0 * M_PI / 180.0;

// floor/ceil without a libm call (x86-64's baseline SSE2 has no rounding instruction).
inline std::int64_t FastFloor(double x) {
  const auto t = static_cast<std::int64_t>(x);
  return t - (static_cast<double>(t) > x ? 1 : 0);
}
inline std::int64_t FastCeil(double x) {
  const auto t = static_cast<std::int64_t>(x);
  return t + (static_cast<double>(t) < x ? 1 : 0);
}

}  // namespace

PolarRasterizer::PolarRasterizer(const PolarGrid& grid, std::shared_ptr<RangeTables> shared)
    : grid_(grid), tables_(shared ? std::move(shared) : std::make_shared<RangeTables>()) {
  const double a0 = grid.azimuth_min_rad;
  const double a1 = grid.azimuth_max_rad();
  if (!(grid.azimuth_bins > 0 && grid.azimuth_step_rad > 0.0F && grid.range_bins > 0 && grid.range_step_m > 0.0F)) {
    throw std::invalid_argument("sensor model grid: bins and steps must be positive");
  }
  if (!std::isfinite(grid.max_range_m())) {
    throw std::invalid_argument("sensor model grid: range_step_m · range_bins must be finite");
  }
  if (a0 < -kMaxHalfFovRad || a1 > kMaxHalfFovRad) {
    throw std::invalid_argument("sensor model grid: azimuth range must lie within (-89°, 89°)");
  }
  edge_rad_.resize(grid.azimuth_bins + 1);
  edge_cos_.resize(grid.azimuth_bins + 1);
  edge_sin_.resize(grid.azimuth_bins + 1);
  for (std::uint32_t k = 0; k <= grid.azimuth_bins; ++k) {
    edge_rad_[k] = a0 + static_cast<double>(k) * static_cast<double>(grid.azimuth_step_rad);
    edge_cos_[k] = std::cos(edge_rad_[k]);
    edge_sin_[k] = std::sin(edge_rad_[k]);
  }
}

RasterStats PolarRasterizer::Apply(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers,
                                   float limit) {
  // 1. Occupied footprints: the maximum per cell and layer, and the static value before this scan.
  CollectOccupied(evidence, pose, layers);
  float* static_layer = layers.static_layer();
  for (Touched& t : touched_) t.saved_static = static_layer[t.slot];

  // 2. Free area, every cell in it once.
  RasterStats stats;
  stats.free_cells = ApplyFree(evidence, pose, layers, limit);

  // 3. Occupied wins over free in its cells: undo the free update there, then add the occupied one.
  for (const Touched& t : touched_) {
    static_layer[t.slot] = t.saved_static;
    if (t.has_static) static_layer[t.slot] = ClampLogOdds(t.saved_static + t.static_max, limit);
    if (t.has_dynamic) {  // the decayed value, the layer's decay may be deferred
      const float d = ClampLogOdds(layers.DynamicValue(t.slot) + t.dynamic_max, limit);
      layers.SetDynamic(t.slot, d);
      if (d != 0.0F) layers.ActivateDynamic(t.slot);
    }
  }
  stats.occupied_cells = touched_.size();
  for (const Touched& t : touched_) {  // ready for the next scan
    if (t.hash_bucket != kEmptyBucket) slot_hash_[t.hash_bucket] = kEmptyBucket;
  }
  return stats;
}

PolarRasterizer::Touched& PolarRasterizer::TouchedCell(std::uint32_t slot) {
  // Open addressing over a table at most half full: a footprint's cells stay in a few cache
  // lines, where a map-sized index would miss the cache on every cell.
  if (2 * (touched_.size() + 1) > slot_hash_.size()) {
    slot_hash_.assign(std::max<std::size_t>(4096, 4 * slot_hash_.size()), kEmptyBucket);
    hash_shift_ = 32U - static_cast<std::uint32_t>(__builtin_ctzll(slot_hash_.size()));
    for (std::uint32_t i = 0; i < touched_.size(); ++i) {
      if (touched_[i].hash_bucket != kEmptyBucket) touched_[i].hash_bucket = Insert(touched_[i].slot, i);
    }
  }
  const auto mask = static_cast<std::uint32_t>(slot_hash_.size() - 1);
  std::uint32_t bucket = Bucket(slot);
  while (slot_hash_[bucket] != kEmptyBucket) {
    Touched& t = touched_[slot_hash_[bucket]];
    if (t.slot == slot) return t;
    bucket = (bucket + 1) & mask;
  }
  slot_hash_[bucket] = static_cast<std::uint32_t>(touched_.size());
  Touched& t = touched_.emplace_back();
  t.slot = slot;
  t.hash_bucket = bucket;
  return t;
}

PolarRasterizer::Touched& PolarRasterizer::NewTouchedCell(std::uint32_t slot) {
  Touched& t = touched_.emplace_back();
  t.slot = slot;
  t.hash_bucket = kEmptyBucket;  // not in the table
  return t;
}

std::uint32_t PolarRasterizer::Insert(std::uint32_t slot, std::uint32_t index) {
  const auto mask = static_cast<std::uint32_t>(slot_hash_.size() - 1);
  std::uint32_t bucket = Bucket(slot);
  while (slot_hash_[bucket] != kEmptyBucket) bucket = (bucket + 1) & mask;
  slot_hash_[bucket] = index;
  return bucket;
}

namespace {

// One patch seen from one row of cells: where the cells fall in the patch's raster.
struct PatchRow {
  float qx0;  // x of the span's first cell centre relative to the sensor; then one cell per step
  float resolution;
  float qy;
  float cos_yaw, sin_yaw;
  float range0, inv_range_step, range_bins;
  float azimuth0, inv_azimuth_step, azimuth_bins;
  std::uint32_t azimuth_bins_u;
  const float* values;
};

using PatchSpan = PolarRasterizer::PatchSpan;

// Cells [0, n) of a span: each one's patch value where it is not 0, as (cell, value) pairs.
std::size_t SamplePatchScalar(const PatchRow& p, std::int64_t n, std::int32_t* cells, float* values) {
  std::size_t hits = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    const float qx = p.qx0 + static_cast<float>(i) * p.resolution;
    const float u = p.cos_yaw * qx + p.sin_yaw * p.qy;
    const float v = -p.sin_yaw * qx + p.cos_yaw * p.qy;
    const float r = std::sqrt(u * u + v * v);
    const float a = detail::FastAtan2(v, u);
    const float fi = (r - p.range0) * p.inv_range_step;
    const float fj = (a - p.azimuth0) * p.inv_azimuth_step;
    if (!(fi >= 0.0F && fj >= 0.0F && fi < p.range_bins && fj < p.azimuth_bins)) continue;
    const float value = p.values[static_cast<std::size_t>(fi) * p.azimuth_bins_u + static_cast<std::size_t>(fj)];
    if (value == 0.0F) continue;
    cells[hits] = static_cast<std::int32_t>(i);
    values[hits++] = value;
  }
  return hits;
}

// The same, eight cells at a time: FastAtan2's operations lane by lane (its branches as blends),
// so the hits and values are bit for bit those of the scalar code.
__attribute__((target("avx2"))) std::size_t SamplePatchAvx2(const PatchRow& p, std::int64_t n, std::int32_t* cells,
                                                            float* values) {
  const __m256 lanes = _mm256_setr_ps(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256 res = _mm256_set1_ps(p.resolution), qx0 = _mm256_set1_ps(p.qx0);
  const __m256 c = _mm256_set1_ps(p.cos_yaw), ns = _mm256_set1_ps(-p.sin_yaw);
  const __m256 s_qy = _mm256_set1_ps(p.sin_yaw * p.qy), c_qy = _mm256_set1_ps(p.cos_yaw * p.qy);
  const __m256 zero = _mm256_setzero_ps();
  std::size_t hits = 0;
  for (std::int64_t i0 = 0; i0 < n; i0 += 8) {
    const __m256 idx = _mm256_add_ps(_mm256_set1_ps(static_cast<float>(i0)), lanes);
    const __m256 qx = _mm256_add_ps(qx0, _mm256_mul_ps(idx, res));
    const __m256 u = _mm256_add_ps(_mm256_mul_ps(c, qx), s_qy);
    const __m256 v = _mm256_add_ps(_mm256_mul_ps(ns, qx), c_qy);
    const __m256 r = _mm256_sqrt_ps(_mm256_add_ps(_mm256_mul_ps(u, u), _mm256_mul_ps(v, v)));
    const __m256 a = detail::FastAtan2Avx2(v, u);
    const __m256 fi = _mm256_mul_ps(_mm256_sub_ps(r, _mm256_set1_ps(p.range0)), _mm256_set1_ps(p.inv_range_step));
    const __m256 fj = _mm256_mul_ps(_mm256_sub_ps(a, _mm256_set1_ps(p.azimuth0)), _mm256_set1_ps(p.inv_azimuth_step));
    __m256 inside = _mm256_and_ps(_mm256_cmp_ps(fi, zero, _CMP_GE_OQ), _mm256_cmp_ps(fj, zero, _CMP_GE_OQ));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(fi, _mm256_set1_ps(p.range_bins), _CMP_LT_OQ));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(fj, _mm256_set1_ps(p.azimuth_bins), _CMP_LT_OQ));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(idx, _mm256_set1_ps(static_cast<float>(n)), _CMP_LT_OQ));
    if (_mm256_movemask_ps(inside) == 0) continue;
    const __m256i bin = _mm256_add_epi32(
        _mm256_mullo_epi32(_mm256_cvttps_epi32(fi), _mm256_set1_epi32(static_cast<std::int32_t>(p.azimuth_bins_u))),
        _mm256_cvttps_epi32(fj));
    const __m256 value = _mm256_mask_i32gather_ps(zero, p.values, bin, inside, 4);
    auto bits =
        static_cast<unsigned>(_mm256_movemask_ps(_mm256_andnot_ps(_mm256_cmp_ps(value, zero, _CMP_EQ_OQ), inside)));
    alignas(32) float lane_values[8];
    _mm256_store_ps(lane_values, value);
    while (bits != 0) {
      const int lane = __builtin_ctz(bits);
      bits &= bits - 1;
      cells[hits] = static_cast<std::int32_t>(i0) + lane;
      values[hits++] = lane_values[lane];
    }
  }
  return hits;
}

PARMG_AVX512_BEGIN

// SamplePatchAvx2 sixteen lanes at a time, over all of a patch's row spans in one call; hits
// come out in the same order as the scalar code's (spans, then columns), compressed.
__attribute__((target("avx512f,avx512dq"))) std::size_t SampleSpansAvx512(PatchRow p, const PatchSpan* spans,
                                                                          std::size_t count, std::int32_t* hit_span,
                                                                          std::int32_t* hit_col, float* hit_value) {
  const __m512 lanes = _mm512_setr_ps(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i lane_i = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512 res = _mm512_set1_ps(p.resolution);
  const __m512 c = _mm512_set1_ps(p.cos_yaw), ns = _mm512_set1_ps(-p.sin_yaw);
  const __m512 zero = _mm512_setzero_ps();
  const __m512 range0 = _mm512_set1_ps(p.range0), inv_range_step = _mm512_set1_ps(p.inv_range_step);
  const __m512 azimuth0 = _mm512_set1_ps(p.azimuth0), inv_azimuth_step = _mm512_set1_ps(p.inv_azimuth_step);
  const __m512 range_bins = _mm512_set1_ps(p.range_bins), azimuth_bins = _mm512_set1_ps(p.azimuth_bins);
  const __m512i azimuth_bins_i = _mm512_set1_epi32(static_cast<std::int32_t>(p.azimuth_bins_u));
  // Sixteen cells of one span, or two spans of at most eight cells each in the two halves (most
  // of a patch's spans are short): the same operations per lane either way.
  const __m512 pair_idx = _mm512_setr_ps(0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7);
  const __m512i pair_col = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7);
  constexpr __mmask16 kHigh = 0xFF00;
  std::size_t hits = 0;
  std::size_t k = 0;
  std::int32_t i0 = 0;  // the first cell of span k not sampled yet
  while (k < count) {
    const PatchSpan& span = spans[k];
    __m512 idx = _mm512_add_ps(_mm512_set1_ps(static_cast<float>(i0)), lanes);
    __m512 qx0 = _mm512_set1_ps(span.qx0);
    __m512 s_qy = _mm512_set1_ps(p.sin_yaw * span.qy), c_qy = _mm512_set1_ps(p.cos_yaw * span.qy);
    __m512 n = _mm512_set1_ps(static_cast<float>(span.n));
    __m512i col = _mm512_add_epi32(_mm512_set1_epi32(i0), lane_i);
    __m512i id = _mm512_set1_epi32(static_cast<std::int32_t>(k));
    if (i0 == 0 && span.n <= 8 && k + 1 < count && spans[k + 1].n <= 8) {
      const PatchSpan& next = spans[k + 1];
      idx = pair_idx, col = pair_col;
      qx0 = _mm512_mask_mov_ps(qx0, kHigh, _mm512_set1_ps(next.qx0));
      s_qy = _mm512_mask_mov_ps(s_qy, kHigh, _mm512_set1_ps(p.sin_yaw * next.qy));
      c_qy = _mm512_mask_mov_ps(c_qy, kHigh, _mm512_set1_ps(p.cos_yaw * next.qy));
      n = _mm512_mask_mov_ps(n, kHigh, _mm512_set1_ps(static_cast<float>(next.n)));
      id = _mm512_mask_mov_epi32(id, kHigh, _mm512_set1_epi32(static_cast<std::int32_t>(k + 1)));
      k += 2;
    } else if ((i0 += 16) >= span.n) {
      ++k, i0 = 0;
    }
    const __m512 qx = _mm512_add_ps(qx0, _mm512_mul_ps(idx, res));
    const __m512 u = _mm512_add_ps(_mm512_mul_ps(c, qx), s_qy);
    const __m512 v = _mm512_add_ps(_mm512_mul_ps(ns, qx), c_qy);
    const __m512 r = _mm512_sqrt_ps(_mm512_add_ps(_mm512_mul_ps(u, u), _mm512_mul_ps(v, v)));
    const __m512 a = detail::FastAtan2Avx512(v, u);
    const __m512 fi = _mm512_mul_ps(_mm512_sub_ps(r, range0), inv_range_step);
    const __m512 fj = _mm512_mul_ps(_mm512_sub_ps(a, azimuth0), inv_azimuth_step);
    const __mmask16 inside = _mm512_cmp_ps_mask(fi, zero, _CMP_GE_OQ) & _mm512_cmp_ps_mask(fj, zero, _CMP_GE_OQ) &
                             _mm512_cmp_ps_mask(fi, range_bins, _CMP_LT_OQ) &
                             _mm512_cmp_ps_mask(fj, azimuth_bins, _CMP_LT_OQ) & _mm512_cmp_ps_mask(idx, n, _CMP_LT_OQ);
    if (inside == 0) continue;
    const __m512i bin =
        _mm512_add_epi32(_mm512_mullo_epi32(_mm512_cvttps_epi32(fi), azimuth_bins_i), _mm512_cvttps_epi32(fj));
    const __m512 value = _mm512_mask_i32gather_ps(zero, inside, bin, p.values, 4);
    const __mmask16 nonzero = _mm512_mask_cmp_ps_mask(inside, value, zero, _CMP_NEQ_UQ);  // as `!(v == 0)`
    if (nonzero == 0) continue;
    // Compressed in registers and stored whole (the outputs have 16 spare slots): a masked
    // compress straight to memory is several times slower on Intel cores. Lane order is span
    // order, then column order, as in the scalar code.
    _mm512_storeu_ps(hit_value + hits, _mm512_maskz_compress_ps(nonzero, value));
    _mm512_storeu_si512(hit_col + hits, _mm512_maskz_compress_epi32(nonzero, col));
    _mm512_storeu_si512(hit_span + hits, _mm512_maskz_compress_epi32(nonzero, id));
    hits += static_cast<std::size_t>(__builtin_popcount(nonzero));
  }
  return hits;
}

PARMG_AVX512_END

// All spans of a patch through the per-span samplers (scalar or AVX2), hits as with the above.
template <bool kAvx2>
std::size_t SampleSpans(PatchRow p, const PatchSpan* spans, std::size_t count, std::int32_t* hit_span,
                        std::int32_t* hit_col, float* hit_value) {
  std::size_t hits = 0;
  for (std::size_t k = 0; k < count; ++k) {
    p.qx0 = spans[k].qx0;
    p.qy = spans[k].qy;
    const std::size_t n = kAvx2 ? SamplePatchAvx2(p, spans[k].n, hit_col + hits, hit_value + hits)
                                : SamplePatchScalar(p, spans[k].n, hit_col + hits, hit_value + hits);
    for (std::size_t h = hits; h < hits + n; ++h) hit_span[h] = static_cast<std::int32_t>(k);
    hits += n;
  }
  return hits;
}

}  // namespace

void PolarRasterizer::CollectOccupied(const PolarEvidence& evidence, const SensorPose2D& pose,
                                      const ScrollingLayers& layers) {
  touched_.clear();
  const double res = layers.resolution_m();
  const double c = std::cos(pose.yaw_rad);
  const double s = std::sin(pose.yaw_rad);
  const auto cf = static_cast<float>(c);
  const auto sf = static_cast<float>(s);
  const bool avx2 = UseAvx2();
  const bool avx512 = UseAvx512();
  const std::int64_t side = layers.side_cells();
  const auto side32 = static_cast<std::int32_t>(side);
  // Each patch's detection in the map plane and the axis-aligned box of its annular sector: the
  // corners, plus the outer arc's extreme points where the arc crosses a world axis. A patch
  // whose box (with a cell of slack) meets no other's has cells no other patch has: they skip
  // the table that merges overlapping ones.
  const std::size_t n_patches = evidence.patches.size();
  boxes_.resize(n_patches);
  for (std::size_t i = 0; i < n_patches; ++i) {
    const OccupiedPatch& patch = evidence.patches[i];
    PatchBox& b = boxes_[i];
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
    extend_xy(pose.x_m + r_in * b.d0x, pose.y_m + r_in * b.d0y),
        extend_xy(pose.x_m + r_in * b.d1x, pose.y_m + r_in * b.d1y);
    extend_xy(pose.x_m + r_end * b.d0x, pose.y_m + r_end * b.d0y),
        extend_xy(pose.x_m + r_end * b.d1x, pose.y_m + r_end * b.d1y);
    for (int quadrant = -4; quadrant <= 4; ++quadrant) {
      const double a = quadrant * (M_PI / 2.0) - pose.yaw_rad;  // sensor azimuth of a world axis
      if (a > a0 && a < a_end) {
        extend_xy(pose.x_m + r_end * std::cos(a + pose.yaw_rad), pose.y_m + r_end * std::sin(a + pose.yaw_rad));
      }
    }
    b.isolated = true;
  }
  for (std::size_t i = 0; i < n_patches; ++i) {
    PatchBox& a = boxes_[i];
    for (std::size_t j = i + 1; j < n_patches; ++j) {
      PatchBox& b = boxes_[j];
      const double slack = 2.0 * res;
      if (a.x_lo - slack <= b.x_hi && b.x_lo - slack <= a.x_hi && a.y_lo - slack <= b.y_hi &&
          b.y_lo - slack <= a.y_hi) {
        a.isolated = b.isolated = false;
      }
    }
  }
  for (std::size_t i = 0; i < n_patches; ++i) {
    const OccupiedPatch& patch = evidence.patches[i];
    const PatchBox& box = boxes_[i];
    const double r0 = patch.range0_m;
    const double r_end = r0 + static_cast<double>(patch.range_step_m) * patch.range_bins;
    const double peak_x = box.peak_x, peak_y = box.peak_y;
    const double x_lo = box.x_lo, x_hi = box.x_hi, y_lo = box.y_lo, y_hi = box.y_hi;
    const auto peak_gx = FastFloor(peak_x / res);
    const auto peak_gy = FastFloor(peak_y / res);
    const auto gy0 = FastFloor(y_lo / res);
    const auto gy1 = FastFloor(y_hi / res);
    const float* values = evidence.patch_values.data() + patch.values_offset;
    const float inv_range_step = 1.0F / patch.range_step_m;
    const float inv_azimuth_step = 1.0F / patch.azimuth_step_rad;
    const auto range_bins = static_cast<float>(patch.range_bins);
    const auto azimuth_bins = static_cast<float>(patch.azimuth_bins);
    // Per row, only the cells near the annular sector: the outer disc, the inner disc's gap and
    // the two edges bound the candidates (with a cell of slack); the per-cell test decides.
    const double d0x = box.d0x, d0y = box.d0y, d1x = box.d1x, d1y = box.d1y;
    const double cot0 = d0y != 0.0 ? d0x / d0y : 0.0, cot1 = d1y != 0.0 ? d1x / d1y : 0.0;  // per patch, not per row
    const double inv_res = 1.0 / res;
    auto add = [&](std::uint32_t slot, float value) {
      Touched& t = box.isolated ? NewTouchedCell(slot) : TouchedCell(slot);
      if (patch.dynamic) {
        t.dynamic_max = t.has_dynamic ? std::max(t.dynamic_max, value) : value;
        t.has_dynamic = true;
      } else {
        t.static_max = t.has_static ? std::max(t.static_max, value) : value;
        t.has_static = true;
      }
    };
    // The detection's own cell is sampled at the detection.
    if (layers.Contains(peak_gx, peak_gy)) {
      const float fi = (patch.peak_range_m - patch.range0_m) * inv_range_step;
      const float fj = (patch.peak_azimuth_rad - patch.azimuth0_rad) * inv_azimuth_step;
      if (fi >= 0.0F && fj >= 0.0F && fi < range_bins && fj < azimuth_bins) {
        const float value = values[static_cast<std::size_t>(fi) * patch.azimuth_bins + static_cast<std::size_t>(fj)];
        if (value != 0.0F) add(static_cast<std::uint32_t>(layers.Slot(peak_gx, peak_gy)), value);
      }
    }
    PatchRow row{};
    row.resolution = static_cast<float>(res);
    row.cos_yaw = cf, row.sin_yaw = sf;
    row.range0 = patch.range0_m, row.inv_range_step = inv_range_step, row.range_bins = range_bins;
    row.azimuth0 = patch.azimuth0_rad, row.inv_azimuth_step = inv_azimuth_step, row.azimuth_bins = azimuth_bins;
    row.azimuth_bins_u = patch.azimuth_bins;
    row.values = values;
    const std::int64_t win_x0 = layers.origin_x(), win_x1 = layers.origin_x() + layers.side_cells();
    patch_spans_.clear();
    std::size_t span_cells = 0;
    for (std::int64_t gy = std::max(gy0, layers.origin_y());
         gy <= std::min(gy1, layers.origin_y() + layers.side_cells() - 1); ++gy) {
      const double qy = (static_cast<double>(gy) + 0.5) * res - pose.y_m;
      const double qy2 = qy * qy;
      if (qy2 > r_end * r_end + 2.0 * res * r_end + res * res) continue;
      const auto row_slot = static_cast<std::uint32_t>(PositiveMod(gy, side) * side);
      const double outer = std::sqrt(std::max(0.0, (r_end + res) * (r_end + res) - qy2));
      double lo = std::max(-outer, x_lo - pose.x_m - res), hi = std::min(outer, x_hi - pose.x_m + res);
      if (d0y > 0.0) hi = std::min(hi, cot0 * qy + res);
      if (d0y < 0.0) lo = std::max(lo, cot0 * qy - res);
      if (d1y > 0.0) lo = std::max(lo, cot1 * qy - res);
      if (d1y < 0.0) hi = std::min(hi, cot1 * qy + res);
      if (lo > hi) continue;
      // The inner disc's gap (cells nearer than range0 hold nothing).
      const double inner_r = r0 - res;
      const double inner = inner_r > 0.0 && inner_r * inner_r > qy2 ? std::sqrt(inner_r * inner_r - qy2) : -1.0;
      const std::array<std::pair<double, double>, 2> spans = {
          {{lo, inner < 0.0 ? hi : std::min(hi, -inner)}, {inner < 0.0 ? hi + 1.0 : std::max(lo, inner), hi}}};
      for (const auto& [span_lo, span_hi] : spans) {
        if (span_lo > span_hi) continue;
        const auto gx_begin = std::max(win_x0, FastFloor((span_lo + pose.x_m) * inv_res));
        const auto gx_end = std::min(win_x1 - 1, FastFloor((span_hi + pose.x_m) * inv_res));
        if (gx_begin > gx_end) continue;
        const auto n = static_cast<std::int32_t>(gx_end - gx_begin + 1);
        patch_spans_.push_back(
            PatchSpan{gx_begin, gy, n, static_cast<float>((static_cast<double>(gx_begin) + 0.5) * res - pose.x_m),
                      static_cast<float>(qy), row_slot, static_cast<std::int32_t>(PositiveMod(gx_begin, side))});
        span_cells += static_cast<std::size_t>(n);
      }
    }
    if (hit_cols_.size() < span_cells + 16) {
      hit_spans_.resize(span_cells + 16), hit_cols_.resize(span_cells + 16), hit_values_.resize(span_cells + 16);
    }
    const PatchSpan* spans = patch_spans_.data();
    const std::size_t hits = avx512 ? SampleSpansAvx512(row, spans, patch_spans_.size(), hit_spans_.data(),
                                                        hit_cols_.data(), hit_values_.data())
                             : avx2 ? SampleSpans<true>(row, spans, patch_spans_.size(), hit_spans_.data(),
                                                        hit_cols_.data(), hit_values_.data())
                                    : SampleSpans<false>(row, spans, patch_spans_.size(), hit_spans_.data(),
                                                         hit_cols_.data(), hit_values_.data());
    for (std::size_t h = 0; h < hits; ++h) {
      const PatchSpan& span = spans[hit_spans_[h]];
      if (span.gx_begin + hit_cols_[h] == peak_gx && span.gy == peak_gy) continue;
      const std::int32_t col = span.ring_col + hit_cols_[h];  // a span wraps around the ring at most once
      add(span.row_slot + static_cast<std::uint32_t>(col >= side32 ? col - side32 : col), hit_values_[h]);
    }
  }
}

void PolarRasterizer::BuildRuns(const PolarEvidence& evidence) {
  runs_.clear();
  const std::uint32_t bins = grid_.azimuth_bins;
  const bool los_only = tables_->nlos_is_zero;
  // Where the evidence past line of sight equals the evidence in it (the thesis's penetration 1),
  // the line-of-sight reach changes nothing: wedges split only where the free reach changes.
  const bool one_table = tables_->nlos_equals_los && !los_only;
  std::uint32_t k = 0;
  while (k < bins) {
    const float los = evidence.los_reach_m[k];
    const float fr = evidence.free_reach_m[k];
    std::uint32_t end = k + 1;
    while (end < bins && (one_table || evidence.los_reach_m[end] == los) && evidence.free_reach_m[end] == fr) ++end;
    // A LiDAR-style model gives nothing past line of sight: those cells are left alone, not added 0.
    const float reach = los_only ? std::min(los, fr) : fr;
    if (reach > 0.0F) runs_.push_back(Run{k, end, one_table ? reach : los, reach});
    k = end;
  }
}

void PolarRasterizer::BuildWholeRows(double sensor_y_m, double resolution_m, std::int64_t rows_begin,
                                     std::int64_t rows_end) {
  scratch_events_.clear();
  edge_list_.clear();
  whole_bits_.assign((runs_.size() + 63) / 64, 0);
  break_bits_.assign(whole_bits_.size(), 0);
  for (std::uint32_t i = 0; i < runs_.size(); ++i) {
    if (i + 1 == runs_.size() || runs_[i].last_edge != runs_[i + 1].first_edge) {
      break_bits_[i >> 6] |= std::uint64_t{1} << (i & 63U);
    }
  }
  const double inv_res = 1.0 / resolution_m, margin = 0.01 * resolution_m;
  for (std::uint32_t i = 0; i < runs_.size(); ++i) {
    const Run& run = runs_[i];
    if (run.gy_begin >= run.gy_end) continue;
    std::int64_t whole_begin = 0, whole_end = 0;
    const double d0y = edge_dy_[run.first_edge], d1y = edge_dy_[run.last_edge];
    const bool up = d0y > 0.0 && d1y > 0.0, down = d0y < 0.0 && d1y < 0.0;
    if (!run.level_edge && (up || down)) {
      // Both edges cross the rows on one side: a row's farthest cell of the wedge lies at an edge
      // crossing, |qy| / |sin| from the sensor, so the wedge is whole up to |qy| = reach · min |sin|
      // (less a margin well above the rounding of the per-cell test); rows through the sensor never are.
      const double q = static_cast<double>(run.free_m) * std::min(std::abs(d0y), std::abs(d1y)) * (1.0 - 1e-5) - margin;
      if (q > margin) {
        const double q_lo = up ? margin : -q, q_hi = up ? q : -margin;  // row centres qy = (gy + 0.5)·res - y
        whole_begin = std::max(run.gy_begin, FastCeil((q_lo + sensor_y_m) * inv_res - 0.5));
        whole_end = std::min(run.gy_end, FastFloor((q_hi + sensor_y_m) * inv_res - 0.5) + 1);
      }
    }
    scratch_events_.push_back(RowEvent{run.gy_begin, i, 0});
    if (whole_begin < whole_end) {
      scratch_events_.push_back(RowEvent{whole_begin, i, 1});
      scratch_events_.push_back(RowEvent{whole_end, i, 2});
    }
    scratch_events_.push_back(RowEvent{run.gy_end, i, 3});
  }
  // By row, then kind: a counting sort over the scan's rows (all events lie in [begin, end]).
  const auto key = [&](const RowEvent& e) { return static_cast<std::size_t>(4 * (e.gy - rows_begin) + e.kind); };
  event_counts_.assign(static_cast<std::size_t>(4 * (rows_end - rows_begin + 1)) + 1, 0);
  for (const RowEvent& e : scratch_events_) ++event_counts_[key(e) + 1];
  for (std::size_t k = 1; k < event_counts_.size(); ++k) event_counts_[k] += event_counts_[k - 1];
  events_.resize(scratch_events_.size());
  for (const RowEvent& e : scratch_events_) events_[event_counts_[key(e)]++] = e;
}

std::uint32_t PolarRasterizer::WholeRunEnd(std::uint32_t first) const {
  const auto n = static_cast<std::uint32_t>(runs_.size());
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

void PolarRasterizer::ApplyEvent(const RowEvent& event) {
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

std::uint32_t PolarRasterizer::NextWhole(std::uint32_t from) const {
  const auto n = static_cast<std::uint32_t>(runs_.size());
  for (std::uint32_t word = from >> 6; from < n && word < whole_bits_.size(); ++word) {
    const std::uint64_t bits = whole_bits_[word] & (~std::uint64_t{0} << (from & 63U));
    if (bits != 0) return std::min(n, (word << 6) + static_cast<std::uint32_t>(__builtin_ctzll(bits)));
    from = (word + 1) << 6;
  }
  return n;
}

void PolarRasterizer::RefreshRangeTables(const PolarEvidence& evidence) {
  RangeTables& t = *tables_;
  // Bit for bit (memcmp: a float == loop is several times slower, and runs every scan).
  auto same = [](const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
  };
  if (same(t.source_los, evidence.free_los_log_odds) && same(t.source_nlos, evidence.free_nlos_log_odds)) return;
  t.source_los = evidence.free_los_log_odds;
  t.source_nlos = evidence.free_nlos_log_odds;
  t.by_range.resize(2 * static_cast<std::size_t>(grid_.range_bins));
  for (std::size_t i = 0; i < grid_.range_bins; ++i) {
    t.by_range[2 * i] = t.source_los[i];
    t.by_range[2 * i + 1] = t.source_nlos[i];
  }
  t.inv_step = 1.0F / grid_.range_step_m;
  t.last_index = static_cast<std::int32_t>(grid_.range_bins - 1);
  t.nlos_is_zero = std::all_of(t.source_nlos.begin(), t.source_nlos.end(), [](float v) { return v == 0.0F; });
  t.nlos_equals_los = t.source_nlos == t.source_los;
}

namespace {

// One row of the free area: window columns [c0, c1) with their squared reaches in 'free2'/'los2'
// (indexed by window column), the layer cell of column c at row[c + offset].
struct FreeRow {
  float* row;
  std::int64_t offset;
  const float* free2;
  const float* los2;
  const float* table;  // (line of sight, past it) pairs by range bin
  std::int32_t last_index;
  float inv_step;
  float resolution;
  float qx_origin;  // x of window column 0's centre relative to the sensor
  float qy2;
  float limit;
};

// Per cell: r² from the cell centre, inside the free reach or left alone, the table value of its
// range bin (line of sight or past it), add and clamp.
// kTest false: every cell of [c0, c1) is free and in line of sight (the caller clipped the
// span to the reach, see ApplyFree), so the reach arrays are not read.
template <bool kTest>
std::size_t FreeCellsScalar(const FreeRow& a, std::int64_t c0, std::int64_t c1) {
  std::size_t filled = 0;
  for (std::int64_t c = c0; c < c1; ++c) {
    const float qx = static_cast<float>(c) * a.resolution + a.qx_origin;
    const float r2 = qx * qx + a.qy2;
    if (kTest && !(r2 <= a.free2[c])) continue;
    const std::int32_t idx = std::min(static_cast<std::int32_t>(std::sqrt(r2) * a.inv_step), a.last_index);
    const float v = a.table[2 * idx + (kTest && r2 > a.los2[c] ? 1 : 0)];
    float& cell = a.row[c + a.offset];
    cell = ClampLogOdds(cell + v, a.limit);
    ++filled;
  }
  return filled;
}

// The same operations eight lanes at a time; lanes past c1 or outside the free reach are masked.
// 'free2' and 'los2' must be readable up to c1 + 7.
template <bool kTest>
__attribute__((target("avx2"))) std::size_t FreeCellsAvx2(const FreeRow& a, std::int64_t c0, std::int64_t c1) {
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256 res = _mm256_set1_ps(a.resolution);
  const __m256 origin = _mm256_set1_ps(a.qx_origin);
  const __m256 qy2 = _mm256_set1_ps(a.qy2);
  const __m256 inv_step = _mm256_set1_ps(a.inv_step);
  const __m256i last = _mm256_set1_epi32(a.last_index);
  const __m256i one = _mm256_set1_epi32(1);
  const __m256 lo = _mm256_set1_ps(-a.limit), hi = _mm256_set1_ps(a.limit);
  std::size_t filled = 0;
  for (std::int64_t c = c0; c < c1; c += 8) {
    const __m256i col = _mm256_add_epi32(_mm256_set1_epi32(static_cast<std::int32_t>(c)), lanes);
    const __m256i in_range = _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<std::int32_t>(c1)), col);
    const __m256 qx = _mm256_add_ps(_mm256_mul_ps(_mm256_cvtepi32_ps(col), res), origin);
    const __m256 r2 = _mm256_add_ps(_mm256_mul_ps(qx, qx), qy2);
    const __m256 free = kTest ? _mm256_and_ps(_mm256_cmp_ps(r2, _mm256_loadu_ps(a.free2 + c), _CMP_LE_OQ),
                                              _mm256_castsi256_ps(in_range))
                              : _mm256_castsi256_ps(in_range);
    const int bits = _mm256_movemask_ps(free);
    if (bits == 0) continue;
    const __m256 past = kTest ? _mm256_cmp_ps(r2, _mm256_loadu_ps(a.los2 + c), _CMP_GT_OQ) : _mm256_setzero_ps();
    const __m256i idx = _mm256_min_epi32(_mm256_cvttps_epi32(_mm256_mul_ps(_mm256_sqrt_ps(r2), inv_step)), last);
    const __m256i pair = _mm256_add_epi32(_mm256_add_epi32(idx, idx), _mm256_and_si256(_mm256_castps_si256(past), one));
    const __m256 v = _mm256_mask_i32gather_ps(_mm256_setzero_ps(), a.table, pair, free, 4);
    float* cells = a.row + c + a.offset;
    const __m256i store = _mm256_castps_si256(free);
    // max(lo, x), min(hi, ·): the operand order that keeps a NaN, as ClampLogOdds does.
    const __m256 updated = _mm256_min_ps(hi, _mm256_max_ps(lo, _mm256_add_ps(_mm256_maskload_ps(cells, store), v)));
    _mm256_maskstore_ps(cells, store, updated);
    filled += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(bits)));
  }
  return filled;
}

PARMG_AVX512_BEGIN

// FreeCellsAvx2 sixteen lanes at a time (the same operations lane by lane).
template <bool kTest>
__attribute__((target("avx512f"))) std::size_t FreeCellsAvx512(const FreeRow& a, std::int64_t c0, std::int64_t c1) {
  const __m512i lanes = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512 res = _mm512_set1_ps(a.resolution);
  const __m512 origin = _mm512_set1_ps(a.qx_origin);
  const __m512 qy2 = _mm512_set1_ps(a.qy2);
  const __m512 inv_step = _mm512_set1_ps(a.inv_step);
  const __m512i last = _mm512_set1_epi32(a.last_index);
  const __m512 lo = _mm512_set1_ps(-a.limit), hi = _mm512_set1_ps(a.limit);
  std::size_t filled = 0;
  for (std::int64_t c = c0; c < c1; c += 16) {
    const __m512i col = _mm512_add_epi32(_mm512_set1_epi32(static_cast<std::int32_t>(c)), lanes);
    const __mmask16 in_range = _mm512_cmplt_epi32_mask(col, _mm512_set1_epi32(static_cast<std::int32_t>(c1)));
    const __m512 qx = _mm512_add_ps(_mm512_mul_ps(_mm512_cvtepi32_ps(col), res), origin);
    const __m512 r2 = _mm512_add_ps(_mm512_mul_ps(qx, qx), qy2);
    const __mmask16 free =
        kTest ? _mm512_mask_cmp_ps_mask(in_range, r2, _mm512_maskz_loadu_ps(in_range, a.free2 + c), _CMP_LE_OQ)
              : in_range;
    if (free == 0) continue;
    const __mmask16 past =
        kTest ? _mm512_mask_cmp_ps_mask(free, r2, _mm512_maskz_loadu_ps(free, a.los2 + c), _CMP_GT_OQ) : 0;
    const __m512i idx = _mm512_min_epi32(_mm512_cvttps_epi32(_mm512_mul_ps(_mm512_sqrt_ps(r2), inv_step)), last);
    const __m512i pair =
        _mm512_mask_add_epi32(_mm512_add_epi32(idx, idx), past, _mm512_add_epi32(idx, idx), _mm512_set1_epi32(1));
    const __m512 v = _mm512_mask_i32gather_ps(_mm512_setzero_ps(), free, pair, a.table, 4);
    float* cells = a.row + c + a.offset;
    const __m512 updated = _mm512_min_ps(hi, _mm512_max_ps(lo, _mm512_add_ps(_mm512_maskz_loadu_ps(free, cells), v)));
    _mm512_mask_storeu_ps(cells, free, updated);
    filled += static_cast<std::size_t>(__builtin_popcount(free));
  }
  return filled;
}

__attribute__((target("avx512f"))) void SetReachesAvx512(float* free2, float* los2, std::int64_t c0, std::int64_t c1,
                                                         float free2_value, float los2_value) {
  const __m512 f = _mm512_set1_ps(free2_value), l = _mm512_set1_ps(los2_value);
  for (std::int64_t c = c0; c < c1; c += 16) {
    const std::int64_t n = c1 - c;
    const auto mask = static_cast<__mmask16>(n >= 16 ? 0xFFFF : (1U << n) - 1U);
    _mm512_mask_storeu_ps(free2 + c, mask, f);
    _mm512_mask_storeu_ps(los2 + c, mask, l);
  }
}

PARMG_AVX512_END

// A wedge's reaches into the row's per-column arrays: [c0, c1), short and many per row.
__attribute__((target("avx2"))) void SetReachesAvx2(float* free2, float* los2, std::int64_t c0, std::int64_t c1,
                                                    float free2_value, float los2_value) {
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256 f = _mm256_set1_ps(free2_value), l = _mm256_set1_ps(los2_value);
  for (std::int64_t c = c0; c < c1; c += 8) {
    const __m256i mask = _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<std::int32_t>(c1 - c)), lanes);
    _mm256_maskstore_ps(free2 + c, mask, f);
    _mm256_maskstore_ps(los2 + c, mask, l);
  }
}

// The wedges' intervals in one row, eight wedges at a time: the scalar interval's double
// operations lane by lane (floor and ceil are exact either way), so the same integers come out.
struct WedgeRowConstants {
  double sx_cells, inv_res, res, win_lo, win_hi;
  bool disc;  // bound long intervals by the reach disc (else the caller clips them exactly)
};

PARMG_AVX512_BEGIN

__attribute__((target("avx512f,avx512dq"))) std::size_t RowIntervalsAvx512(const PolarRasterizer::WedgeSoA& w,
                                                                           std::int64_t gy, double qy, double qy2,
                                                                           double qy2_low, const WedgeRowConstants& k,
                                                                           std::int64_t* lo_out, std::int64_t* hi_out,
                                                                           std::int64_t* wedge_out) {
  const __m512i gyv = _mm512_set1_epi64(gy);
  const __m512d qyv = _mm512_set1_pd(qy), sxc = _mm512_set1_pd(k.sx_cells), one = _mm512_set1_pd(1.0);
  const __m512d win_lo = _mm512_set1_pd(k.win_lo), win_hi = _mm512_set1_pd(k.win_hi);
  const __m512d crossing_lo = _mm512_set1_pd(k.win_lo - 1.0), crossing_hi = _mm512_set1_pd(k.win_hi + 1.0);
  const __m512i lanes = _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 6, 7);
  constexpr int kFloor = _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC;
  constexpr int kCeil = _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC;
  std::size_t n = 0;
  for (std::size_t b = 0; b < w.valid.size(); ++b) {
    const std::size_t i = 8 * b;
    __mmask8 m = w.valid[b];
    if (m == 0) continue;
    m &= _mm512_cmpge_epi64_mask(gyv, _mm512_loadu_si512(w.gy_begin.data() + i));
    m &= _mm512_cmplt_epi64_mask(gyv, _mm512_loadu_si512(w.gy_end.data() + i));
    const __m512d free2 = _mm512_loadu_pd(w.free2.data() + i);
    m &= _mm512_cmp_pd_mask(_mm512_set1_pd(qy2_low), free2, _CMP_LE_OQ);
    if (m == 0) continue;
    // CrossingCells: slope·qy + sx_cells clamped to one cell outside the window.
    const __m512d y0 = _mm512_min_pd(
        _mm512_max_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_loadu_pd(w.start_slope.data() + i), qyv), sxc), crossing_lo),
        crossing_hi);
    const __m512d y1 = _mm512_min_pd(
        _mm512_max_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_loadu_pd(w.end_slope.data() + i), qyv), sxc), crossing_lo),
        crossing_hi);
    const __m512d after0 = _mm512_add_pd(_mm512_roundscale_pd(y0, kFloor), one);
    const __m512d after1 = _mm512_add_pd(_mm512_roundscale_pd(y1, kFloor), one);
    const __m512d ceil0 = _mm512_roundscale_pd(y0, kCeil), ceil1 = _mm512_roundscale_pd(y1, kCeil);
    const __mmask8 start_hi = w.start_bounds_hi[b], end_lo = w.end_bounds_lo[b];
    __m512d lo = _mm512_mask_max_pd(win_lo, static_cast<__mmask8>(~start_hi), win_lo, ceil0);
    __m512d hi = _mm512_mask_min_pd(win_hi, start_hi, win_hi, after0);
    lo = _mm512_mask_max_pd(lo, end_lo, lo, after1);
    hi = _mm512_mask_min_pd(hi, static_cast<__mmask8>(~end_lo), hi, ceil1);
    const __mmask8 long_ones =
        k.disc ? m & _mm512_cmp_pd_mask(_mm512_sub_pd(hi, lo), _mm512_set1_pd(24.0), _CMP_GT_OQ) : 0;
    if (long_ones != 0) {
      const __m512d half = _mm512_add_pd(
          _mm512_sqrt_pd(_mm512_add_pd(_mm512_max_pd(_mm512_sub_pd(free2, _mm512_set1_pd(qy2)), _mm512_setzero_pd()),
                                       _mm512_mul_pd(_mm512_set1_pd(1e-6), free2))),
          _mm512_set1_pd(1e-3 * k.res));
      const __m512d scaled = _mm512_mul_pd(half, _mm512_set1_pd(k.inv_res));
      const __m512d disc_lo =
          _mm512_roundscale_pd(_mm512_add_pd(_mm512_sub_pd(_mm512_setzero_pd(), scaled), sxc), kCeil);
      const __m512d disc_hi = _mm512_add_pd(_mm512_roundscale_pd(_mm512_add_pd(scaled, sxc), kFloor), one);
      lo = _mm512_mask_max_pd(lo, long_ones, lo, disc_lo);
      hi = _mm512_mask_min_pd(hi, long_ones, hi, disc_hi);
    }
    m &= _mm512_cmp_pd_mask(lo, hi, _CMP_LT_OQ);
    if (m == 0) continue;
    const __m512i wedge = _mm512_add_epi64(lanes, _mm512_set1_epi64(static_cast<std::int64_t>(i)));
    // Compressed in registers, stored whole (the outputs have 8 spare slots; see SampleSpansAvx512).
    _mm512_storeu_si512(lo_out + n, _mm512_maskz_compress_epi64(m, _mm512_cvtpd_epi64(lo)));
    _mm512_storeu_si512(hi_out + n, _mm512_maskz_compress_epi64(m, _mm512_cvtpd_epi64(hi)));
    _mm512_storeu_si512(wedge_out + n, _mm512_maskz_compress_epi64(m, wedge));
    n += static_cast<std::size_t>(__builtin_popcount(m));
  }
  return n;
}

PARMG_AVX512_END

}  // namespace

std::size_t PolarRasterizer::ApplyFree(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers,
                                       float limit) {
  RefreshRangeTables(evidence);
  BuildRuns(evidence);
  if (runs_.empty()) return 0;

  const double res = layers.resolution_m();
  const std::int64_t side = layers.side_cells();
  const std::int64_t wx0 = layers.origin_x(), wy0 = layers.origin_y();
  const double sx = pose.x_m, sy = pose.y_m;
  // World direction of every bin edge: computed once, shared by the two wedges it separates.
  edge_dx_.resize(edge_rad_.size());
  edge_dy_.resize(edge_rad_.size());
  edge_cot_.resize(edge_rad_.size());
  // Rotated by the sensor's heading: four products per edge instead of a cos and a sin.
  const double cy = std::cos(pose.yaw_rad), sy_ = std::sin(pose.yaw_rad);
  // Only the wedges' edges are used (a few per detection, of hundreds of bin edges).
  auto direction = [&](std::size_t k) {
    edge_dx_[k] = cy * edge_cos_[k] - sy_ * edge_sin_[k];
    edge_dy_[k] = sy_ * edge_cos_[k] + cy * edge_sin_[k];
    edge_cot_[k] = edge_dy_[k] != 0.0 ? edge_dx_[k] / edge_dy_[k] : 0.0;  // edge crosses row qy at qx = cot·qy
  };
  for (const Run& run : runs_) direction(run.first_edge), direction(run.last_edge);
  // Cell gx has its centre at qx = (gx + 0.5)·res - sx: these map qx bounds to cell indices.
  const double inv_res = 1.0 / res;
  const double sx_cells = sx * inv_res - 0.5;
  auto first_at_or_after = [&](double qx) { return FastCeil(qx * inv_res + sx_cells); };
  auto first_after = [&](double qx) { return FastFloor(qx * inv_res + sx_cells) + 1; };
  const std::int64_t col_base = PositiveMod(wx0, side);
  const std::int64_t row_base = PositiveMod(wy0, side);

  // Rows of every wedge: its apex, the ends of its edges and the arc's extremes.
  std::int64_t rows_begin = INT64_MAX, rows_end = INT64_MIN;
  for (Run& run : runs_) {
    const double r_free = run.free_m;
    double y_lo = sy, y_hi = sy;
    auto extend = [&](double y) { y_lo = std::min(y_lo, y), y_hi = std::max(y_hi, y); };
    extend(sy + r_free * edge_dy_[run.first_edge]);
    extend(sy + r_free * edge_dy_[run.last_edge]);
    const double b0 = edge_rad_[run.first_edge] + pose.yaw_rad, b1 = edge_rad_[run.last_edge] + pose.yaw_rad;
    for (int q = -4; q <= 4; q += 2) {  // world angles ±π/2 (+2πk): the arc's top and bottom
      const double a = (q + 1) * (M_PI / 2.0);
      if (a > b0 && a < b1) extend(sy + r_free * std::sin(a));
    }
    run.gy_begin = std::max(wy0, FastFloor(y_lo * inv_res));
    run.gy_end = std::min(wy0 + side, FastFloor(y_hi * inv_res) + 1);
    rows_begin = std::min(rows_begin, run.gy_begin);
    rows_end = std::max(rows_end, run.gy_end);
  }
  if (rows_begin >= rows_end) return 0;  // no wedge reaches a row of the window
  // Wedges enter the active list at their first row and leave after their last; the list stays
  // in azimuth order, which is the order of their intervals along a row (either direction).
  by_first_row_.resize(runs_.size());
  for (std::uint32_t i = 0; i < runs_.size(); ++i) by_first_row_[i] = i;
  std::sort(by_first_row_.begin(), by_first_row_.end(),
            [&](std::uint32_t a, std::uint32_t b) { return runs_[a].gy_begin < runs_[b].gy_begin; });
  active_.clear();
  active_.reserve(runs_.size());
  row_free2_.resize(static_cast<std::size_t>(side) + 8);
  row_los2_.resize(static_cast<std::size_t>(side) + 8);

  FreeRow args{};
  args.free2 = row_free2_.data();
  args.los2 = row_los2_.data();
  args.table = tables_->by_range.data();
  args.last_index = tables_->last_index;
  args.inv_step = tables_->inv_step;
  args.resolution = static_cast<float>(res);
  args.qx_origin = static_cast<float>((static_cast<double>(wx0) + 0.5) * res - sx);
  args.limit = limit;
  const bool avx2 = UseAvx2();
  const bool avx512 = UseAvx512();
  // With one reach per wedge (the evidence past line of sight is the same as in it, or none),
  // each wedge's interval is clipped to the cells within its reach, by the per-cell test itself
  // (r² is unimodal along a row, so they are contiguous); the spans then hold only free cells
  // in line of sight, and no per-column reaches are needed.
  const bool clip = tables_->nlos_is_zero || tables_->nlos_equals_los;
  const std::int64_t wrap = side - col_base;  // window columns from here on sit at the ring's start
  std::size_t touched = 0;
  // A span of adjacent wedges' intervals in one row, window columns [c0, c1): one pass over it.
  // The layer is larger than the L2 cache and a row's spans are short: the same columns a few
  // rows on ('ahead') are asked for while this row is filled.
  auto flush = [&](std::int64_t c0, std::int64_t c1, float* row, const float* ahead) {
    if (c0 >= c1) return;
    args.row = row;
    for (const auto& [b, e, offset] :
         {std::tuple<std::int64_t, std::int64_t, std::int64_t>{c0, std::min(c1, wrap), col_base},
          {std::max(c0, wrap), c1, col_base - side}}) {
      if (b >= e) continue;
      for (std::int64_t c = b; c < e; c += 16) __builtin_prefetch(ahead + c + offset, 1);
      args.offset = offset;
      if (clip) {
        touched += avx512 ? FreeCellsAvx512<false>(args, b, e)
                   : avx2 ? FreeCellsAvx2<false>(args, b, e)
                          : FreeCellsScalar<false>(args, b, e);
      } else {
        touched += avx512 ? FreeCellsAvx512<true>(args, b, e)
                   : avx2 ? FreeCellsAvx2<true>(args, b, e)
                          : FreeCellsScalar<true>(args, b, e);
      }
    }
  };

  // Per wedge, how its two edges bound a row (cross(d0, q) >= 0 at the start edge, inclusive;
  // cross(q, d1) > 0 at the end edge, exclusive) and its reaches squared.
  for (Run& run : runs_) {
    const double d0y = edge_dy_[run.first_edge], d1y = edge_dy_[run.last_edge];
    run.start_bounds_hi = d0y > 0.0;  // start edge pointing up: qx <= crossing; down: qx >= crossing
    run.end_bounds_lo = d1y > 0.0;    // end edge pointing up: qx > crossing; down: qx < crossing
    run.level_edge = d0y == 0.0 || d1y == 0.0;
    run.start_slope = edge_cot_[run.first_edge] * inv_res;  // crossing, in cells, per metre of qy
    run.end_slope = edge_cot_[run.last_edge] * inv_res;
    run.free2 = run.free_m * run.free_m;
    run.los2 = run.los_m * run.los_m;
  }
  if (avx512 && !clip) {  // the wedges' row constants side by side, eight per block, for the vector interval
    const std::size_t blocks = (runs_.size() + 7) / 8;
    WedgeSoA& w = wedges_;
    for (auto* v : {&w.start_slope, &w.end_slope, &w.free2}) v->assign(8 * blocks, 0.0);
    for (auto* v : {&w.gy_begin, &w.gy_end}) v->assign(8 * blocks, 0);
    for (auto* v : {&w.valid, &w.start_bounds_hi, &w.end_bounds_lo}) v->assign(blocks, 0);
    level_wedges_.clear();
    for (std::size_t i = 0; i < runs_.size(); ++i) {
      const Run& run = runs_[i];
      if (run.level_edge) {
        level_wedges_.push_back(static_cast<std::uint32_t>(i));  // the general test, in scalar code
        continue;
      }
      const auto bit = static_cast<std::uint8_t>(1U << (i % 8));
      w.start_slope[i] = run.start_slope, w.end_slope[i] = run.end_slope, w.free2[i] = run.free2;
      w.gy_begin[i] = run.gy_begin, w.gy_end[i] = run.gy_end;
      w.valid[i / 8] |= bit;
      if (run.start_bounds_hi) w.start_bounds_hi[i / 8] |= bit;
      if (run.end_bounds_lo) w.end_bounds_lo[i / 8] |= bit;
    }
    entry_lo_.resize(runs_.size() + 8), entry_hi_.resize(runs_.size() + 8), entry_wedge_.resize(runs_.size() + 8);
  }
  if (clip) BuildWholeRows(sy, res, rows_begin, rows_end);
  std::size_t next_event = 0;
  const WedgeRowConstants constants{sx_cells, inv_res, res, static_cast<double>(wx0), static_cast<double>(wx0 + side),
                                    !clip};
  // Where an edge crosses row qy, in cells: slope·qy + sx_cells, clamped to just outside the
  // window (a near-level edge's slope is huge; the clamp keeps it in range and changes no interval).
  const double crossing_lo = static_cast<double>(wx0) - 1.0, crossing_hi = static_cast<double>(wx0 + side) + 1.0;
  auto CrossingCells = [&](double slope, double qy) {
    return std::min(std::max(slope * qy + sx_cells, crossing_lo), crossing_hi);
  };
  // The wedge's interval in a row qy, [lo, hi) in world columns clipped to the window; each edge
  // bound is the same expression for both wedges that share the edge, so no cell is counted twice.
  const std::int64_t win_lo = wx0, win_hi = wx0 + side;
  auto interval = [&](const Run& run, double qy, std::int64_t& lo, std::int64_t& hi) {
    if (run.level_edge) {  // an edge along the row: the general test (rare)
      lo = win_lo, hi = win_hi;
      for (const auto& [edge, start] : {std::pair<std::uint32_t, bool>{run.first_edge, true}, {run.last_edge, false}}) {
        // The crossing in cells exactly as the ordinary path computes it for the wedge next door.
        const double dy = edge_dy_[edge], y = CrossingCells(edge_cot_[edge] * inv_res, qy);
        if (dy > 0.0) {
          start ? hi = std::min(hi, FastFloor(y) + 1) : lo = std::max(lo, FastFloor(y) + 1);
        } else if (dy < 0.0) {
          start ? lo = std::max(lo, FastCeil(y)) : hi = std::min(hi, FastCeil(y));
        } else if (start ? edge_dx_[edge] * qy < 0.0 : -qy * edge_dx_[edge] <= 0.0) {
          lo = hi;
        }
      }
      return;
    }
    const double y0 = CrossingCells(run.start_slope, qy), y1 = CrossingCells(run.end_slope, qy);
    const std::int64_t f0 = FastFloor(y0), f1 = FastFloor(y1);
    const std::int64_t after0 = f0 + 1, at_or_after0 = f0 + (static_cast<double>(f0) != y0 ? 1 : 0);
    const std::int64_t after1 = f1 + 1, at_or_after1 = f1 + (static_cast<double>(f1) != y1 ? 1 : 0);
    lo = std::max(win_lo, run.start_bounds_hi ? win_lo : at_or_after0);
    hi = std::min(win_hi, run.start_bounds_hi ? after0 : win_hi);
    lo = std::max(lo, run.end_bounds_lo ? after1 : win_lo);
    hi = std::min(hi, run.end_bounds_lo ? win_hi : at_or_after1);
  };

  std::size_t next = 0;
  for (std::int64_t gy = rows_begin; gy < rows_end; ++gy) {
    const double qy = (static_cast<double>(gy) + 0.5) * res - sy;
    const double qy2 = qy * qy;
    const auto qyf = static_cast<float>(qy);
    args.qy2 = qyf * qyf;
    const auto qy2_low = static_cast<float>(qy2 * 0.999999);
    const std::int64_t ring_row = row_base + (gy - wy0);
    float* row =
        layers.static_layer() + static_cast<std::size_t>((ring_row >= side ? ring_row - side : ring_row) * side);
    constexpr std::int64_t kAhead = 2;            // rows
    std::int64_t ahead_ring = ring_row + kAhead;  // in [0, 2·side + kAhead): no division per row
    while (ahead_ring >= side) ahead_ring -= side;
    const float* ahead = layers.static_layer() + static_cast<std::size_t>(ahead_ring * side);
    std::int64_t span0 = -1, span1 = -1;  // window columns; none yet
    // Whether window column c of this row is within squared reach 'free2': FreeCells' own test.
    auto within = [&](std::int64_t c, float free2) {
      const float qx = static_cast<float>(c) * args.resolution + args.qx_origin;
      return qx * qx + args.qy2 <= free2;
    };
    // Window columns [c0, c1) into the current span if adjacent, else the span is filled first.
    auto add_span = [&](std::int64_t c0, std::int64_t c1) {
      if (c0 == span1) {
        span1 = c1;
      } else if (c1 == span0) {
        span0 = c0;
      } else {
        flush(span0, span1, row, ahead);
        span0 = c0, span1 = c1;
      }
    };
    // One wedge's interval [lo, hi) of world columns in this row: clipped to its reach, or its
    // reaches into the row's per-column arrays; then into the spans.
    auto take = [&](const Run& run, std::int64_t lo, std::int64_t hi) {
      std::int64_t c0 = lo - wx0, c1 = hi - wx0;
      if (clip) {
        const bool first_in = within(c0, run.free2), last_in = within(c1 - 1, run.free2);
        if (!(first_in && last_in)) {
          // The cells within reach: around the column nearest the sensor, out to the disc's edge
          // (estimated in double, then settled with the per-cell test).
          const double half = std::sqrt(std::max(0.0, static_cast<double>(run.free2) - qy2));
          const double foot = -static_cast<double>(args.qx_origin) * inv_res;  // column where qx = 0
          std::int64_t b = first_in ? c0 : std::min(c1, std::max(c0, FastCeil(foot - half * inv_res)));
          std::int64_t e = last_in ? c1 : std::max(b, std::min(c1, FastFloor(foot + half * inv_res) + 1));
          if (!first_in) {
            while (b > c0 && within(b - 1, run.free2)) --b;
            while (b < e && !within(b, run.free2)) ++b;
          }
          if (!last_in) {
            while (e < c1 && within(e, run.free2)) ++e;
            while (e > b && !within(e - 1, run.free2)) --e;
          }
          if (b >= e) return;
          c0 = b, c1 = e;
        }
      } else if (avx512) {
        SetReachesAvx512(row_free2_.data(), row_los2_.data(), c0, c1, run.free2, run.los2);
      } else if (avx2) {
        SetReachesAvx2(row_free2_.data(), row_los2_.data(), c0, c1, run.free2, run.los2);
      } else {
        std::fill(row_free2_.begin() + c0, row_free2_.begin() + c1, run.free2);
        std::fill(row_los2_.begin() + c0, row_los2_.begin() + c1, run.los2);
      }
      add_span(c0, c1);
    };
    // The scalar interval, with the reach disc for long ones.
    auto scalar_interval = [&](const Run& run, std::int64_t& lo, std::int64_t& hi) {
      interval(run, qy, lo, hi);
      if (!clip && hi - lo > 24) {
        // A long interval: the disc bounds it, with some slack; the per-cell r² test decides
        // (with one reach per wedge, 'take' clips it exactly instead).
        const double half =
            std::sqrt(std::max(0.0, static_cast<double>(run.free2) - qy2) + 1e-6 * run.free2) + 1e-3 * res;
        lo = std::max(lo, first_at_or_after(-half));
        hi = std::min(hi, first_after(half));
      }
    };
    if (clip) {
      // Wedges and runs of whole wedges in azimuth order: the edge wedges of the row (the list),
      // merged with the runs of adjacent whole ones (the bits).
      while (next_event < events_.size() && events_[next_event].gy <= gy) ApplyEvent(events_[next_event++]);
      std::size_t b = 0;
      std::uint32_t w = NextWhole(0);
      const auto n_runs = static_cast<std::uint32_t>(runs_.size());
      while (b < edge_list_.size() || w < n_runs) {
        if (b < edge_list_.size() && (w >= n_runs || edge_list_[b] < w)) {
          const Run& run = runs_[edge_list_[b++]];
          if (qy2_low > run.free2) continue;
          std::int64_t lo = 0, hi = 0;
          interval(run, qy, lo, hi);
          if (lo < hi) take(run, lo, hi);
          continue;
        }
        const std::uint32_t v = WholeRunEnd(w);  // the run of whole wedges w..v, each sharing an edge with the next
        Run outer = runs_[w];                    // its interval: that of its outer edges
        outer.last_edge = runs_[v].last_edge, outer.end_slope = runs_[v].end_slope;
        outer.end_bounds_lo = runs_[v].end_bounds_lo;
        std::int64_t lo = 0, hi = 0;
        interval(outer, qy, lo, hi);
        if (lo < hi) add_span(lo - wx0, hi - wx0);
        w = NextWhole(v + 1);
      }
      flush(span0, span1, row, ahead);
      continue;
    }
    if (avx512) {
      const std::size_t n = RowIntervalsAvx512(wedges_, gy, qy, qy2, static_cast<double>(qy2_low), constants,
                                               entry_lo_.data(), entry_hi_.data(), entry_wedge_.data());
      for (std::size_t i = 0; i < n; ++i)
        take(runs_[static_cast<std::size_t>(entry_wedge_[i])], entry_lo_[i], entry_hi_[i]);
      for (const std::uint32_t r : level_wedges_) {
        const Run& run = runs_[r];
        if (gy < run.gy_begin || gy >= run.gy_end || qy2_low > run.free2) continue;
        std::int64_t lo = 0, hi = 0;
        scalar_interval(run, lo, hi);
        if (lo < hi) take(run, lo, hi);
      }
      flush(span0, span1, row, ahead);
      continue;
    }
    while (next < by_first_row_.size() && runs_[by_first_row_[next]].gy_begin <= gy) {
      const std::uint32_t r = by_first_row_[next++];
      active_.insert(std::upper_bound(active_.begin(), active_.end(), r), r);
    }
    std::size_t kept = 0;  // active wedges that reach past this row
    for (const std::uint32_t r : active_) {
      const Run& run = runs_[r];
      if (run.gy_end <= gy) continue;
      active_[kept++] = r;
      if (qy2_low > run.free2) continue;
      std::int64_t lo = 0, hi = 0;
      scalar_interval(run, lo, hi);
      if (lo < hi) take(run, lo, hi);
    }
    active_.resize(kept);
    flush(span0, span1, row, ahead);
  }
  return touched;
}

}  // namespace parmg
