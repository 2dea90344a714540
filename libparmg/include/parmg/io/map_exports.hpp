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

/// The accumulated world-frame map as MRPT's own occupancy grid: a gzip-compressed
/// mrpt::maps::COccupancyGridMap2D in MRPT's serialization (`archiveFrom(CFileGZInputStream) >>
/// grid` reads it). The whole window of 'layers': same resolution, x_min/y_min = the window's
/// corner (origin·res), so MRPT's cell (cx, cy) is world cell (origin_x + cx, origin_y + cy) and
/// the cells coincide with final.pcd's and the OctoMap's. Each cell holds the shown log-odds
/// (static, or dynamic where it shows; what TwoSliceWorldCells and the ego view turn into p),
/// rounded to MRPT's int8 step (1/16 log-odds) and saturated at MRPT's ±127/16; unknown cells
/// are 0 (p = 0.5). Written atomically.
void WriteMrptGridMap(const std::filesystem::path& path, const ScrollingLayers& layers);

}  // namespace parmg
