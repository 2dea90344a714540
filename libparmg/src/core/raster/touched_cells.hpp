// SPDX-License-Identifier: BSD-3-Clause
// The cells one scan's occupied footprints touch, with the strongest evidence per cell and layer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace parmg::raster {

/// One touched cell: its layer slot, the strongest occupied evidence of the scan per layer, and
/// the static value before the scan (the free area's update there is undone: occupied wins).
struct TouchedCell {
  std::uint32_t slot = 0;
  std::uint32_t bucket = 0;  // where the table points at it (kNoBucket: not in the table)
  float saved_static = 0.0F;
  float saved_free = 0.0F;  // the evidential free layer before the scan (evidential layers only)
  float static_max = 0.0F;
  float dynamic_max = 0.0F;
  bool has_static = false;
  bool has_dynamic = false;

  /// Takes a footprint's value: the maximum per layer over the scan's footprints.
  void Take(float value, bool dynamic) {
    float& m = dynamic ? dynamic_max : static_max;
    bool& has = dynamic ? has_dynamic : has_static;
    m = has && !(m < value) ? m : value;  // std::max(m, value) once there is one
    has = true;
  }
};

/// The touched cells in the order they were first touched, with an open-addressed index by slot
/// (linear probing, at most half full, Fibonacci hashing). A footprint's cells stay in a few cache
/// lines, where a map-sized index would miss the cache on every cell. Cells that no other
/// footprint can reach skip the index (AddUnique). Grows, never shrinks: a warmed-up table does
/// not allocate.
class TouchedCells {
 public:
  static constexpr std::uint32_t kNoBucket = 0xFFFFFFFFU;

  /// The entry of 'slot', added if new.
  TouchedCell& Find(std::uint32_t slot) {
    if (2 * (cells_.size() + 1) > index_.size()) Grow();
    const auto mask = static_cast<std::uint32_t>(index_.size() - 1);
    std::uint32_t bucket = Hash(slot);
    while (index_[bucket] != kNoBucket) {
      TouchedCell& t = cells_[index_[bucket]];
      if (t.slot == slot) return t;
      bucket = (bucket + 1) & mask;
    }
    index_[bucket] = static_cast<std::uint32_t>(cells_.size());
    return Append(slot, bucket);
  }
  /// A new entry for a slot that is in no other entry (not indexed).
  TouchedCell& AddUnique(std::uint32_t slot) { return Append(slot, kNoBucket); }
  /// Forgets every entry (and its index buckets only: the cost is the scan's, not the table's).
  void Clear();

  [[nodiscard]] std::size_t size() const { return cells_.size(); }
  [[nodiscard]] std::vector<TouchedCell>::iterator begin() { return cells_.begin(); }
  [[nodiscard]] std::vector<TouchedCell>::iterator end() { return cells_.end(); }
  [[nodiscard]] std::vector<TouchedCell>::const_iterator begin() const { return cells_.begin(); }
  [[nodiscard]] std::vector<TouchedCell>::const_iterator end() const { return cells_.end(); }
  /// Index buckets, for tests: the table's capacity.
  [[nodiscard]] std::size_t buckets() const { return index_.size(); }

 private:
  // The product's high bits, which depend on every bit of the slot.
  [[nodiscard]] std::uint32_t Hash(std::uint32_t slot) const { return (slot * 0x9E3779B1U) >> shift_; }
  std::uint32_t Insert(std::uint32_t slot, std::uint32_t index);  // returns its bucket
  void Grow();
  TouchedCell& Append(std::uint32_t slot, std::uint32_t bucket) {
    TouchedCell& t = cells_.emplace_back();
    t.slot = slot;
    t.bucket = bucket;
    return t;
  }

  std::vector<TouchedCell> cells_;
  std::vector<std::uint32_t> index_;  // bucket -> index into cells_ (kNoBucket: empty)
  std::uint32_t shift_ = 31;
};

}  // namespace parmg::raster
