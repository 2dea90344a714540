// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <filesystem>
#include <vector>

#include "parmg/core/ego_view.hpp"

namespace parmg {

/// A binary PCD (PCL's writer) of two-slice cells: fields x y z probability, all float32, one
/// point per cell. Written atomically; an InputError names the file if it cannot be.
void WriteSlicesPcd(const std::filesystem::path& path, const std::vector<SlicePoint>& cells);

/// An OctoMap of two-slice cells at 'resolution_m': each cell sets the log-odds of the voxel
/// holding its point. The tree's clamping thresholds are the map's ±'log_odds_limit' (the
/// mapper's `layers.log_odds_limit`), so no value the map can hold is clipped; values beyond it
/// come out at ±limit. '.bt' files hold the maximum-likelihood tree (OcTree::writeBinary), any
/// other name the full probabilities (OcTree::write, conventionally '.ot'). Written atomically.
/// std::invalid_argument if the limit is not positive and finite.
void WriteOctoMap(const std::filesystem::path& path, const std::vector<SlicePoint>& cells, double resolution_m,
                  float log_odds_limit);

}  // namespace parmg
