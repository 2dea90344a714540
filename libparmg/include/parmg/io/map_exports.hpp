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
/// holding its point. '.bt' files hold the maximum-likelihood tree (OcTree::writeBinary), any other
/// name the full probabilities (OcTree::write, conventionally '.ot'). Written atomically.
void WriteOctoMap(const std::filesystem::path& path, const std::vector<SlicePoint>& cells, double resolution_m);

}  // namespace parmg
