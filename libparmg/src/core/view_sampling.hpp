// SPDX-License-Identifier: BSD-3-Clause
// Where the cells of an ego view sample the world window: what RenderEgoView draws and what
// ShownCellStats sums over (cell_stats.cpp), computed once for both so they sample alike.
#pragma once

#include <cstdint>
#include <vector>

#include "kernels/kernels.hpp"
#include "parmg/core/ego_view.hpp"

namespace parmg::detail {

struct ViewSampling {
  kernels::ViewGeometry g;
  kernels::OverlayGeometry o;
};

/// The ego view's sampling geometry and, per output row, the 16.16 fixed-point window position of
/// its column 0 (row_fx, row_fy: resized to size_cells). std::invalid_argument for a view or a
/// window too large (RenderEgoView's limits).
ViewSampling SampleEgoView(const ScrollingLayers& layers, double reference_x_m, double reference_y_m, double yaw_rad,
                           std::int64_t size_cells, std::vector<std::int32_t>& row_fx,
                           std::vector<std::int32_t>& row_fy);

}  // namespace parmg::detail
