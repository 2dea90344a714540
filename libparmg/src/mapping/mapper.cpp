// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/mapping/mapper.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "parmg/core/error.hpp"
#include "parmg/core/grid_walk.hpp"
#include "parmg/model/model_helpers.hpp"

namespace parmg {
namespace {

// Whether no value is infinite or NaN (exponent bits all set): an integer test that vectorises,
// where std::isfinite per value does not.
bool AllFinite(const float* values, std::size_t n) {
  std::uint32_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, values + i, sizeof bits);
    bad |= (bits & 0x7F800000U) == 0x7F800000U ? 1U : 0U;
  }
  return bad == 0;
}

std::int64_t EgoSize(const MapperConfig& c) {
  return static_cast<std::int64_t>(std::llround(c.edge_m / c.resolution_m)) + 1;
}

// The window must hold the ego view at any heading: its diagonal, plus a margin.
std::int64_t WindowSide(const MapperConfig& c) {
  const auto ego = static_cast<double>(EgoSize(c));
  return static_cast<std::int64_t>(std::ceil(ego * std::sqrt(2.0))) + 2 * c.window_margin_cells +
         2 * c.scroll_step_cells;
}

std::size_t MapperBytes(const MapperConfig& c) {
  const std::int64_t side = WindowSide(c);
  const std::int64_t ego = EgoSize(c);
  // The layers, a 32-bit word a cell of bookkeeping, the metric records of EgoViewMetrics (another
  // word a cell) and one ego view.
  return ScrollingLayers::BytesFor(side, c.evidential) +
         2 * static_cast<std::size_t>(side * side) * sizeof(std::uint32_t) +
         static_cast<std::size_t>(ego * ego) * sizeof(float);
}

// Detections and free space nearer than this belong to the vehicle itself.
constexpr double kOwnVehicle_m = 0.5;
// The rays that stop negative information at the map's sure cells pass at most this many cells
// apart at the farthest reach (docs/radar-ism.md: 1-8 bins gave the same scores within 0.01).
constexpr double kStopRaySpacingCells = 3.0;

[[noreturn]] void Bad(const std::string& key, const std::string& what) {
  throw InputError(key + ": " + what);
}

bool Positive(double v) {
  return std::isfinite(v) && v > 0.0;
}

}  // namespace

double YawOf(const Eigen::Isometry3d& pose) {
  const Eigen::Matrix3d r = pose.rotation();
  return std::atan2(r(1, 0), r(0, 0));
}

void ValidateMapperConfig(const MapperConfig& c) {
  if (!Positive(c.resolution_m))
    Bad("grid.resolution_m", "must be a positive number, got " + std::to_string(c.resolution_m));
  if (!Positive(c.edge_m)) Bad("grid.edge_m", "must be a positive number, got " + std::to_string(c.edge_m));
  if (c.edge_m / c.resolution_m > 1e6) Bad("grid.edge_m", "more than a million cells per side");
  if (!Positive(c.dynamic_tau_s))
    Bad("layers.dynamic_tau_s", "must be a positive number, got " + std::to_string(c.dynamic_tau_s));
  if (!Positive(c.log_odds_limit)) Bad("layers.log_odds_limit", "must be a positive number");
  if (!(c.dynamic_forget_below >= 0.0F)) Bad("layers.dynamic_forget_below", "must be >= 0");
  if (!(std::isfinite(c.v_dynamic_mps) && c.v_dynamic_mps >= 0.0)) Bad("split.v_dynamic_mps", "must be >= 0");
  if (c.window_margin_cells < 0) Bad("grid.window_margin_cells", "must be >= 0");
  if (c.scroll_step_cells < 0) Bad("grid.scroll_step_cells", "must be >= 0");
  if (!Positive(c.memory_limit_mb)) Bad("grid.memory_limit_mb", "must be a positive number");
  if (!c.reference_view_in_ego.allFinite()) Bad("vehicle.reference_view", "must be finite");
  if (!(std::isfinite(c.hit_priority_s) && c.hit_priority_s >= 0.0 && c.hit_priority_s <= 1.0))
    Bad("layers.hit_priority_s", "must lie in [0, 1] s (0: off), got " + std::to_string(c.hit_priority_s));
  if (!(std::isfinite(c.shield_above) && c.shield_above >= 0.0F && c.shield_above <= c.log_odds_limit))
    Bad("layers.shield_above_log_odds", "must lie in [0, layers.log_odds_limit] (0: off)");
  if (!(std::isfinite(c.shield_max_drop) && c.shield_max_drop >= 0.0F))
    Bad("layers.shield_max_drop_log_odds", "must be a finite number >= 0");
  if (!(std::isfinite(c.occlusion_above) && c.occlusion_above >= 0.0F && c.occlusion_above <= c.log_odds_limit))
    Bad("layers.occlusion_above_log_odds", "must lie in [0, layers.log_odds_limit] (0: off)");
  if (!(std::isfinite(c.occlusion_margin_m) && c.occlusion_margin_m >= 0.0))
    Bad("layers.occlusion_margin_m", "must be a finite number of metres >= 0");
  if (!(std::isfinite(c.free_discount_log_odds) && c.free_discount_log_odds > 0.0F))
    Bad("layers.free_discount_log_odds", "must be a positive number of log-odds");
  if (c.evidential && (c.shield_above > 0.0F || c.hit_priority_s > 0.0))
    Bad("layers.evidence",
        "evidential keeps hits apart from free evidence: set layers.shield_above_log_odds and "
        "layers.hit_priority_s to 0");
  if (!(std::isfinite(c.negative_stop_above) && c.negative_stop_above >= 0.0F &&
        c.negative_stop_above <= c.log_odds_limit))
    Bad("layers.negative_stop_above_log_odds", "must lie in [0, layers.log_odds_limit] (0: off)");
  if (!(std::isfinite(c.negative_stop_margin_m) && c.negative_stop_margin_m >= 0.0))
    Bad("layers.negative_stop_margin_m", "must be a finite number of metres >= 0");
  for (const int v : c.moving_dyn_props) {
    if (v < -128 || v > 127) Bad("split.moving_dyn_props", "value " + std::to_string(v) + " outside [-128, 127]");
  }
  if (WindowSide(c) >= 16384) {
    Bad("grid.edge_m", "the world window would need " + std::to_string(WindowSide(c)) +
                           " cells per side; the limit is 16383 (use a coarser resolution or a smaller edge)");
  }
  const double mb = static_cast<double>(MapperBytes(c)) / (1024.0 * 1024.0);
  if (mb > c.memory_limit_mb) {
    Bad("grid.memory_limit_mb", "a " + std::to_string(EgoSize(c)) + "-cell grid at " + std::to_string(c.resolution_m) +
                                    " m needs " + std::to_string(static_cast<long long>(std::ceil(mb))) +
                                    " MB, over the limit of " + std::to_string(c.memory_limit_mb) + " MB");
  }
}

Mapper::Mapper(const MapperConfig& config, std::vector<SensorSetup> sensors)
    : config_((ValidateMapperConfig(config), config)),
      filter_([&] {
        try {
          return RadarFilter(config.filter);
        } catch (const std::invalid_argument& e) {
          throw InputError(e.what());
        }
      }()),
      ego_size_(EgoSize(config)),
      layers_(config.resolution_m, WindowSide(config)) {
  if (config.evidential) layers_.EnableEvidence(config.free_discount_log_odds);
  for (const float above : {config.occlusion_above, config.negative_stop_above}) {
    if (above > 0.0F) block_above_ = block_above_ > 0.0F ? std::min(block_above_, above) : above;
  }
  if (sensors.empty()) throw InputError("sensors: the vehicle has no radar");
  // Sensors with the same model share its range tables (they stay in cache across scans).
  std::map<const SensorModel*, std::shared_ptr<PolarRasterizer::RangeTables>> tables;
  for (SensorSetup& setup : sensors) {
    if (!setup.model) throw InputError("sensors." + setup.name + ": no sensor model");
    if (sensor_index_.count(setup.name) > 0) throw InputError("sensors." + setup.name + ": listed twice");
    if (!setup.ego_from_sensor.matrix().allFinite())
      throw InputError("sensors." + setup.name + ": mounting is not finite");
    sensor_index_[setup.name] = sensors_.size();
    const PolarGrid grid = setup.model->Grid();
    try {
      auto& shared = tables[setup.model.get()];
      if (!shared) shared = PolarRasterizer::NewRangeTables();
      sensors_.push_back(Sensor{std::move(setup), PolarRasterizer(grid, shared)});
    } catch (const std::invalid_argument& e) {
      throw InputError("sensors." + setup.name + ": " + e.what());
    }
  }
  for (const int v : config.moving_dyn_props)
    moving_dyn_prop_[static_cast<unsigned char>(static_cast<std::int8_t>(v))] = true;
}

void Mapper::Split(const std::vector<RadarDetection>& detections) {
  dynamic_.resize(detections.size());
  const double v2 = config_.v_dynamic_mps * config_.v_dynamic_mps;
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const RadarDetection& d = detections[i];
    bool moving = false;
    if (config_.split == DynamicSplit::kVelocity) {
      moving =
          static_cast<double>(d.vx_comp_mps) * d.vx_comp_mps + static_cast<double>(d.vy_comp_mps) * d.vy_comp_mps > v2;
    } else {
      moving = moving_dyn_prop_[static_cast<unsigned char>(d.dyn_prop)];
    }
    dynamic_[i] = moving ? 1 : 0;
  }
}

void Mapper::CheckEvidence(const Sensor& sensor) const {
  const PolarEvidence& e = evidence_;
  const PolarGrid& g = e.grid;
  // Built only for a message: this runs for every scan.
  auto who = [&]() {
    return "sensor " + sensor.setup.name +
           (sensor.setup.model_label.empty() ? "" : " (" + sensor.setup.model_label + ")") + ": model evidence ";
  };
  if (e.los_reach_m.size() != g.azimuth_bins || e.free_reach_m.size() != g.azimuth_bins ||
      e.free_los_log_odds.size() != g.range_bins || e.free_nlos_log_odds.size() != g.range_bins) {
    throw InputError(who() + "arrays do not match its grid");
  }
  const float max_range = g.max_range_m();
  // 0 <= los <= free <= max_range, free finite (so NaN and infinities fail), tested branch-free
  // over all bins (it vectorises); the bin is looked for only when one fails.
  bool reaches_ok = true;
  for (std::size_t k = 0; k < g.azimuth_bins; ++k) {
    const float los = e.los_reach_m[k], fr = e.free_reach_m[k];
    reaches_ok &= (los >= 0.0F) & (fr >= los) & (fr <= max_range) & (fr < std::numeric_limits<float>::infinity());
  }
  for (std::size_t k = 0; !reaches_ok && k < g.azimuth_bins; ++k) {
    const float los = e.los_reach_m[k], fr = e.free_reach_m[k];
    if (!(std::isfinite(los) && std::isfinite(fr) && los >= 0.0F && fr >= los && fr <= max_range)) {
      throw InputError(who() + "has reach (" + std::to_string(los) + ", " + std::to_string(fr) + ") m at azimuth bin " +
                       std::to_string(k) + "; needs 0 <= line of sight <= free <= " + std::to_string(max_range));
    }
  }
  if (!AllFinite(e.free_los_log_odds.data(), g.range_bins) || !AllFinite(e.free_nlos_log_odds.data(), g.range_bins)) {
    for (std::size_t k = 0; k < g.range_bins; ++k) {
      if (!std::isfinite(e.free_los_log_odds[k]) || !std::isfinite(e.free_nlos_log_odds[k])) {
        throw InputError(who() + "has a non-finite free log-odds at range bin " + std::to_string(k));
      }
    }
  }
  for (const OccupiedPatch& p : e.patches) {
    const std::size_t n = static_cast<std::size_t>(p.range_bins) * p.azimuth_bins;
    if (p.values_offset + n > e.patch_values.size() || !(p.range_step_m > 0.0F) || !(p.azimuth_step_rad > 0.0F) ||
        !std::isfinite(p.range0_m) || !std::isfinite(p.azimuth0_rad) || !std::isfinite(p.peak_range_m) ||
        !std::isfinite(p.peak_azimuth_rad)) {
      throw InputError(who() + "has a malformed occupied patch");
    }
    if (!AllFinite(e.patch_values.data() + p.values_offset, n)) {
      throw InputError(who() + "has a non-finite occupied value");
    }
  }
}

ScanStats Mapper::Integrate(const RadarScan& scan, const Eigen::Isometry3d& world_from_ego) {
  const auto found = sensor_index_.find(scan.sensor);
  if (found == sensor_index_.end()) throw InputError("scan of unknown sensor '" + scan.sensor + "'");
  Sensor& sensor = sensors_[found->second];
  if (scan.stamp_us < last_stamp_us_) {
    throw InputError("sensor " + scan.sensor + ": scan at " + std::to_string(scan.stamp_us) +
                     " us is older than the last integrated scan at " + std::to_string(last_stamp_us_) + " us");
  }
  if (!world_from_ego.matrix().allFinite()) throw InputError("sensor " + scan.sensor + ": ego pose is not finite");

  ScanStats stats;
  stats.detections_in = scan.detections.size();

  // 1. Quality filters and range gate.
  stats.filter = filter_.Apply(scan.detections, filtered_.detections);
  stats.detections_kept = filtered_.detections.size();
  filtered_.sensor = scan.sensor;
  filtered_.stamp_us = scan.stamp_us;
  filtered_.world_from_sensor = world_from_ego * sensor.setup.ego_from_sensor;

  // 2. Static or dynamic, per detection; detections the map's walls hide dropped (if asked).
  Split(filtered_.detections);
  if (config_.occlusion_above > 0.0F && scrolled_once_) stats.occluded_detections = DropOccluded();
  stats.detections_kept = filtered_.detections.size();
  for (const std::uint8_t d : dynamic_) stats.dynamic_detections += d;

  // 3. The sensor model's polar evidence.
  evidence_.Reset(sensor.setup.model->Grid());
  try {
    sensor.setup.model->Evaluate(filtered_, dynamic_, evidence_);
  } catch (const std::exception& e) {
    throw InputError("sensor " + scan.sensor + ": model failed: " + e.what());
  }
  CheckEvidence(sensor);
  ClipToGateAndMap();

  // 4. Scroll the world-aligned window to the reference view (whole cells, nothing re-sampled).
  //    In steps: only once the reference is scroll_step_cells off the window's centre.
  const Eigen::Vector3d reference = world_from_ego * config_.reference_view_in_ego;
  const auto ref_x = static_cast<std::int64_t>(std::floor(reference.x() / config_.resolution_m));
  const auto ref_y = static_cast<std::int64_t>(std::floor(reference.y() / config_.resolution_m));
  const std::int64_t half = layers_.side_cells() / 2;
  if (std::abs(ref_x - (layers_.origin_x() + half)) >= config_.scroll_step_cells ||
      std::abs(ref_y - (layers_.origin_y() + half)) >= config_.scroll_step_cells || !scrolled_once_) {
    stats.cells_scrolled = layers_.CenterOnCell(ref_x, ref_y);
    scrolled_once_ = true;
  }

  // 5. Forget dynamic evidence: L_d <- exp(-Δt/τ) L_d (DecayLogOdds), Δt since the last scan.
  if (last_stamp_us_ != INT64_MIN && scan.stamp_us > last_stamp_us_) {
    const double dt_s = static_cast<double>(scan.stamp_us - last_stamp_us_) * 1e-6;
    layers_.DecayDynamic(static_cast<float>(std::exp(-dt_s / config_.dynamic_tau_s)), config_.dynamic_forget_below,
                         config_.log_odds_limit);
  }

  // 6. Rasterise into the layers at this scan's own sensor pose.
  const Eigen::Vector3d t = filtered_.world_from_sensor.translation();
  const SensorPose2D pose{t.x(), t.y(), YawOf(filtered_.world_from_sensor)};
  const bool protect = config_.hit_priority_s > 0.0 || config_.shield_above > 0.0F;
  if (protect) RecordFloors(scan.stamp_us);
  const RasterStats raster = sensor.rasterizer.Apply(evidence_, pose, layers_, config_.log_odds_limit);
  if (protect || block_above_ > 0.0F) {
    hit_slots_.clear();
    sensor.rasterizer.StaticHitSlots(hit_slots_);
  }
  if (protect) EnforceFloors(scan.stamp_us);
  if (block_above_ > 0.0F) FlagOcclusionBlocks();
  stats.free_cells = raster.free_cells;
  stats.occupied_cells = raster.occupied_cells;

  last_stamp_us_ = scan.stamp_us;
  last_world_from_ego_ = world_from_ego;
  return stats;
}

double Mapper::FirstSureCell(double x0, double y0, double dx, double dy, double t0, double t1, float above) const {
  // Coarse blocks first (world blocks of kOcclusionBlock cells); only blocks that may hold a
  // surely occupied cell are walked cell by cell. Both walks visit every block or cell the ray
  // passes through, so a ray that clips a cell's corner sees it.
  if (occlusion_blocks_.empty()) return -1.0;
  const float* st = layers_.static_layer();
  const double res = config_.resolution_m;
  // A window cell's slot without a division: its offset from the window's origin, wrapped once.
  const std::int64_t side = layers_.side_cells(), ox = layers_.origin_x(), oy = layers_.origin_y();
  const std::int64_t col_base = PositiveMod(ox, side), row_base = PositiveMod(oy, side);
  auto slot = [&](std::int64_t gx, std::int64_t gy) -> std::int64_t {
    const std::int64_t col = gx - ox, row = gy - oy;
    if (col < 0 || row < 0 || col >= side || row >= side) return -1;
    const std::int64_t c = col + col_base, r = row + row_base;
    return (r >= side ? r - side : r) * side + (c >= side ? c - side : c);
  };
  double found = -1.0;
  WalkGridCells(
      x0, y0, dx, dy, res * kOcclusionBlock, t0, t1, [&](std::int64_t bx, std::int64_t by, double ta, double tb) {
        const BlockKey& key = occlusion_blocks_[BlockIndex(bx, by)];
        if (key.bx != bx || key.by != by) return false;
        return WalkGridCells(x0, y0, dx, dy, res, ta, tb, [&](std::int64_t gx, std::int64_t gy, double enter, double) {
          const std::int64_t i = slot(gx, gy);
          if (i < 0 || !(st[i] >= above)) return false;
          found = enter;
          return true;
        });
      });
  return found;
}

bool Mapper::Occluded(double x0, double y0, double dx, double dy, double t0, double t1) const {
  return FirstSureCell(x0, y0, dx, dy, t0, t1, config_.occlusion_above) >= 0.0;
}

void Mapper::ClipToGateAndMap() {
  // Nothing past the range gate is evidence: the detections there were dropped (filter.max_range_m).
  const auto gate = static_cast<float>(std::min<double>(config_.filter.max_range_m, 1e30));
  for (float& r : evidence_.los_reach_m) r = std::min(r, gate);
  for (float& r : evidence_.free_reach_m) r = std::min(r, gate);
  if (!(config_.negative_stop_above > 0.0F) || !scrolled_once_ || occlusion_blocks_.empty()) return;
  // Past line of sight, each bin's free evidence stops short of the first cell the map is sure of
  // in its direction: rays along the edges of groups of bins, spaced kStopRaySpacingCells apart
  // at the farthest reach, and each bin stops where the nearer of its group's two edge rays does.
  const PolarGrid& g = evidence_.grid;
  const std::uint32_t bins = g.azimuth_bins;
  float reach = 0.0F;
  for (std::uint32_t k = 0; k < bins; ++k) {
    if (evidence_.free_reach_m[k] > std::max(evidence_.los_reach_m[k], static_cast<float>(kOwnVehicle_m)))
      reach = std::max(reach, evidence_.free_reach_m[k]);
  }
  if (!(reach > 0.0F)) return;
  const auto group =
      std::max<std::uint32_t>(1, static_cast<std::uint32_t>(kStopRaySpacingCells * config_.resolution_m /
                                                            (static_cast<double>(reach) * g.azimuth_step_rad)));
  const Eigen::Isometry3d& pose = filtered_.world_from_sensor;
  const Eigen::Vector3d o = pose.translation();
  const double yaw = YawOf(pose);
  const std::uint32_t groups = (bins + group - 1) / group;
  edge_stop_m_.assign(groups + 1, std::numeric_limits<float>::infinity());
  for (std::uint32_t e = 0; e <= groups; ++e) {
    // The edge ray between group e - 1 and group e: from the nearer start to the farther reach of
    // the bins on either side that need it.
    double t0 = std::numeric_limits<double>::infinity(), t1 = 0.0;
    for (std::uint32_t k = e == 0 ? 0 : (e - 1) * group; k < std::min(bins, (e + 1) * group); ++k) {
      const float los = evidence_.los_reach_m[k], fr = evidence_.free_reach_m[k];
      const double start = std::max(static_cast<double>(los), kOwnVehicle_m);
      if (fr > start) t0 = std::min(t0, start), t1 = std::max(t1, static_cast<double>(fr));
    }
    if (!(t1 > t0)) continue;
    const double a = yaw + g.azimuth_min_rad + std::min(e * group, bins) * static_cast<double>(g.azimuth_step_rad);
    const double t = FirstSureCell(o.x(), o.y(), std::cos(a), std::sin(a), t0, t1, config_.negative_stop_above);
    if (t >= 0.0) edge_stop_m_[e] = static_cast<float>(t);
  }
  for (std::uint32_t k = 0; k < bins; ++k) {
    const float stop = std::min(edge_stop_m_[k / group], edge_stop_m_[k / group + 1]);
    float& fr = evidence_.free_reach_m[k];
    const float los = evidence_.los_reach_m[k];
    if (fr > std::max(los, static_cast<float>(kOwnVehicle_m)) && stop < fr)
      fr = std::max(los, static_cast<float>(stop - config_.negative_stop_margin_m));
  }
}

std::size_t Mapper::DropOccluded() {
  if (occlusion_blocks_.empty()) return 0;  // nothing is surely occupied yet
  const Eigen::Isometry3d& pose = filtered_.world_from_sensor;
  const Eigen::Vector3d origin = pose.translation();
  std::size_t kept = 0;
  for (std::size_t i = 0; i < filtered_.detections.size(); ++i) {
    const RadarDetection& d = filtered_.detections[i];
    const Eigen::Vector3d w = pose * Eigen::Vector3d(d.x_m, d.y_m, 0.0);
    const double range = std::hypot(w.x() - origin.x(), w.y() - origin.y());
    // From half a metre out (the vehicle itself) to the margin before the detection.
    if (range - config_.occlusion_margin_m > kOwnVehicle_m &&
        Occluded(origin.x(), origin.y(), (w.x() - origin.x()) / range, (w.y() - origin.y()) / range, kOwnVehicle_m,
                 range - config_.occlusion_margin_m)) {
      continue;
    }
    filtered_.detections[kept] = d;
    dynamic_[kept] = dynamic_[i];
    ++kept;
  }
  const std::size_t dropped = filtered_.detections.size() - kept;
  filtered_.detections.resize(kept);
  dynamic_.resize(kept);
  return dropped;
}

void Mapper::FlagOcclusionBlocks() {
  if (occlusion_blocks_.empty()) {
    occlusion_side_ = 1;  // a power of two: a block's ring index is two masks
    while (occlusion_side_ < layers_.side_cells() / kOcclusionBlock + 2) occlusion_side_ *= 2;
    occlusion_blocks_.assign(static_cast<std::size_t>(occlusion_side_ * occlusion_side_), BlockKey{});
  }
  const float* st = layers_.static_layer();
  const std::int64_t side = layers_.side_cells();
  const std::int64_t ring_x0 = PositiveMod(layers_.origin_x(), side), ring_y0 = PositiveMod(layers_.origin_y(), side);
  for (const std::uint32_t slot : hit_slots_) {
    if (st[slot] < block_above_) continue;
    // The world cell of the slot: the window's origin plus the slot's ring offset from it.
    const std::int64_t gx = layers_.origin_x() + PositiveMod(static_cast<std::int64_t>(slot) % side - ring_x0, side);
    const std::int64_t gy = layers_.origin_y() + PositiveMod(static_cast<std::int64_t>(slot) / side - ring_y0, side);
    const std::int64_t bx = FloorDiv(gx, kOcclusionBlock), by = FloorDiv(gy, kOcclusionBlock);
    occlusion_blocks_[BlockIndex(bx, by)] = BlockKey{bx, by};
  }
}

void Mapper::RecordFloors(std::int64_t stamp_us) {
  const float* st = layers_.static_layer();
  if (marks_.empty()) marks_.assign(static_cast<std::size_t>(layers_.side_cells() * layers_.side_cells()), 0);
  if (config_.hit_priority_s > 0.0 && last_hit_us_.empty()) last_hit_us_.assign(marks_.size(), 0);
  floors_.clear();
  // Cells hit by another scan of this frame (their latest hit) keep their value (a slot that
  // scrolled out and came back reset holds 0 or less and is not protected).
  const auto window_us = static_cast<std::int64_t>(std::llround(config_.hit_priority_s * 1e6));
  std::size_t kept = 0;
  for (const std::uint32_t slot : frame_hits_) {
    if (stamp_us - last_hit_us_[slot] < window_us) {
      frame_hits_[kept++] = slot;
      if (st[slot] > 0.0F) floors_.emplace_back(slot, st[slot]);
    } else {
      marks_[slot] &= static_cast<std::uint8_t>(~2U);
    }
  }
  frame_hits_.resize(kept);
  for (const std::uint32_t slot : sure_) floors_.emplace_back(slot, st[slot] - config_.shield_max_drop);
}

void Mapper::EnforceFloors(std::int64_t stamp_us) {
  float* st = layers_.static_layer();
  for (const auto& [slot, floor] : floors_) {
    st[slot] = std::max(st[slot], floor);
    layers_.NoteChanged(slot);
  }
  for (const std::uint32_t slot : hit_slots_) {
    if (config_.hit_priority_s > 0.0) {
      last_hit_us_[slot] = stamp_us;
      if ((marks_[slot] & 2U) == 0) {
        marks_[slot] |= 2U;
        frame_hits_.push_back(slot);
      }
    }
    if (config_.shield_above > 0.0F && (marks_[slot] & 1U) == 0 && st[slot] >= config_.shield_above) {
      marks_[slot] |= 1U;
      sure_.push_back(slot);
    }
  }
  std::size_t kept = 0;
  for (const std::uint32_t slot : sure_) {
    if (st[slot] >= config_.shield_above) {
      sure_[kept++] = slot;
    } else {
      marks_[slot] &= static_cast<std::uint8_t>(~1U);
    }
  }
  sure_.resize(kept);
}

GridMetrics Mapper::EgoViewMetrics() {
  shown_stats_.Update(layers_);
  const Eigen::Vector3d reference = last_world_from_ego_ * config_.reference_view_in_ego;
  return shown_stats_.EgoViewMetrics(layers_, reference.x(), reference.y(), YawOf(last_world_from_ego_), ego_size_);
}

void Mapper::RenderEgoView(EgoGrid& out) const {
  RenderEgoView(last_world_from_ego_, out);
}

void Mapper::RenderEgoView(const Eigen::Isometry3d& world_from_ego, EgoGrid& out) const {
  const Eigen::Vector3d reference = world_from_ego * config_.reference_view_in_ego;
  parmg::RenderEgoView(layers_, reference.x(), reference.y(), YawOf(world_from_ego), ego_size_, out);
  out.stamp_us = last_stamp_us_;
}

}  // namespace parmg
