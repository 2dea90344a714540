// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "parmg/core/rules.hpp"

namespace parmg {

/// Memory for the map layers: blocks of 2 MiB and more are 2 MiB-aligned and offered to the
/// kernel as transparent huge pages (madvise), so walking a layer of several MiB costs a
/// handful of TLB entries instead of thousands; smaller blocks come from operator new.
void* AllocateLayerMemory(std::size_t bytes);
void FreeLayerMemory(void* p, std::size_t bytes) noexcept;

template <class T>
struct LayerAllocator {
  using value_type = T;
  LayerAllocator() = default;
  template <class U>
  explicit LayerAllocator(const LayerAllocator<U>& /*other*/) {}
  T* allocate(std::size_t n) { return static_cast<T*>(AllocateLayerMemory(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { FreeLayerMemory(p, n * sizeof(T)); }
  friend bool operator==(const LayerAllocator& /*a*/, const LayerAllocator& /*b*/) { return true; }
  friend bool operator!=(const LayerAllocator& /*a*/, const LayerAllocator& /*b*/) { return false; }
};

/// Floor division that is right for negative numbers too.
inline std::int64_t FloorDiv(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}
/// a mod b in [0, b).
inline std::int64_t PositiveMod(std::int64_t a, std::int64_t b) {
  const std::int64_t m = a % b;
  return m < 0 ? m + b : m;
}

/// The static and dynamic log-odds layers of a square window of world-aligned cells that scrolls
/// by whole cells (a ring buffer in both axes): world cell (gx, gy) covers
/// [gx·res, (gx+1)·res) × [gy·res, (gy+1)·res) and always lives in slot (gy mod W)·W + (gx mod W),
/// so moving the window never copies or re-samples what was accumulated; only cells that
/// scroll in are reset to unknown (0).
class ScrollingLayers {
 public:
  /// 'side_cells' >= 1, 'resolution_m' > 0 (checked by the caller's config validation).
  ScrollingLayers(double resolution_m, std::int64_t side_cells);

  [[nodiscard]] double resolution_m() const { return resolution_m_; }
  [[nodiscard]] std::int64_t side_cells() const { return side_; }
  /// World cell index of the window's first column / row.
  [[nodiscard]] std::int64_t origin_x() const { return origin_x_; }
  [[nodiscard]] std::int64_t origin_y() const { return origin_y_; }

  /// Moves the window so that world cell (cx, cy) is its centre cell (index side/2).
  /// Returns the number of cells reset; a jump of a whole window or more resets everything.
  std::size_t CenterOnCell(std::int64_t cx, std::int64_t cy);

  /// Whether world cell (gx, gy) is inside the window.
  [[nodiscard]] bool Contains(std::int64_t gx, std::int64_t gy) const {
    return gx >= origin_x_ && gx < origin_x_ + side_ && gy >= origin_y_ && gy < origin_y_ + side_;
  }
  /// Slot of a world cell inside the window.
  [[nodiscard]] std::size_t Slot(std::int64_t gx, std::int64_t gy) const {
    return static_cast<std::size_t>(PositiveMod(gy, side_) * side_ + PositiveMod(gx, side_));
  }

  /// The evidential static layer (rules.hpp, AddFreeEvidence ... EvidentialLogOdds): four more
  /// layers indexed like the static one, a byte that says whether the cell was ever hit, and for
  /// the cells that were, the free evidence F, the occupied evidence O and its discount
  /// d = FreeDiscount(O, kappa). The static layer holds what the cell shows: EvidentialLogOdds(O, d,
  /// F), or, never hit (O = 0), F itself; the other three are read only where the byte is set, so
  /// the free area touches the static layer and a byte for most cells, and scrolling clears the
  /// byte alone. Off until enabled; enabling resets every layer to unknown.
  void EnableEvidence(float kappa);
  [[nodiscard]] bool evidential() const { return !hit_.empty(); }
  [[nodiscard]] float kappa() const { return kappa_; }
  [[nodiscard]] std::uint8_t* hit_layer() { return hit_.data(); }
  [[nodiscard]] const std::uint8_t* hit_layer() const { return hit_.data(); }
  [[nodiscard]] float* free_layer() { return free_.data(); }
  [[nodiscard]] float* occupied_layer() { return occupied_.data(); }
  [[nodiscard]] float* discount_layer() { return discount_.data(); }
  [[nodiscard]] const float* occupied_layer() const { return occupied_.data(); }
  /// Bytes readable past the hit layer's last cell (a vector kernel reads 16 at a time).
  static constexpr std::size_t kHitLayerPadding = 16;

  [[nodiscard]] float* static_layer() { return static_.data(); }
  [[nodiscard]] const float* static_layer() const { return static_.data(); }
  /// The dynamic layer. Written only through SetDynamic, so that every non-zero value is tracked
  /// (ActivateDynamic).
  [[nodiscard]] const float* dynamic_layer() const { return dynamic_.data(); }

  /// Marks a dynamic slot as holding a non-zero value (so DecayDynamic visits it). Idempotent.
  /// Every non-zero dynamic value must be marked: scrolling and decay visit only marked slots.
  void ActivateDynamic(std::size_t slot);
  /// DecayLogOdds (parmg/core/rules.hpp) on every non-zero dynamic value: value·factor with
  /// 'factor' in (0, 1], clamped to ±limit; values whose magnitude falls below 'forget_below'
  /// become exactly 0 (unknown) and are no longer visited. The mapper calls it once per scan
  /// (docs/architecture.md says why not once per view).
  void DecayDynamic(float factor, float forget_below, float limit);
  /// The value of a dynamic slot.
  [[nodiscard]] float DynamicValue(std::size_t slot) const { return dynamic_[slot]; }
  /// Sets the value of a dynamic slot (call ActivateDynamic for a non-zero one).
  void SetDynamic(std::size_t slot, float value) {
    dynamic_[slot] = value;
    NoteChanged(slot);
  }
  /// The slots whose dynamic value is not 0, in no particular order.
  [[nodiscard]] const std::vector<std::uint32_t>& active_dynamic_slots() const { return active_; }

  /// Resets everything to unknown.
  void Clear();

  /// A run of slots [slot, slot + count) that may have changed.
  struct ChangedRun {
    std::uint32_t slot;
    std::uint32_t count;
  };
  /// The change log, for consumers that keep a value per cell derived from the layers (ShownCellStats,
  /// parmg/core/cell_stats.hpp) and re-read only what changed. Off by default (then NoteChanged does
  /// nothing). Whoever writes a layer other than through SetDynamic notes the slots it wrote (the
  /// rasteriser, the mapper's floors); scrolling, decay and Clear note theirs. A run may hold slots
  /// that kept their value; no written slot is left out. Once the runs noted since the last
  /// ClearChangeLog cover more slots than the window has, the log says all_changed instead (re-reading
  /// the window is then as cheap, and a consumer that stops asking does not grow it without end).
  void EnableChangeLog() { log_changes_ = true; }
  void NoteChanged(std::size_t slot, std::size_t count = 1) {
    if (!log_changes_ || all_changed_) return;
    changed_.push_back({static_cast<std::uint32_t>(slot), static_cast<std::uint32_t>(count)});
    noted_ += count;
    if (noted_ > static_cast<std::size_t>(side_ * side_)) {
      changed_.clear();
      all_changed_ = true;
    }
  }
  /// The runs noted since the last ClearChangeLog, and whether everything changed (Clear) since then.
  [[nodiscard]] const std::vector<ChangedRun>& changed_runs() const { return changed_; }
  [[nodiscard]] bool all_changed() const { return all_changed_; }
  void ClearChangeLog() {
    changed_.clear();
    all_changed_ = false;
    noted_ = 0;
  }

  /// Bytes a window of 'side_cells' needs (layers and bookkeeping, with the evidential layers if
  /// asked), for memory limits.
  static std::size_t BytesFor(std::int64_t side_cells, bool evidential = false);

 private:
  // Sets ring columns [first, first + count) of a row-major side² layer to 'value' (wrapping).
  template <typename T>
  void FillColumns(T* layer, std::size_t first, std::size_t count, T value) const;
  void ClearColumns(std::int64_t gx_begin, std::int64_t gx_end);
  void ClearRows(std::int64_t gy_begin, std::int64_t gy_end);
  // Resets and stops tracking the dynamic slots in ring columns [first_col, first_col + cols)
  // and ring rows [first_row, first_row + rows) (both wrapping).
  void ForgetDynamic(std::int64_t first_col, std::int64_t cols, std::int64_t first_row, std::int64_t rows);

  double resolution_m_;
  std::int64_t side_;
  std::int64_t origin_x_ = 0;
  std::int64_t origin_y_ = 0;
  std::vector<float, LayerAllocator<float>> static_;
  std::vector<float, LayerAllocator<float>> dynamic_;
  std::vector<std::uint8_t, LayerAllocator<std::uint8_t>> hit_;           // the evidential layers, if on
  std::vector<float, LayerAllocator<float>> free_, occupied_, discount_;  // read only where hit_ is set
  float kappa_ = 1.0F;
  std::vector<std::uint32_t> active_;                                    // slots with a non-zero dynamic value
  std::vector<std::uint8_t, LayerAllocator<std::uint8_t>> active_flag_;  // 1 if the slot is in active_
  bool log_changes_ = false;
  bool all_changed_ = false;
  std::size_t noted_ = 0;  // slots in changed_
  std::vector<ChangedRun> changed_;
};

}  // namespace parmg
