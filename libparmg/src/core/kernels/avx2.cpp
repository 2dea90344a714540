// SPDX-License-Identifier: BSD-3-Clause
// The AVX2 kernels (this file is compiled with -mavx2 and runs only where the CPU has it; see
// kernels.hpp for what it may include). Eight lanes per step, each lane the scalar twin's float
// operations in scalar.cpp's order, branches as blends.
#include <immintrin.h>

#include "fast_atan.hpp"
#include "kernels.hpp"
#include "parmg/core/rules.hpp"

namespace parmg::kernels {
namespace {

constexpr std::size_t kAtanTerms = sizeof(detail::kAtanPoly) / sizeof(detail::kAtanPoly[0]);
constexpr std::size_t kExp2Terms = sizeof(kExp2Poly) / sizeof(kExp2Poly[0]);

// detail::FastAtan2, lane by lane.
inline __m256 FastAtan2(__m256 y, __m256 x) {
  const __m256 sign = _mm256_set1_ps(-0.0F), zero = _mm256_setzero_ps();
  const __m256 ax = _mm256_andnot_ps(sign, x), ay = _mm256_andnot_ps(sign, y);
  const __m256 x_wider = _mm256_cmp_ps(ax, ay, _CMP_GT_OQ);
  const __m256 hi = _mm256_blendv_ps(ay, ax, x_wider), lo = _mm256_blendv_ps(ax, ay, x_wider);
  const __m256 t = _mm256_div_ps(lo, hi);
  const __m256 t2 = _mm256_mul_ps(t, t);
  __m256 p = _mm256_set1_ps(detail::kAtanPoly[0]);
  for (std::size_t i = 1; i < kAtanTerms; ++i)
    p = _mm256_add_ps(_mm256_mul_ps(p, t2), _mm256_set1_ps(detail::kAtanPoly[i]));
  __m256 a = _mm256_mul_ps(p, t);
  a = _mm256_blendv_ps(a, _mm256_sub_ps(_mm256_set1_ps(detail::kHalfPi), a), _mm256_cmp_ps(ay, ax, _CMP_GT_OQ));
  a = _mm256_blendv_ps(a, _mm256_sub_ps(_mm256_set1_ps(detail::kPi), a), _mm256_cmp_ps(x, zero, _CMP_LT_OQ));
  a = _mm256_blendv_ps(a, _mm256_xor_ps(a, sign), _mm256_cmp_ps(y, zero, _CMP_LT_OQ));
  return _mm256_blendv_ps(a, zero, _mm256_cmp_ps(hi, zero, _CMP_EQ_OQ));
}

// Logistic (rules.hpp), lane by lane; 0.5 outside.
inline __m256 Logistic(__m256 l, __m256 inside_ps) {
  const __m256 one = _mm256_set1_ps(1.0F);
  const __m256 round = _mm256_set1_ps(kRoundToNearest);
  __m256 t = _mm256_mul_ps(l, _mm256_set1_ps(-kLog2e));
  t = _mm256_min_ps(_mm256_max_ps(t, _mm256_set1_ps(-kLogisticTMax)), _mm256_set1_ps(kLogisticTMax));
  const __m256 n = _mm256_sub_ps(_mm256_add_ps(t, round), round);
  const __m256 f = _mm256_sub_ps(t, n);
  __m256 p = _mm256_set1_ps(kExp2Poly[0]);
  for (std::size_t i = 1; i < kExp2Terms; ++i) p = _mm256_add_ps(_mm256_mul_ps(p, f), _mm256_set1_ps(kExp2Poly[i]));
  const __m256i bits = _mm256_add_epi32(_mm256_castps_si256(p), _mm256_slli_epi32(_mm256_cvtps_epi32(n), 23));
  const __m256 prob = _mm256_div_ps(one, _mm256_add_ps(one, _mm256_castsi256_ps(bits)));
  return _mm256_blendv_ps(_mm256_set1_ps(0.5F), prob, inside_ps);
}

// Lanes past c1 or outside the free reach are masked.
template <bool kTest, bool kEvidence>
std::size_t FreeCells(const FreeRow& a, std::int64_t c0, std::int64_t c1) {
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
    if (kEvidence) {
      // AddFreeEvidence (min(0, max(lo, x + v))) on the cell where it was never hit; where it was,
      // on the free layer, then EvidentialLogOdds: clamp(O + d·F). The hit lanes' layers are
      // read only if the vector has one; eight free cells take plain loads and stores.
      const std::int64_t i = c + a.offset;
      const __m256 zero = _mm256_setzero_ps();
      const bool whole = bits == 0xFF;
      const __m256 old_cell = whole ? _mm256_loadu_ps(cells) : _mm256_maskload_ps(cells, store);
      __m256 shown = _mm256_min_ps(zero, _mm256_max_ps(lo, _mm256_add_ps(old_cell, v)));
      const __m256i hit_bytes = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(a.hit_row + i)));
      const __m256i hit = _mm256_andnot_si256(_mm256_cmpeq_epi32(hit_bytes, _mm256_setzero_si256()), store);
      if (_mm256_testz_si256(hit, hit) == 0) {
        const __m256 f =
            _mm256_min_ps(zero, _mm256_max_ps(lo, _mm256_add_ps(_mm256_maskload_ps(a.free_row + i, hit), v)));
        _mm256_maskstore_ps(a.free_row + i, hit, f);
        const __m256 evidential = _mm256_min_ps(
            hi, _mm256_max_ps(lo, _mm256_add_ps(_mm256_maskload_ps(a.occupied_row + i, hit),
                                                _mm256_mul_ps(_mm256_maskload_ps(a.discount_row + i, hit), f))));
        shown = _mm256_blendv_ps(shown, evidential, _mm256_castsi256_ps(hit));
      }
      if (whole) {
        _mm256_storeu_ps(cells, shown);
      } else {
        _mm256_maskstore_ps(cells, store, shown);
      }
    } else {
      // UpdateLogOdds: max(lo, x), min(hi, ·), the operand order of ClampLogOdds (a NaN stays).
      const __m256 updated = _mm256_min_ps(hi, _mm256_max_ps(lo, _mm256_add_ps(_mm256_maskload_ps(cells, store), v)));
      _mm256_maskstore_ps(cells, store, updated);
    }
    filled += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(bits)));
  }
  return filled;
}

void SetReaches(float* free2, float* los2, std::int64_t c0, std::int64_t c1, float free2_value, float los2_value) {
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256 f = _mm256_set1_ps(free2_value), l = _mm256_set1_ps(los2_value);
  for (std::int64_t c = c0; c < c1; c += 8) {
    const __m256i mask = _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<std::int32_t>(c1 - c)), lanes);
    _mm256_maskstore_ps(free2 + c, mask, f);
    _mm256_maskstore_ps(los2 + c, mask, l);
  }
}

// One span's cells, eight at a time.
std::size_t SampleSpan(const PatchRow& p, const PatchSpan& span, std::int32_t k, std::int32_t* hit_span,
                       std::int32_t* hit_col, float* hit_value) {
  const __m256 lanes = _mm256_setr_ps(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256 res = _mm256_set1_ps(p.resolution), qx0 = _mm256_set1_ps(span.qx0);
  const __m256 c = _mm256_set1_ps(p.cos_yaw), ns = _mm256_set1_ps(-p.sin_yaw);
  const __m256 s_qy = _mm256_set1_ps(p.sin_yaw * span.qy), c_qy = _mm256_set1_ps(p.cos_yaw * span.qy);
  const __m256 zero = _mm256_setzero_ps();
  std::size_t hits = 0;
  for (std::int32_t i0 = 0; i0 < span.n; i0 += 8) {
    const __m256 idx = _mm256_add_ps(_mm256_set1_ps(static_cast<float>(i0)), lanes);
    const __m256 qx = _mm256_add_ps(qx0, _mm256_mul_ps(idx, res));
    const __m256 u = _mm256_add_ps(_mm256_mul_ps(c, qx), s_qy);
    const __m256 v = _mm256_add_ps(_mm256_mul_ps(ns, qx), c_qy);
    const __m256 r = _mm256_sqrt_ps(_mm256_add_ps(_mm256_mul_ps(u, u), _mm256_mul_ps(v, v)));
    const __m256 a = FastAtan2(v, u);
    const __m256 fi = _mm256_mul_ps(_mm256_sub_ps(r, _mm256_set1_ps(p.range0)), _mm256_set1_ps(p.inv_range_step));
    const __m256 fj = _mm256_mul_ps(_mm256_sub_ps(a, _mm256_set1_ps(p.azimuth0)), _mm256_set1_ps(p.inv_azimuth_step));
    __m256 inside = _mm256_and_ps(_mm256_cmp_ps(fi, zero, _CMP_GE_OQ), _mm256_cmp_ps(fj, zero, _CMP_GE_OQ));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(fi, _mm256_set1_ps(p.range_bins), _CMP_LT_OQ));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(fj, _mm256_set1_ps(p.azimuth_bins), _CMP_LT_OQ));
    inside = _mm256_and_ps(inside, _mm256_cmp_ps(idx, _mm256_set1_ps(static_cast<float>(span.n)), _CMP_LT_OQ));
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
      hit_span[hits] = k;
      hit_col[hits] = i0 + lane;
      hit_value[hits++] = lane_values[lane];
    }
  }
  return hits;
}

std::size_t SampleSpans(const PatchRow& p, const PatchSpan* spans, std::size_t count, std::int32_t* hit_span,
                        std::int32_t* hit_col, float* hit_value) {
  std::size_t hits = 0;
  for (std::size_t k = 0; k < count; ++k) {
    hits += SampleSpan(p, spans[k], static_cast<std::int32_t>(k), hit_span + hits, hit_col + hits, hit_value + hits);
  }
  return hits;
}

// Eight cells: the window test and the gather of their log-odds.
inline __m256 GatherBlock(const float* layer, const ViewGeometry& g, __m256i x, __m256i y, __m256& inside_ps) {
  const __m256i side = _mm256_set1_epi32(g.side);
  const __m256i side_minus_1 = _mm256_set1_epi32(g.side - 1);
  const __m256i minus_1 = _mm256_set1_epi32(-1);
  const __m256i gx = _mm256_srai_epi32(x, 16);
  const __m256i gy = _mm256_srai_epi32(y, 16);
  const __m256i inside =
      _mm256_and_si256(_mm256_and_si256(_mm256_cmpgt_epi32(gx, minus_1), _mm256_cmpgt_epi32(side, gx)),
                       _mm256_and_si256(_mm256_cmpgt_epi32(gy, minus_1), _mm256_cmpgt_epi32(side, gy)));
  __m256i cx = _mm256_add_epi32(_mm256_set1_epi32(g.col_base), gx);
  cx = _mm256_sub_epi32(cx, _mm256_and_si256(_mm256_cmpgt_epi32(cx, side_minus_1), side));
  __m256i cy = _mm256_add_epi32(_mm256_set1_epi32(g.row_base), gy);
  cy = _mm256_sub_epi32(cy, _mm256_and_si256(_mm256_cmpgt_epi32(cy, side_minus_1), side));
  const __m256i slot = _mm256_add_epi32(_mm256_mullo_epi32(cy, side), cx);
  inside_ps = _mm256_castsi256_ps(inside);
  return _mm256_mask_i32gather_ps(_mm256_setzero_ps(), layer, slot, inside_ps, 4);
}

// The first multiple-of-8 columns, two blocks per step (both gathers in flight before either
// result is needed).
std::int64_t ViewRow(const float* layer, const ViewGeometry& g, std::int32_t fx, std::int32_t fy, std::int64_t size,
                     float* dst) {
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i step_x8 = _mm256_set1_epi32(8 * g.step_x);
  const __m256i step_y8 = _mm256_set1_epi32(8 * g.step_y);
  __m256i vx = _mm256_add_epi32(_mm256_set1_epi32(fx), _mm256_mullo_epi32(lanes, _mm256_set1_epi32(g.step_x)));
  __m256i vy = _mm256_add_epi32(_mm256_set1_epi32(fy), _mm256_mullo_epi32(lanes, _mm256_set1_epi32(g.step_y)));
  std::int64_t col = 0;
  for (; col + 16 <= size; col += 16) {
    const __m256i vx2 = _mm256_add_epi32(vx, step_x8), vy2 = _mm256_add_epi32(vy, step_y8);
    __m256 in_a, in_b;
    const __m256 la = GatherBlock(layer, g, vx, vy, in_a);
    const __m256 lb = GatherBlock(layer, g, vx2, vy2, in_b);
    _mm256_storeu_ps(dst + col, Logistic(la, in_a));
    _mm256_storeu_ps(dst + col + 8, Logistic(lb, in_b));
    vx = _mm256_add_epi32(vx2, step_x8);
    vy = _mm256_add_epi32(vy2, step_y8);
  }
  for (; col + 8 <= size; col += 8, vx = _mm256_add_epi32(vx, step_x8), vy = _mm256_add_epi32(vy, step_y8)) {
    __m256 in_a;
    const __m256 la = GatherBlock(layer, g, vx, vy, in_a);
    _mm256_storeu_ps(dst + col, Logistic(la, in_a));
  }
  return col;
}

inline std::uint64_t Sum(__m256i v) {
  alignas(32) std::uint64_t lanes[4];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), v);
  return lanes[0] + lanes[1] + lanes[2] + lanes[3];
}

// ViewStats (scalar.cpp), eight cells a step: the sums are integers, so the order does not matter.
// Entropy fields (each below 2^30) are summed in 32-bit lanes over up to four steps, then widened.
std::int64_t ViewStats(const std::uint32_t* records, const StatsRun& run, std::int32_t fx, std::int32_t fy,
                       std::int64_t size, RecordSums& sums) {
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i step_x8 = _mm256_set1_epi32(8 * run.step_x);
  const __m256i step_y8 = _mm256_set1_epi32(8 * run.step_y);
  const __m256i side = _mm256_set1_epi32(run.side);
  const __m256i offset = _mm256_set1_epi32(run.offset);
  const __m256i entropy_mask = _mm256_set1_epi32(static_cast<int>(kRecordEntropyMask));
  const __m256i one = _mm256_set1_epi32(1);
  const int* base = reinterpret_cast<const int*>(records);
  __m256i vx = _mm256_add_epi32(_mm256_set1_epi32(fx), _mm256_mullo_epi32(lanes, _mm256_set1_epi32(run.step_x)));
  __m256i vy = _mm256_add_epi32(_mm256_set1_epi32(fy), _mm256_mullo_epi32(lanes, _mm256_set1_epi32(run.step_y)));
  __m256i entropy = _mm256_setzero_si256(), occupied = _mm256_setzero_si256(), empty = _mm256_setzero_si256();
  std::int64_t col = 0;
  while (col + 8 <= size) {
    // Up to four steps into 32-bit entropy lanes (4 · 2^30 fits), then widened into 64-bit ones.
    __m256i e32 = _mm256_setzero_si256();
    for (int k = 0; k < 4 && col + 8 <= size; ++k, col += 8) {
      const __m256i slot = _mm256_add_epi32(
          _mm256_add_epi32(_mm256_mullo_epi32(_mm256_srai_epi32(vy, 16), side), _mm256_srai_epi32(vx, 16)), offset);
      const __m256i r = _mm256_i32gather_epi32(base, slot, 4);
      e32 = _mm256_add_epi32(e32, _mm256_and_si256(r, entropy_mask));
      occupied = _mm256_add_epi32(occupied, _mm256_and_si256(_mm256_srli_epi32(r, kRecordOccupiedShift), one));
      empty = _mm256_add_epi32(empty, _mm256_srli_epi32(r, kRecordEmptyShift));
      vx = _mm256_add_epi32(vx, step_x8);
      vy = _mm256_add_epi32(vy, step_y8);
    }
    entropy = _mm256_add_epi64(entropy, _mm256_add_epi64(_mm256_cvtepu32_epi64(_mm256_castsi256_si128(e32)),
                                                         _mm256_cvtepu32_epi64(_mm256_extracti128_si256(e32, 1))));
  }
  alignas(32) std::uint32_t flags[8];
  std::uint64_t occupied_sum = 0, empty_sum = 0;
  _mm256_store_si256(reinterpret_cast<__m256i*>(flags), occupied);
  for (const std::uint32_t f : flags) occupied_sum += f;
  _mm256_store_si256(reinterpret_cast<__m256i*>(flags), empty);
  for (const std::uint32_t f : flags) empty_sum += f;
  sums.entropy += Sum(entropy), sums.occupied += occupied_sum, sums.empty += empty_sum;
  return col;
}

}  // namespace

// The wedges' intervals and the dynamic overlay have no AVX2 twin (AVX2 has no 64-bit compress
// and no scatter): the scalar kernels serve.
std::size_t FreeCellsEvidenceClippedAvx2(const FreeRow& a, std::int64_t c0, std::int64_t c1) {
  return FreeCells<false, true>(a, c0, c1);
}
std::size_t FreeCellsEvidenceTestedAvx2(const FreeRow& a, std::int64_t c0, std::int64_t c1) {
  return FreeCells<true, true>(a, c0, c1);
}

const Table kAvx2 = {"avx2",
                     FreeCells<false, false>,
                     FreeCells<true, false>,
                     FreeCellsEvidenceClippedAvx2,
                     FreeCellsEvidenceTestedAvx2,
                     SetReaches,
                     RowIntervalsScalar,
                     SampleSpans,
                     ViewRow,
                     OverlayScalar,
                     ViewStats};

}  // namespace parmg::kernels
