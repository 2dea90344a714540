// SPDX-License-Identifier: BSD-3-Clause
// One scan into the layers, in the order of thesis chapter 4: the occupied footprints, the free
// area, then occupied evidence in place of free evidence in its cells.
#include "parmg/core/polar_rasterizer.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "free_area.hpp"
#include "occupied_footprints.hpp"
#include "parmg/core/rules.hpp"
#include "touched_cells.hpp"

namespace parmg {

struct PolarRasterizer::State {
  PolarGrid grid;
  std::shared_ptr<RangeTables> tables;  // rebuilt only when a model's free-evidence tables change
  raster::OccupiedFootprints occupied;
  raster::FreeArea free;
  raster::TouchedCells touched;

  State(const PolarGrid& g, std::shared_ptr<RangeTables> shared) : grid(g), tables(std::move(shared)), free(g) {}
};

std::shared_ptr<PolarRasterizer::RangeTables> PolarRasterizer::NewRangeTables() {
  return std::make_shared<RangeTables>();
}

PolarRasterizer::PolarRasterizer(const PolarGrid& grid, std::shared_ptr<RangeTables> shared) {
  constexpr double kMaxHalfFovRad = 89.0 * M_PI / 180.0;
  if (!(grid.azimuth_bins > 0 && grid.azimuth_step_rad > 0.0F && grid.range_bins > 0 && grid.range_step_m > 0.0F)) {
    throw std::invalid_argument("sensor model grid: bins and steps must be positive");
  }
  if (!std::isfinite(grid.max_range_m())) {
    throw std::invalid_argument("sensor model grid: range_step_m · range_bins must be finite");
  }
  if (grid.azimuth_min_rad < -kMaxHalfFovRad || grid.azimuth_max_rad() > kMaxHalfFovRad) {
    throw std::invalid_argument("sensor model grid: azimuth range must lie within (-89°, 89°)");
  }
  state_ = std::make_unique<State>(grid, shared ? std::move(shared) : NewRangeTables());
}

PolarRasterizer::~PolarRasterizer() = default;
PolarRasterizer::PolarRasterizer(PolarRasterizer&&) noexcept = default;
PolarRasterizer& PolarRasterizer::operator=(PolarRasterizer&&) noexcept = default;

namespace {

// Step 3 on the evidential layers: the free evidence as before the scan, the occupied evidence
// added, the discount and the shown value from them (rules.hpp).
// A cell never hit keeps its free evidence in the static layer (S = F), and its occupied
// evidence is 0 whatever the occupied layer holds: its first hit starts the other three layers.
void ApplyEvidential(const raster::TouchedCell& t, ScrollingLayers& layers, float limit) {
  std::uint8_t& hit = layers.hit_layer()[t.slot];
  float& free = layers.free_layer()[t.slot];
  if (hit != 0) free = t.saved_free;  // the free area's update undone
  const float occupied = AddOccupiedEvidence(hit != 0 ? layers.occupied_layer()[t.slot] : 0.0F, t.static_max, limit);
  if (!t.has_static || occupied == 0.0F) {  // dynamic only, or a hit of no weight
    layers.static_layer()[t.slot] = t.saved_static;
    return;
  }
  if (hit == 0) free = t.saved_static, hit = 1;
  const float discount = FreeDiscount(occupied, layers.kappa());
  layers.occupied_layer()[t.slot] = occupied;
  layers.discount_layer()[t.slot] = discount;
  layers.static_layer()[t.slot] = EvidentialLogOdds(occupied, discount, free, limit);
}

}  // namespace

RasterStats PolarRasterizer::Apply(const PolarEvidence& evidence, const SensorPose2D& pose, ScrollingLayers& layers,
                                   float limit) {
  State& s = *state_;
  const kernels::Table& kernels = kernels::Active();
  // 1. Occupied footprints: the maximum per cell and layer, and the static value before this scan.
  s.occupied.Collect(evidence, pose, layers, kernels, s.touched);
  float* static_layer = layers.static_layer();
  for (raster::TouchedCell& t : s.touched) t.saved_static = static_layer[t.slot];
  if (layers.evidential()) {
    const float* free_layer = layers.free_layer();
    for (raster::TouchedCell& t : s.touched) t.saved_free = free_layer[t.slot];
  }

  // 2. Free area, every cell in it once.
  RasterStats stats;
  s.tables->Refresh(evidence, s.grid);
  stats.free_cells = s.free.Apply(evidence, pose, layers, limit, *s.tables, kernels);

  // 3. Occupied wins over free in its cells: undo the free update there, then add the occupied one
  //    (to the occupied evidence of the evidential layers, whose discount follows it).
  const bool evidential = layers.evidential();
  for (const raster::TouchedCell& t : s.touched) {
    if (evidential) {
      ApplyEvidential(t, layers, limit);
    } else {
      static_layer[t.slot] = t.has_static ? UpdateLogOdds(t.saved_static, t.static_max, limit) : t.saved_static;
    }
    layers.NoteChanged(t.slot);
    if (t.has_dynamic) {  // the layer is already decayed to this scan
      const float d = UpdateLogOdds(layers.DynamicValue(t.slot), t.dynamic_max, limit);
      layers.SetDynamic(t.slot, d);
      if (d != 0.0F) layers.ActivateDynamic(t.slot);
    }
  }
  stats.occupied_cells = s.touched.size();
  return stats;
}

void PolarRasterizer::StaticHitSlots(std::vector<std::uint32_t>& out) const {
  for (const raster::TouchedCell& t : state_->touched) {
    if (t.has_static) out.push_back(t.slot);
  }
}

}  // namespace parmg
