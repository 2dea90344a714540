// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/core/scrolling_layers.hpp"

#include "parmg/core/rules.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>

#include <sys/mman.h>

namespace parmg {

namespace {
constexpr std::size_t kHugePage = std::size_t{2} << 20;
}  // namespace

void* AllocateLayerMemory(std::size_t bytes) {
  if (bytes < kHugePage) return ::operator new(bytes);
  const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  void* p = std::aligned_alloc(kHugePage, rounded);
  if (p == nullptr) throw std::bad_alloc();
  (void)madvise(p, rounded, MADV_HUGEPAGE);  // a hint: without it (or THP off) pages are 4 KiB
  return p;
}

void FreeLayerMemory(void* p, std::size_t bytes) noexcept {
  if (bytes < kHugePage) {
    ::operator delete(p);
  } else {
    std::free(p);
  }
}

ScrollingLayers::ScrollingLayers(double resolution_m, std::int64_t side_cells)
    : resolution_m_(resolution_m),
      side_(side_cells),
      origin_x_(-side_cells / 2),
      origin_y_(-side_cells / 2),
      static_(static_cast<std::size_t>(side_cells * side_cells), 0.0F),
      dynamic_(static_cast<std::size_t>(side_cells * side_cells), 0.0F),
      active_flag_(static_cast<std::size_t>(side_cells * side_cells), 0) {}

std::size_t ScrollingLayers::BytesFor(std::int64_t side_cells, bool evidential) {
  const auto cells = static_cast<std::size_t>(side_cells * side_cells);
  return cells * ((evidential ? 5 : 2) * sizeof(float) + (evidential ? 2 : 1) * sizeof(std::uint8_t));
}

void ScrollingLayers::EnableEvidence(float kappa) {
  kappa_ = kappa;
  hit_.assign(static_.size() + kHitLayerPadding, 0);
  free_.assign(static_.size(), 0.0F);
  occupied_.assign(static_.size(), 0.0F);
  discount_.assign(static_.size(), 1.0F);
  Clear();
}

void ScrollingLayers::Clear() {
  std::fill(static_.begin(), static_.end(), 0.0F);
  std::fill(dynamic_.begin(), dynamic_.end(), 0.0F);
  std::fill(hit_.begin(), hit_.end(), std::uint8_t{0});
  for (const std::uint32_t slot : active_) active_flag_[slot] = 0;
  active_.clear();
  if (log_changes_) {
    changed_.clear();
    all_changed_ = true;
  }
}

std::size_t ScrollingLayers::CenterOnCell(std::int64_t cx, std::int64_t cy) {
  const std::int64_t nx = cx - side_ / 2;
  const std::int64_t ny = cy - side_ / 2;
  const std::int64_t dx = nx - origin_x_;
  const std::int64_t dy = ny - origin_y_;
  if (dx == 0 && dy == 0) return 0;
  std::size_t reset = 0;
  if (std::abs(dx) >= side_ || std::abs(dy) >= side_) {
    Clear();
    reset = static_cast<std::size_t>(side_ * side_);
  } else {
    // Columns that enter: [old_end, new_end) moving +x, [new_begin, old_begin) moving -x.
    const std::int64_t col_begin = dx > 0 ? origin_x_ + side_ : nx, row_begin = dy > 0 ? origin_y_ + side_ : ny;
    ClearColumns(col_begin, col_begin + std::abs(dx));
    ClearRows(row_begin, row_begin + std::abs(dy));
    reset = static_cast<std::size_t>((std::abs(dx) + std::abs(dy)) * side_ - std::abs(dx) * std::abs(dy));
    ForgetDynamic(PositiveMod(col_begin, side_), std::abs(dx), PositiveMod(row_begin, side_), std::abs(dy));
  }
  origin_x_ = nx;
  origin_y_ = ny;
  return reset;
}

template <typename T>
void ScrollingLayers::FillColumns(T* layer, std::size_t first, std::size_t count, T value) const {
  const auto side = static_cast<std::size_t>(side_);
  const std::size_t head = std::min(count, side - first);
  for (std::size_t row = 0; row < side; ++row) {
    T* s = layer + row * side;
    std::fill(s + first, s + first + head, value);
    std::fill(s, s + (count - head), value);
  }
}

void ScrollingLayers::ClearColumns(std::int64_t gx_begin, std::int64_t gx_end) {
  // The static layer, row by row: the columns are contiguous in each row (in at most two pieces
  // where the ring wraps), so a step of several columns clears each row's cache lines once.
  const auto side = static_cast<std::size_t>(side_);
  const auto first = static_cast<std::size_t>(PositiveMod(gx_begin, side_));
  const auto count = static_cast<std::size_t>(gx_end - gx_begin);
  if (count == 0) return;
  const std::size_t head = std::min(count, side - first);
  FillColumns(static_.data(), first, count, 0.0F);
  for (std::size_t row = 0; row < side; ++row) {
    NoteChanged(row * side + first, head);
    if (count > head) NoteChanged(row * side, count - head);
  }
  if (evidential()) FillColumns(hit_.data(), first, count, std::uint8_t{0});
}

void ScrollingLayers::ClearRows(std::int64_t gy_begin, std::int64_t gy_end) {
  for (std::int64_t gy = gy_begin; gy < gy_end; ++gy) {
    const auto row = static_cast<std::size_t>(PositiveMod(gy, side_));
    const auto begin = static_cast<std::ptrdiff_t>(row * static_cast<std::size_t>(side_));
    std::fill(static_.begin() + begin, static_.begin() + begin + side_, 0.0F);
    if (evidential()) std::fill(hit_.begin() + begin, hit_.begin() + begin + side_, std::uint8_t{0});
    NoteChanged(static_cast<std::size_t>(begin), static_cast<std::size_t>(side_));
  }
}

void ScrollingLayers::ForgetDynamic(std::int64_t first_col, std::int64_t cols, std::int64_t first_row,
                                    std::int64_t rows) {
  // Only tracked slots hold a dynamic value: those in the columns or rows that entered are reset
  // and dropped; the rest of the layer is 0 already (no pass over the entering columns, which
  // would touch a cache line in every row).
  const double inv_side = 1.0 / static_cast<double>(side_);
  const auto side = static_cast<std::uint32_t>(side_);
  auto in_ring = [&](std::uint32_t v, std::int64_t first, std::int64_t count) {
    const std::int64_t d = static_cast<std::int64_t>(v) - first;
    return (d < 0 ? d + side_ : d) < count;
  };
  std::size_t keep = 0;
  for (const std::uint32_t slot : active_) {
    auto row = static_cast<std::uint32_t>(static_cast<double>(slot) * inv_side);  // slot / side, then exact
    if (row * side > slot) --row;
    if ((row + 1) * side <= slot) ++row;
    const std::uint32_t col = slot - row * side;
    if (in_ring(col, first_col, cols) || in_ring(row, first_row, rows)) {
      dynamic_[slot] = 0.0F;  // in a cleared row or column: noted there
      active_flag_[slot] = 0;
    } else {
      active_[keep++] = slot;
    }
  }
  active_.resize(keep);
}

void ScrollingLayers::ActivateDynamic(std::size_t slot) {
  if (active_flag_[slot] != 0) return;
  active_flag_[slot] = 1;
  active_.push_back(static_cast<std::uint32_t>(slot));
}

void ScrollingLayers::DecayDynamic(float factor, float forget_below, float limit) {
  std::size_t keep = 0;
  for (const std::uint32_t slot : active_) {
    float& value = dynamic_[slot];
    value = DecayLogOdds(value, factor, limit, forget_below);
    NoteChanged(slot);
    if (std::abs(value) < forget_below) {  // DecayLogOdds made it 0: no longer tracked
      active_flag_[slot] = 0;
    } else {
      active_[keep++] = slot;
    }
  }
  active_.resize(keep);
}

}  // namespace parmg
