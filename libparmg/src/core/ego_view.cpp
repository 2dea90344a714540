// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/core/ego_view.hpp"

#include <cmath>

#include <immintrin.h>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "avx512_diagnostics.hpp"
#include "parmg/core/log_odds.hpp"
#include "parmg/core/logistic.hpp"
#include "parmg/core/simd.hpp"

namespace parmg {
namespace {

// Positions are window-relative cell coordinates in 16.16 fixed point: an add per step and a
// shift give the cell, exactly alike in the scalar and the vector code.
constexpr double kOne = 65536.0;

struct ViewGeometry {
  std::int32_t side;
  std::int32_t col_base;  // ring column of the window's first column
  std::int32_t row_base;
  std::int32_t step_x;  // one column right in the image: one cell to the vehicle's right
  std::int32_t step_y;
};

inline bool Inside(std::int32_t gx, std::int32_t gy, std::int32_t side) {
  return static_cast<std::uint32_t>(gx) < static_cast<std::uint32_t>(side) &&
         static_cast<std::uint32_t>(gy) < static_cast<std::uint32_t>(side);
}

inline std::size_t SlotOf(std::int32_t gx, std::int32_t gy, const ViewGeometry& g) {
  std::int32_t cx = g.col_base + gx;
  cx -= cx >= g.side ? g.side : 0;
  std::int32_t cy = g.row_base + gy;
  cy -= cy >= g.side ? g.side : 0;
  return static_cast<std::size_t>(cy) * static_cast<std::size_t>(g.side) + static_cast<std::size_t>(cx);
}

// Columns [col_begin, size) of one output row, one cell at a time.
void RowScalar(const float* layer, const ViewGeometry& g, std::int32_t fx, std::int32_t fy, std::int64_t col_begin,
               std::int64_t size, float* dst) {
  fx += static_cast<std::int32_t>(col_begin) * g.step_x;
  fy += static_cast<std::int32_t>(col_begin) * g.step_y;
  for (std::int64_t col = col_begin; col < size; ++col, fx += g.step_x, fy += g.step_y) {
    const std::int32_t gx = fx >> 16, gy = fy >> 16;
    dst[col] = Inside(gx, gy, g.side) ? Logistic(layer[SlotOf(gx, gy, g)]) : 0.5F;
  }
}

// One block of eight cells: the window test and the gather of their log-odds.
__attribute__((target("avx2"), always_inline)) inline __m256 GatherBlock(const float* layer, const ViewGeometry& g,
                                                                         __m256i x, __m256i y, __m256& inside_ps) {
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

// Logistic(l), the scalar sequence of parmg/core/logistic.hpp lane by lane; 0.5 outside.
__attribute__((target("avx2"), always_inline)) inline __m256 LogisticBlock(__m256 l, __m256 inside_ps) {
  const __m256 one = _mm256_set1_ps(1.0F);
  const __m256 round = _mm256_set1_ps(12582912.0F);
  __m256 t = _mm256_mul_ps(l, _mm256_set1_ps(-1.44269504F));
  t = _mm256_min_ps(_mm256_max_ps(t, _mm256_set1_ps(-120.0F)), _mm256_set1_ps(120.0F));
  const __m256 n = _mm256_sub_ps(_mm256_add_ps(t, round), round);
  const __m256 f = _mm256_sub_ps(t, n);
  __m256 p = _mm256_set1_ps(kExp2Poly[0]);
  for (std::size_t i = 1; i < std::size(kExp2Poly); ++i) {
    p = _mm256_add_ps(_mm256_mul_ps(p, f), _mm256_set1_ps(kExp2Poly[i]));
  }
  const __m256i bits = _mm256_add_epi32(_mm256_castps_si256(p), _mm256_slli_epi32(_mm256_cvtps_epi32(n), 23));
  const __m256 prob = _mm256_div_ps(one, _mm256_add_ps(one, _mm256_castsi256_ps(bits)));
  return _mm256_blendv_ps(_mm256_set1_ps(0.5F), prob, inside_ps);
}

// The same as RowScalar for the first multiple-of-8 columns, eight cells per block and two
// blocks per step (both gathers in flight before either result is needed); returns the first
// column it did not do.
__attribute__((target("avx2"))) std::int64_t RowAvx2(const float* layer, const ViewGeometry& g, std::int32_t fx,
                                                     std::int32_t fy, std::int64_t size, float* dst) {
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
    _mm256_storeu_ps(dst + col, LogisticBlock(la, in_a));
    _mm256_storeu_ps(dst + col + 8, LogisticBlock(lb, in_b));
    vx = _mm256_add_epi32(vx2, step_x8);
    vy = _mm256_add_epi32(vy2, step_y8);
  }
  for (; col + 8 <= size; col += 8, vx = _mm256_add_epi32(vx, step_x8), vy = _mm256_add_epi32(vy, step_y8)) {
    __m256 in_a;
    const __m256 la = GatherBlock(layer, g, vx, vy, in_a);
    _mm256_storeu_ps(dst + col, LogisticBlock(la, in_a));
  }
  return col;
}

PARMG_AVX512_BEGIN

// The same again sixteen cells per block, for CPUs with AVX-512 (the op sequence of the scalar
// code lane by lane; this file is built with -ffp-contract=off so no multiply-add is fused).
__attribute__((target("avx512f"), always_inline)) inline __m512 GatherBlock512(const float* layer,
                                                                               const ViewGeometry& g, __m512i x,
                                                                               __m512i y, __mmask16& inside) {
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

__attribute__((target("avx512f"), always_inline)) inline __m512 LogisticBlock512(__m512 l, __mmask16 inside) {
  const __m512 one = _mm512_set1_ps(1.0F);
  const __m512 round = _mm512_set1_ps(12582912.0F);
  __m512 t = _mm512_mul_ps(l, _mm512_set1_ps(-1.44269504F));
  t = _mm512_min_ps(_mm512_max_ps(t, _mm512_set1_ps(-120.0F)), _mm512_set1_ps(120.0F));
  const __m512 n = _mm512_sub_ps(_mm512_add_ps(t, round), round);
  const __m512 f = _mm512_sub_ps(t, n);
  __m512 p = _mm512_set1_ps(kExp2Poly[0]);
  for (std::size_t i = 1; i < std::size(kExp2Poly); ++i) {
    p = _mm512_add_ps(_mm512_mul_ps(p, f), _mm512_set1_ps(kExp2Poly[i]));
  }
  const __m512i bits = _mm512_add_epi32(_mm512_castps_si512(p), _mm512_slli_epi32(_mm512_cvtps_epi32(n), 23));
  const __m512 prob = _mm512_div_ps(one, _mm512_add_ps(one, _mm512_castsi512_ps(bits)));
  return _mm512_mask_blend_ps(inside, _mm512_set1_ps(0.5F), prob);
}

__attribute__((target("avx512f"))) std::int64_t RowAvx512(const float* layer, const ViewGeometry& g, std::int32_t fx,
                                                          std::int32_t fy, std::int64_t size, float* dst) {
  const __m512i lanes = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i step_x16 = _mm512_set1_epi32(16 * g.step_x);
  const __m512i step_y16 = _mm512_set1_epi32(16 * g.step_y);
  __m512i vx = _mm512_add_epi32(_mm512_set1_epi32(fx), _mm512_mullo_epi32(lanes, _mm512_set1_epi32(g.step_x)));
  __m512i vy = _mm512_add_epi32(_mm512_set1_epi32(fy), _mm512_mullo_epi32(lanes, _mm512_set1_epi32(g.step_y)));
  std::int64_t col = 0;
  for (; col + 32 <= size; col += 32) {
    const __m512i vx2 = _mm512_add_epi32(vx, step_x16), vy2 = _mm512_add_epi32(vy, step_y16);
    __mmask16 in_a, in_b;
    const __m512 la = GatherBlock512(layer, g, vx, vy, in_a);
    const __m512 lb = GatherBlock512(layer, g, vx2, vy2, in_b);
    _mm512_storeu_ps(dst + col, LogisticBlock512(la, in_a));
    _mm512_storeu_ps(dst + col + 16, LogisticBlock512(lb, in_b));
    vx = _mm512_add_epi32(vx2, step_x16);
    vy = _mm512_add_epi32(vy2, step_y16);
  }
  for (; col + 16 <= size; col += 16, vx = _mm512_add_epi32(vx, step_x16), vy = _mm512_add_epi32(vy, step_y16)) {
    __mmask16 in_a;
    const __m512 la = GatherBlock512(layer, g, vx, vy, in_a);
    _mm512_storeu_ps(dst + col, LogisticBlock512(la, in_a));
  }
  return col;
}

// The dynamic overlay sixteen marks at a time: the same exact hit test (a view cell shows a mark
// iff its fixed-point sample falls in the mark's cell), candidates from a float estimate with a
// wider reach (0.86 cells: still at most 2 x 2), the marks written by scatter (no two marks
// share a view cell). Returns how many slots it did (a multiple of 16).
struct OverlayGeometry {
  double rx, ry, cos_yaw, sin_yaw, centre;
  std::int64_t size_cells;
};

__attribute__((target("avx512f"))) std::size_t OverlayAvx512(const std::uint32_t* slots, std::size_t count,
                                                             const float* dynamic_layer, const float* static_layer,
                                                             const ViewGeometry& g, const OverlayGeometry& o,
                                                             const std::int32_t* row_fx, const std::int32_t* row_fy,
                                                             float* out) {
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
  std::size_t i = 0;
  for (; i + 16 <= count; i += 16) {
    const __m512i slot = _mm512_loadu_si512(slots + i);
    const __m512 d = _mm512_i32gather_ps(slot, dynamic_layer, 4);
    const __m512 st = _mm512_i32gather_ps(slot, static_layer, 4);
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
    const __m512 value = LogisticBlock512(d, shown);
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

PARMG_AVX512_END

}  // namespace

void RenderEgoView(const ScrollingLayers& layers, double reference_x_m, double reference_y_m, double yaw_rad,
                   std::int64_t size_cells, EgoGrid& out) {
  if (size_cells < 1 || size_cells > kMaxEgoViewCells || layers.side_cells() >= 16384) {
    throw std::invalid_argument("ego view: " + std::to_string(size_cells) + " cells in a window of " +
                                std::to_string(layers.side_cells()) + " (at most " + std::to_string(kMaxEgoViewCells) +
                                " in one below 16384)");
  }
  if (layers.deferred_decay() != 1.0F) {
    throw std::logic_error("RenderEgoView: the dynamic layer's decay is deferred; apply it first");
  }
  const double res = layers.resolution_m();
  out.size_cells = size_cells;
  out.resolution_m = res;
  out.reference_x_m = reference_x_m;
  out.reference_y_m = reference_y_m;
  out.yaw_rad = yaw_rad;
  out.probability.resize(static_cast<std::size_t>(size_cells * size_cells));

  const std::int64_t side = layers.side_cells();
  const float* st = layers.static_layer();
  const float* dy_layer = layers.dynamic_layer();
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  const double centre = static_cast<double>(size_cells - 1) / 2.0;
  const double rx = reference_x_m / res - static_cast<double>(layers.origin_x());
  const double ry = reference_y_m / res - static_cast<double>(layers.origin_y());
  ViewGeometry g{static_cast<std::int32_t>(side), static_cast<std::int32_t>(PositiveMod(layers.origin_x(), side)),
                 static_cast<std::int32_t>(PositiveMod(layers.origin_y(), side)),
                 static_cast<std::int32_t>(std::lround(s * kOne)), static_cast<std::int32_t>(std::lround(-c * kOne))};
  // Fixed-point position of output cell (row, 0); far outside the window it is clamped, which
  // keeps the arithmetic in range and the cells unknown.
  auto row_start = [&](std::int64_t row, std::int32_t& fx, std::int32_t& fy) {
    const double fwd = centre - static_cast<double>(row);  // ego-frame forward of (row, 0)
    const double left = centre;                            // and its left
    const double limit = 16384.0 * kOne;
    fx = static_cast<std::int32_t>(std::llround(std::clamp((rx + c * fwd - s * left) * kOne, -limit, limit)));
    fy = static_cast<std::int32_t>(std::llround(std::clamp((ry + s * fwd + c * left) * kOne, -limit, limit)));
  };
  // 1. The static layer, the bulk of the work: one read per output cell.
  const bool avx2 = UseAvx2();
  const bool avx512 = UseAvx512();
  thread_local std::vector<std::int32_t> row_fx, row_fy;  // row starts, reused by the overlay
  row_fx.resize(static_cast<std::size_t>(size_cells));
  row_fy.resize(static_cast<std::size_t>(size_cells));
  for (std::int64_t row = 0; row < size_cells; ++row) {
    std::int32_t& fx = row_fx[static_cast<std::size_t>(row)];
    std::int32_t& fy = row_fy[static_cast<std::size_t>(row)];
    row_start(row, fx, fy);
    float* dst = out.probability.data() + row * size_cells;
    const std::int64_t done = avx512 ? RowAvx512(st, g, fx, fy, size_cells, dst)
                              : avx2 ? RowAvx2(st, g, fx, fy, size_cells, dst)
                                     : 0;
    RowScalar(st, g, fx, fy, done, size_cells, dst);
  }
  // 2. Dynamic marks over it: few cells, each mapped back to the output cells that sample it.
  //    A dynamic mark shows where it exceeds the static value; unmarked cells (0) hide nothing.
  const auto& slots = layers.active_dynamic_slots();
  const std::size_t vector_done = avx512 ? OverlayAvx512(slots.data(), slots.size(), dy_layer, st, g,
                                                         OverlayGeometry{rx, ry, c, s, centre, size_cells},
                                                         row_fx.data(), row_fy.data(), out.probability.data())
                                         : 0;
  for (std::size_t i = vector_done; i < slots.size(); ++i) {
    const std::uint32_t slot = slots[i];
    if (i + 16 < slots.size()) {  // scattered over both layers: ask for them well ahead
      __builtin_prefetch(dy_layer + slots[i + 16]);
      __builtin_prefetch(st + slots[i + 16]);
    }
    const float d = dy_layer[slot];
    if (!(d > 0.0F) || !(d > st[slot])) continue;
    const std::uint32_t ring_y = slot / static_cast<std::uint32_t>(side);
    auto gx = static_cast<std::int32_t>(slot - ring_y * static_cast<std::uint32_t>(side)) - g.col_base;
    auto gy = static_cast<std::int32_t>(ring_y) - g.row_base;
    gx += gx < 0 ? g.side : 0;
    gy += gy < 0 ? g.side : 0;
    const double dxw = static_cast<double>(gx) + 0.5 - rx, dyw = static_cast<double>(gy) + 0.5 - ry;
    const double row_c = centre - (c * dxw + s * dyw);  // output cell of the world cell's centre
    const double col_c = centre - (-s * dxw + c * dyw);
    // Output cells sample points on a unit lattice; those inside the world cell lie within
    // √2/2 of its centre (a unit square turned any way fits in that disc), give or take the
    // fixed-point steps' drift along a row (< 2^-17 cells per step per axis: < 0.125 cells over
    // kMaxEgoViewCells): 0.85 covers both and still spans at most 2 x 2 cells.
    constexpr double kReach = 0.85;
    constexpr std::int64_t kOffset = 1 << 20;  // makes truncation a floor for the clamped range
    auto ceil_of = [](double x) { return kOffset - static_cast<std::int64_t>(kOffset - x); };
    auto floor_of = [](double x) { return static_cast<std::int64_t>(x + kOffset) - kOffset; };
    const std::int64_t r0 = std::max<std::int64_t>(0, ceil_of(row_c - kReach));
    const std::int64_t r1 = std::min<std::int64_t>(size_cells - 1, floor_of(row_c + kReach));
    const std::int64_t c0 = std::max<std::int64_t>(0, ceil_of(col_c - kReach));
    const std::int64_t c1 = std::min<std::int64_t>(size_cells - 1, floor_of(col_c + kReach));
    const float shown = Logistic(d);
    for (std::int64_t row = r0; row <= r1; ++row) {
      const std::int32_t fx0 = row_fx[static_cast<std::size_t>(row)], fy0 = row_fy[static_cast<std::size_t>(row)];
      float* out_row = out.probability.data() + row * size_cells;
      std::int32_t fx = fx0 + static_cast<std::int32_t>(c0) * g.step_x;
      std::int32_t fy = fy0 + static_cast<std::int32_t>(c0) * g.step_y;
      for (std::int64_t col = c0; col <= c1; ++col, fx += g.step_x, fy += g.step_y) {
        // Written either way (its own value or the mark): hits are unpredictable, a branch costs more.
        const bool hit = (fx >> 16) == gx && (fy >> 16) == gy;
        out_row[col] = hit ? shown : out_row[col];
      }
    }
  }
}

}  // namespace parmg

namespace parmg {

void TwoSliceCells(const EgoGrid& view, float occupied_z_m, const CellStateThresholds& thresholds,
                   std::vector<SlicePoint>& out) {
  out.clear();
  const double centre = static_cast<double>(view.size_cells - 1) / 2.0;
  for (std::int64_t row = 0; row < view.size_cells; ++row) {
    for (std::int64_t col = 0; col < view.size_cells; ++col) {
      const float p = view.at(row, col);
      const bool occupied = p > thresholds.occupied_above;
      if (!occupied && !(p < thresholds.empty_below)) continue;
      out.push_back(SlicePoint{static_cast<float>((centre - static_cast<double>(row)) * view.resolution_m),
                               static_cast<float>((centre - static_cast<double>(col)) * view.resolution_m),
                               occupied ? occupied_z_m : 0.0F, p});
    }
  }
}

}  // namespace parmg

namespace parmg {

void TwoSliceWorldCells(const ScrollingLayers& layers, float occupied_z_m, const CellStateThresholds& thresholds,
                        std::vector<SlicePoint>& out) {
  out.clear();
  const double res = layers.resolution_m();
  const std::int64_t side = layers.side_cells();
  for (std::int64_t gy = layers.origin_y(); gy < layers.origin_y() + side; ++gy) {
    for (std::int64_t gx = layers.origin_x(); gx < layers.origin_x() + side; ++gx) {
      const std::size_t slot = layers.Slot(gx, gy);
      const float s = layers.static_layer()[slot], d = layers.dynamic_layer()[slot];
      const float l = d > s && d > 0.0F ? d : s;
      if (l == 0.0F) continue;
      const float p = Logistic(l);
      const bool occupied = p > thresholds.occupied_above;
      if (!occupied && !(p < thresholds.empty_below)) continue;
      out.push_back(SlicePoint{static_cast<float>((static_cast<double>(gx) + 0.5) * res),
                               static_cast<float>((static_cast<double>(gy) + 0.5) * res),
                               occupied ? occupied_z_m : 0.0F, p});
    }
  }
}

}  // namespace parmg
