// SPDX-License-Identifier: BSD-3-Clause
// The AVX-512 (F, DQ) kernels (this file is compiled with -mavx512f -mavx512dq and runs only where
// the CPU has both; see kernels.hpp for what it may include). Sixteen lanes per step, each lane
// the scalar twin's float operations in scalar.cpp's order.
#include <immintrin.h>

#include "fast_atan.hpp"
#include "kernels.hpp"
#include "parmg/core/rules.hpp"

// GCC 12's AVX-512 headers pass an "undefined" vector to every unmasked intrinsic, which its own
// -Wmaybe-uninitialized then reports (GCC bug 105593). The warning says nothing about our code.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

namespace parmg::kernels {
namespace {

constexpr std::size_t kAtanTerms = sizeof(detail::kAtanPoly) / sizeof(detail::kAtanPoly[0]);
constexpr std::size_t kExp2Terms = sizeof(kExp2Poly) / sizeof(kExp2Poly[0]);

// detail::FastAtan2, lane by lane.
inline __m512 FastAtan2(__m512 y, __m512 x) {
  const __m512 sign = _mm512_set1_ps(-0.0F), zero = _mm512_setzero_ps();
  const __m512 ax = _mm512_andnot_ps(sign, x), ay = _mm512_andnot_ps(sign, y);
  const __mmask16 x_wider = _mm512_cmp_ps_mask(ax, ay, _CMP_GT_OQ);
  const __m512 hi = _mm512_mask_blend_ps(x_wider, ay, ax), lo = _mm512_mask_blend_ps(x_wider, ax, ay);
  const __m512 t = _mm512_div_ps(lo, hi);
  const __m512 t2 = _mm512_mul_ps(t, t);
  __m512 p = _mm512_set1_ps(detail::kAtanPoly[0]);
  for (std::size_t i = 1; i < kAtanTerms; ++i)
    p = _mm512_add_ps(_mm512_mul_ps(p, t2), _mm512_set1_ps(detail::kAtanPoly[i]));
  __m512 a = _mm512_mul_ps(p, t);
  a = _mm512_mask_sub_ps(a, _mm512_cmp_ps_mask(ay, ax, _CMP_GT_OQ), _mm512_set1_ps(detail::kHalfPi), a);
  a = _mm512_mask_sub_ps(a, _mm512_cmp_ps_mask(x, zero, _CMP_LT_OQ), _mm512_set1_ps(detail::kPi), a);
  a = _mm512_mask_xor_ps(a, _mm512_cmp_ps_mask(y, zero, _CMP_LT_OQ), a, sign);
  return _mm512_mask_mov_ps(a, _mm512_cmp_ps_mask(hi, zero, _CMP_EQ_OQ), zero);
}

// Logistic (rules.hpp), lane by lane; 0.5 outside.
inline __m512 Logistic(__m512 l, __mmask16 inside) {
  const __m512 one = _mm512_set1_ps(1.0F);
  const __m512 round = _mm512_set1_ps(kRoundToNearest);
  __m512 t = _mm512_mul_ps(l, _mm512_set1_ps(-kLog2e));
  t = _mm512_min_ps(_mm512_max_ps(t, _mm512_set1_ps(-kLogisticTMax)), _mm512_set1_ps(kLogisticTMax));
  const __m512 n = _mm512_sub_ps(_mm512_add_ps(t, round), round);
  const __m512 f = _mm512_sub_ps(t, n);
  __m512 p = _mm512_set1_ps(kExp2Poly[0]);
  for (std::size_t i = 1; i < kExp2Terms; ++i) p = _mm512_add_ps(_mm512_mul_ps(p, f), _mm512_set1_ps(kExp2Poly[i]));
  const __m512i bits = _mm512_add_epi32(_mm512_castps_si512(p), _mm512_slli_epi32(_mm512_cvtps_epi32(n), 23));
  const __m512 prob = _mm512_div_ps(one, _mm512_add_ps(one, _mm512_castsi512_ps(bits)));
  return _mm512_mask_blend_ps(inside, _mm512_set1_ps(0.5F), prob);
}

template <bool kTest>
std::size_t FreeCells(const FreeRow& a, std::int64_t c0, std::int64_t c1) {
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

void SetReaches(float* free2, float* los2, std::int64_t c0, std::int64_t c1, float free2_value, float los2_value) {
  const __m512 f = _mm512_set1_ps(free2_value), l = _mm512_set1_ps(los2_value);
  for (std::int64_t c = c0; c < c1; c += 16) {
    const std::int64_t n = c1 - c;
    const auto mask = static_cast<__mmask16>(n >= 16 ? 0xFFFF : (1U << n) - 1U);
    _mm512_mask_storeu_ps(free2 + c, mask, f);
    _mm512_mask_storeu_ps(los2 + c, mask, l);
  }
}

std::size_t SampleSpans(const PatchRow& p, const PatchSpan* spans, std::size_t count, std::int32_t* hit_span,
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
    const __m512 a = FastAtan2(v, u);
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

inline __m512 GatherBlock(const float* layer, const ViewGeometry& g, __m512i x, __m512i y, __mmask16& inside) {
  const __m512i side = _mm512_set1_epi32(g.side);
  const __m512i gx = _mm512_srai_epi32(x, 16);
  const __m512i gy = _mm512_srai_epi32(y, 16);
  inside = _mm512_cmplt_epu32_mask(gx, side) & _mm512_cmplt_epu32_mask(gy, side);
  __m512i cx = _mm512_add_epi32(_mm512_set1_epi32(g.col_base), gx);
  cx = _mm512_mask_sub_epi32(cx, _mm512_cmpge_epi32_mask(cx, side), cx, side);
  __m512i cy = _mm512_add_epi32(_mm512_set1_epi32(g.row_base), gy);
  cy = _mm512_mask_sub_epi32(cy, _mm512_cmpge_epi32_mask(cy, side), cy, side);
  const __m512i slot = _mm512_add_epi32(_mm512_mullo_epi32(cy, side), cx);
  return _mm512_mask_i32gather_ps(_mm512_setzero_ps(), inside, slot, layer, 4);
}

std::int64_t ViewRow(const float* layer, const ViewGeometry& g, std::int32_t fx, std::int32_t fy, std::int64_t size,
                     float* dst) {
  const __m512i lanes = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i step_x16 = _mm512_set1_epi32(16 * g.step_x);
  const __m512i step_y16 = _mm512_set1_epi32(16 * g.step_y);
  __m512i vx = _mm512_add_epi32(_mm512_set1_epi32(fx), _mm512_mullo_epi32(lanes, _mm512_set1_epi32(g.step_x)));
  __m512i vy = _mm512_add_epi32(_mm512_set1_epi32(fy), _mm512_mullo_epi32(lanes, _mm512_set1_epi32(g.step_y)));
  std::int64_t col = 0;
  for (; col + 32 <= size; col += 32) {
    const __m512i vx2 = _mm512_add_epi32(vx, step_x16), vy2 = _mm512_add_epi32(vy, step_y16);
    __mmask16 in_a, in_b;
    const __m512 la = GatherBlock(layer, g, vx, vy, in_a);
    const __m512 lb = GatherBlock(layer, g, vx2, vy2, in_b);
    _mm512_storeu_ps(dst + col, Logistic(la, in_a));
    _mm512_storeu_ps(dst + col + 16, Logistic(lb, in_b));
    vx = _mm512_add_epi32(vx2, step_x16);
    vy = _mm512_add_epi32(vy2, step_y16);
  }
  for (; col + 16 <= size; col += 16, vx = _mm512_add_epi32(vx, step_x16), vy = _mm512_add_epi32(vy, step_y16)) {
    __mmask16 in_a;
    const __m512 la = GatherBlock(layer, g, vx, vy, in_a);
    _mm512_storeu_ps(dst + col, Logistic(la, in_a));
  }
  return col;
}

// The dynamic overlay sixteen marks at a time: the same exact hit test (a view cell shows a mark
// iff its fixed-point sample falls in the mark's cell), candidates from a float estimate with a
// wider reach (0.86 cells: still at most 2 x 2), the marks written by scatter (no two marks
// share a view cell). Returns how many slots it did (a multiple of 16).

std::size_t Overlay(const std::uint32_t* slots, std::size_t begin, std::size_t count, const float* dynamic_layer,
                    const float* static_layer, const ViewGeometry& g, const OverlayGeometry& o,
                    const std::int32_t* row_fx, const std::int32_t* row_fy, float* out) {
  const __m512i side = _mm512_set1_epi32(g.side), one = _mm512_set1_epi32(1);
  const __m512 inv_side = _mm512_set1_ps(1.0F / static_cast<float>(g.side));
  const __m512 c = _mm512_set1_ps(static_cast<float>(o.cos_yaw)), s = _mm512_set1_ps(static_cast<float>(o.sin_yaw));
  const __m512 centre = _mm512_set1_ps(static_cast<float>(o.centre));
  const __m512 off_x = _mm512_set1_ps(static_cast<float>(0.5 - o.rx)),
               off_y = _mm512_set1_ps(static_cast<float>(0.5 - o.ry));
  const __m512 reach = _mm512_set1_ps(0.86F), zero = _mm512_setzero_ps();
  const __m512i size = _mm512_set1_epi32(static_cast<std::int32_t>(o.size_cells));
  const __m512i step_x = _mm512_set1_epi32(g.step_x), step_y = _mm512_set1_epi32(g.step_y);
  constexpr int kCeil = _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC;
  std::size_t i = begin;
  for (; i + 16 <= count; i += 16) {
    const __m512i slot = _mm512_loadu_si512(slots + i);
    const __m512 d = _mm512_i32gather_ps(slot, dynamic_layer, 4);
    const __m512 st = _mm512_i32gather_ps(slot, static_layer, 4);
    // DynamicShows (rules.hpp): d > 0 and d > static.
    const __mmask16 shown = _mm512_cmp_ps_mask(d, zero, _CMP_GT_OQ) & _mm512_cmp_ps_mask(d, st, _CMP_GT_OQ);
    if (shown == 0) continue;
    // Ring row and column of the slot: a float quotient, corrected to the exact one.
    __m512i q =
        _mm512_cvttps_epi32(_mm512_mul_ps(_mm512_add_ps(_mm512_cvtepi32_ps(slot), _mm512_set1_ps(0.5F)), inv_side));
    __m512i r = _mm512_sub_epi32(slot, _mm512_mullo_epi32(q, side));
    const __mmask16 under = _mm512_cmplt_epi32_mask(r, _mm512_setzero_si512());
    q = _mm512_mask_sub_epi32(q, under, q, one);
    r = _mm512_mask_add_epi32(r, under, r, side);
    const __mmask16 over = _mm512_cmpge_epi32_mask(r, side);
    q = _mm512_mask_add_epi32(q, over, q, one);
    r = _mm512_mask_sub_epi32(r, over, r, side);
    __m512i gx = _mm512_sub_epi32(r, _mm512_set1_epi32(g.col_base));
    gx = _mm512_mask_add_epi32(gx, _mm512_cmplt_epi32_mask(gx, _mm512_setzero_si512()), gx, side);
    __m512i gy = _mm512_sub_epi32(q, _mm512_set1_epi32(g.row_base));
    gy = _mm512_mask_add_epi32(gy, _mm512_cmplt_epi32_mask(gy, _mm512_setzero_si512()), gy, side);
    const __m512 dxw = _mm512_add_ps(_mm512_cvtepi32_ps(gx), off_x), dyw = _mm512_add_ps(_mm512_cvtepi32_ps(gy), off_y);
    const __m512 row_c = _mm512_sub_ps(centre, _mm512_add_ps(_mm512_mul_ps(c, dxw), _mm512_mul_ps(s, dyw)));
    const __m512 col_c = _mm512_sub_ps(centre, _mm512_sub_ps(_mm512_mul_ps(c, dyw), _mm512_mul_ps(s, dxw)));
    const __m512i r0 = _mm512_cvtps_epi32(_mm512_roundscale_ps(_mm512_sub_ps(row_c, reach), kCeil));
    const __m512i c0 = _mm512_cvtps_epi32(_mm512_roundscale_ps(_mm512_sub_ps(col_c, reach), kCeil));
    const __m512 row_hi = _mm512_add_ps(row_c, reach), col_hi = _mm512_add_ps(col_c, reach);
    const __m512 value = Logistic(d, shown);
    for (int dr = 0; dr < 2; ++dr) {
      const __m512i row = _mm512_add_epi32(r0, _mm512_set1_epi32(dr));
      const __mmask16 row_ok = shown & _mm512_cmpge_epi32_mask(row, _mm512_setzero_si512()) &
                               _mm512_cmplt_epi32_mask(row, size) &
                               _mm512_cmp_ps_mask(_mm512_cvtepi32_ps(row), row_hi, _CMP_LE_OQ);
      if (row_ok == 0) continue;
      const __m512i fx0 = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), row_ok, row, row_fx, 4);
      const __m512i fy0 = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), row_ok, row, row_fy, 4);
      for (int dc = 0; dc < 2; ++dc) {
        const __m512i col = _mm512_add_epi32(c0, _mm512_set1_epi32(dc));
        const __mmask16 ok = row_ok & _mm512_cmpge_epi32_mask(col, _mm512_setzero_si512()) &
                             _mm512_cmplt_epi32_mask(col, size) &
                             _mm512_cmp_ps_mask(_mm512_cvtepi32_ps(col), col_hi, _CMP_LE_OQ);
        if (ok == 0) continue;
        const __m512i fx = _mm512_add_epi32(fx0, _mm512_mullo_epi32(col, step_x));
        const __m512i fy = _mm512_add_epi32(fy0, _mm512_mullo_epi32(col, step_y));
        const __mmask16 hit = ok & _mm512_cmpeq_epi32_mask(_mm512_srai_epi32(fx, 16), gx) &
                              _mm512_cmpeq_epi32_mask(_mm512_srai_epi32(fy, 16), gy);
        const __m512i index = _mm512_add_epi32(_mm512_mullo_epi32(row, size), col);
        _mm512_mask_i32scatter_ps(out, hit, index, value, 4);
      }
    }
  }
  return i;
}

// RowIntervals eight wedges at a time: the scalar twin's double operations lane by lane (floor
// and ceil are exact either way), so the same integers come out, compressed in wedge order.
std::size_t RowIntervals(const WedgeRows& w, const RowQuery& q, std::int64_t* lo_out, std::int64_t* hi_out,
                         std::int64_t* wedge_out) {
  const __m512i gyv = _mm512_set1_epi64(q.gy);
  const __m512d qyv = _mm512_set1_pd(q.qy), sxc = _mm512_set1_pd(q.sx_cells), one = _mm512_set1_pd(1.0);
  const __m512d win_lo = _mm512_set1_pd(q.win_lo), win_hi = _mm512_set1_pd(q.win_hi);
  const __m512d crossing_lo = _mm512_set1_pd(q.win_lo - 1.0), crossing_hi = _mm512_set1_pd(q.win_hi + 1.0);
  const __m512i lanes = _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 6, 7);
  constexpr int kFloor = _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC;
  constexpr int kCeil = _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC;
  std::size_t n = 0;
  for (std::size_t b = 0; b < w.blocks; ++b) {
    const std::size_t i = 8 * b;
    __mmask8 m = w.valid[b];
    if (m == 0) continue;
    m &= _mm512_cmpge_epi64_mask(gyv, _mm512_loadu_si512(w.gy_begin + i));
    m &= _mm512_cmplt_epi64_mask(gyv, _mm512_loadu_si512(w.gy_end + i));
    const __m512d free2 = _mm512_loadu_pd(w.free2 + i);
    m &= _mm512_cmp_pd_mask(_mm512_set1_pd(q.qy2_low), free2, _CMP_LE_OQ);
    if (m == 0) continue;
    // CrossingCells: slope·qy + sx_cells clamped to one cell outside the window.
    const __m512d y0 = _mm512_min_pd(
        _mm512_max_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_loadu_pd(w.start_slope + i), qyv), sxc), crossing_lo),
        crossing_hi);
    const __m512d y1 = _mm512_min_pd(
        _mm512_max_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_loadu_pd(w.end_slope + i), qyv), sxc), crossing_lo),
        crossing_hi);
    const __m512d after0 = _mm512_add_pd(_mm512_roundscale_pd(y0, kFloor), one);
    const __m512d after1 = _mm512_add_pd(_mm512_roundscale_pd(y1, kFloor), one);
    const __m512d ceil0 = _mm512_roundscale_pd(y0, kCeil), ceil1 = _mm512_roundscale_pd(y1, kCeil);
    const __mmask8 start_hi = w.start_bounds_hi[b], end_lo = w.end_bounds_lo[b];
    __m512d lo = _mm512_mask_max_pd(win_lo, static_cast<__mmask8>(~start_hi), win_lo, ceil0);
    __m512d hi = _mm512_mask_min_pd(win_hi, start_hi, win_hi, after0);
    lo = _mm512_mask_max_pd(lo, end_lo, lo, after1);
    hi = _mm512_mask_min_pd(hi, static_cast<__mmask8>(~end_lo), hi, ceil1);
    const __mmask8 long_ones = m & _mm512_cmp_pd_mask(_mm512_sub_pd(hi, lo), _mm512_set1_pd(24.0), _CMP_GT_OQ);
    if (long_ones != 0) {
      const __m512d half = _mm512_add_pd(
          _mm512_sqrt_pd(_mm512_add_pd(_mm512_max_pd(_mm512_sub_pd(free2, _mm512_set1_pd(q.qy2)), _mm512_setzero_pd()),
                                       _mm512_mul_pd(_mm512_set1_pd(1e-6), free2))),
          _mm512_set1_pd(1e-3 * q.res));
      const __m512d scaled = _mm512_mul_pd(half, _mm512_set1_pd(q.inv_res));
      const __m512d disc_lo =
          _mm512_roundscale_pd(_mm512_add_pd(_mm512_sub_pd(_mm512_setzero_pd(), scaled), sxc), kCeil);
      const __m512d disc_hi = _mm512_add_pd(_mm512_roundscale_pd(_mm512_add_pd(scaled, sxc), kFloor), one);
      lo = _mm512_mask_max_pd(lo, long_ones, lo, disc_lo);
      hi = _mm512_mask_min_pd(hi, long_ones, hi, disc_hi);
    }
    m &= _mm512_cmp_pd_mask(lo, hi, _CMP_LT_OQ);
    if (m == 0) continue;
    const __m512i wedge = _mm512_add_epi64(lanes, _mm512_set1_epi64(static_cast<std::int64_t>(i)));
    // Compressed in registers, stored whole (the outputs have 8 spare slots; see SampleSpans).
    _mm512_storeu_si512(lo_out + n, _mm512_maskz_compress_epi64(m, _mm512_cvtpd_epi64(lo)));
    _mm512_storeu_si512(hi_out + n, _mm512_maskz_compress_epi64(m, _mm512_cvtpd_epi64(hi)));
    _mm512_storeu_si512(wedge_out + n, _mm512_maskz_compress_epi64(m, wedge));
    n += static_cast<std::size_t>(__builtin_popcount(m));
  }
  return n;
}

// ViewStats (scalar.cpp), sixteen cells a step; integer sums, so the order does not matter.
std::int64_t ViewStats(const std::uint32_t* records, const StatsRun& run, std::int32_t fx, std::int32_t fy,
                       std::int64_t size, RecordSums& sums) {
  const __m512i lanes = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i step_x16 = _mm512_set1_epi32(16 * run.step_x);
  const __m512i step_y16 = _mm512_set1_epi32(16 * run.step_y);
  const __m512i side = _mm512_set1_epi32(run.side);
  const __m512i offset = _mm512_set1_epi32(run.offset);
  const __m512i entropy_mask = _mm512_set1_epi32(static_cast<int>(kRecordEntropyMask));
  const __m512i one = _mm512_set1_epi32(1);
  __m512i vx = _mm512_add_epi32(_mm512_set1_epi32(fx), _mm512_mullo_epi32(lanes, _mm512_set1_epi32(run.step_x)));
  __m512i vy = _mm512_add_epi32(_mm512_set1_epi32(fy), _mm512_mullo_epi32(lanes, _mm512_set1_epi32(run.step_y)));
  __m512i entropy = _mm512_setzero_si512(), occupied = _mm512_setzero_si512(), empty = _mm512_setzero_si512();
  std::int64_t col = 0;
  while (col + 16 <= size) {
    // Up to four steps into 32-bit entropy lanes (4 · 2^30 fits), then widened into 64-bit ones.
    __m512i e32 = _mm512_setzero_si512();
    for (int k = 0; k < 4 && col + 16 <= size; ++k, col += 16) {
      const __m512i slot = _mm512_add_epi32(
          _mm512_add_epi32(_mm512_mullo_epi32(_mm512_srai_epi32(vy, 16), side), _mm512_srai_epi32(vx, 16)), offset);
      const __m512i r = _mm512_i32gather_epi32(slot, records, 4);
      e32 = _mm512_add_epi32(e32, _mm512_and_si512(r, entropy_mask));
      occupied = _mm512_add_epi32(occupied, _mm512_and_si512(_mm512_srli_epi32(r, kRecordOccupiedShift), one));
      empty = _mm512_add_epi32(empty, _mm512_srli_epi32(r, kRecordEmptyShift));
      vx = _mm512_add_epi32(vx, step_x16);
      vy = _mm512_add_epi32(vy, step_y16);
    }
    entropy = _mm512_add_epi64(
        entropy, _mm512_add_epi64(_mm512_cvtepu32_epi64(_mm512_castsi512_si256(e32)),
                                  _mm512_cvtepu32_epi64(_mm512_castsi512_si256(_mm512_shuffle_i64x2(e32, e32, 0xEE)))));
  }
  // Lane sums through memory (GCC 12's _mm512_reduce_add_* trip -Wuninitialized).
  alignas(64) std::uint64_t lanes_e[8];
  alignas(64) std::uint32_t lanes_o[16], lanes_m[16];
  _mm512_store_si512(lanes_e, entropy);
  _mm512_store_si512(lanes_o, occupied);
  _mm512_store_si512(lanes_m, empty);
  for (int i = 0; i < 8; ++i) sums.entropy += lanes_e[i];
  for (int i = 0; i < 16; ++i) sums.occupied += lanes_o[i], sums.empty += lanes_m[i];
  return col;
}

}  // namespace

// The evidential free cells are AVX2's (no AVX-512 twin was measured: docs/architecture.md).
const Table kAvx512 = {"avx512",
                       FreeCells<false>,
                       FreeCells<true>,
                       FreeCellsEvidenceClippedAvx2,
                       FreeCellsEvidenceTestedAvx2,
                       SetReaches,
                       RowIntervals,
                       SampleSpans,
                       ViewRow,
                       Overlay,
                       ViewStats};

}  // namespace parmg::kernels
