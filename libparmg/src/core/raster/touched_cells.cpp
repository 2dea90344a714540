// SPDX-License-Identifier: BSD-3-Clause
#include "touched_cells.hpp"

#include <algorithm>

namespace parmg::raster {

void TouchedCells::Clear() {
  for (const TouchedCell& t : cells_) {
    if (t.bucket != kNoBucket) index_[t.bucket] = kNoBucket;
  }
  cells_.clear();
}

void TouchedCells::Grow() {
  index_.assign(std::max<std::size_t>(4096, 4 * index_.size()), kNoBucket);
  shift_ = 32U - static_cast<std::uint32_t>(__builtin_ctzll(index_.size()));
  for (std::uint32_t i = 0; i < cells_.size(); ++i) {
    if (cells_[i].bucket != kNoBucket) cells_[i].bucket = Insert(cells_[i].slot, i);
  }
}

std::uint32_t TouchedCells::Insert(std::uint32_t slot, std::uint32_t index) {
  const auto mask = static_cast<std::uint32_t>(index_.size() - 1);
  std::uint32_t bucket = Hash(slot);
  while (index_[bucket] != kNoBucket) bucket = (bucket + 1) & mask;
  index_[bucket] = index;
  return bucket;
}

}  // namespace parmg::raster
