// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "parmg/core/cell_stats.hpp"
#include "parmg/core/ego_view.hpp"
#include "parmg/core/polar_rasterizer.hpp"
#include "parmg/core/radar_filter.hpp"
#include "parmg/core/scrolling_layers.hpp"
#include "parmg/model/sensor_model.hpp"

namespace parmg {

/// How detections are split into static and dynamic (RADAR_ISM.md section 2).
enum class DynamicSplit { kVelocity, kDynProp };

/// Everything the mapping pipeline needs, with the defaults of RADAR_ISM.md.
struct MapperConfig {
  double resolution_m = 0.25;   ///< Cell edge.
  double edge_m = 100.0;        ///< Ego-view edge; round(edge / resolution) + 1 cells per side.
  float log_odds_limit = 7.0F;  ///< Clamp of every cell, [-limit, limit] (p in [9e-4, 0.9991]).
  double dynamic_tau_s = 0.1;   ///< Forgetting time constant of the dynamic layer.
  /// Dynamic values whose magnitude falls below this become exactly unknown (0).
  float dynamic_forget_below = 1e-3F;
  DynamicSplit split = DynamicSplit::kVelocity;
  double v_dynamic_mps = 1.0;                     ///< Faster (ego-compensated) is dynamic.
  std::vector<int> moving_dyn_props = {0, 2, 6};  ///< dyn_prop classes that move (kDynProp split).
  RadarFilterConfig filter;
  /// The reference view in the ego frame (nuScenes: rear axle; default: top centre of the
  /// Renault Zoe, about 1.3 m ahead of the rear axle and 1.56 m up).
  Eigen::Vector3d reference_view_in_ego{1.3, 0.0, 1.56};
  /// Extra cells of world window beyond what the rotated ego view needs, on each side.
  std::int64_t window_margin_cells = 2;
  /// The window re-centres on the reference view once that is this many cells off its centre
  /// (the window is larger by as much on each side). Scrolling in steps clears whole cache
  /// lines of each row at once instead of one strided column per scan.
  std::int64_t scroll_step_cells = 16;
  double memory_limit_mb = 512.0;  ///< Refuse a grid whose layers would need more.
  /// Hits take priority within a fused frame: a cell that a detection marked occupied less than
  /// this many seconds ago gets no free update from another scan (0: off, as in the thesis).
  double hit_priority_s = 0.0;
  /// Surely occupied cells, static log-odds >= shield_above (0: off, as in the thesis), lose at
  /// most shield_max_drop log-odds to the free evidence of one scan.
  float shield_above = 0.0F;
  float shield_max_drop = 0.0F;
  /// Occlusion by the map (ghosts): a detection behind a cell the static layer holds at least this
  /// sure (log-odds; 0: off, as in the thesis), on the line from the radar to it and more than
  /// occlusion_margin_m before it, is dropped: a wall the map knows hides what is behind it, so
  /// such a return is multipath or seen through a car, and its beam would clear that wall.
  float occlusion_above = 0.0F;
  double occlusion_margin_m = 1.5;
  /// The evidential static layer (rules.hpp, ScrollingLayers::EnableEvidence): occupied and free
  /// evidence summed apart, free evidence discounted by exp(-O / free_discount_log_odds) (false:
  /// one Bayesian log-odds layer, as in the thesis).
  bool evidential = false;
  float free_discount_log_odds = 2.0F;
  /// Free evidence past line of sight (a model's negative information) stops at the first cell the
  /// static layer holds at least this sure, negative_stop_margin_m before it (log-odds; 0: off):
  /// a radar cannot tell that nothing is behind a wall the map knows.
  float negative_stop_above = 0.0F;
  double negative_stop_margin_m = 0.5;
};

/// One radar of the vehicle: its name (as in RadarScan::sensor), mounting and model.
struct SensorSetup {
  std::string name;
  Eigen::Isometry3d ego_from_sensor = Eigen::Isometry3d::Identity();
  std::shared_ptr<const SensorModel> model;
  /// Says which model and library in error messages, e.g. "model 'radar_ism' from /…/libparmg_radar_ism.so".
  std::string model_label{};
};

/// What one Integrate did.
struct ScanStats {
  std::size_t detections_in = 0;
  std::size_t detections_kept = 0;
  std::size_t dynamic_detections = 0;
  std::size_t occluded_detections = 0;  ///< dropped: behind a surely occupied cell (occlusion_above)
  std::size_t free_cells = 0;
  std::size_t occupied_cells = 0;
  std::size_t cells_scrolled = 0;
  RadarFilterStats filter;
};

/// Validates 'config' and throws InputError naming the key for a bad value: resolution, edge,
/// tau or memory limit that is zero, negative or not finite, or a grid over the memory limit.
void ValidateMapperConfig(const MapperConfig& config);

/// The mapping pipeline: filter, split, evaluate the sensor model, rasterise into the scrolling
/// world-aligned layers; ego views on demand. Any number of radars, each scan integrated at its
/// own timestamp and ego pose.
class Mapper {
 public:
  Mapper(const MapperConfig& config, std::vector<SensorSetup> sensors);

  /// Integrates one radar cycle taken at 'scan.stamp_us' with the vehicle at 'world_from_ego'.
  /// Throws InputError for an unknown sensor, a timestamp older than the last integrated scan,
  /// a non-finite pose, or evidence from the model that is not finite or mis-sized.
  ScanStats Integrate(const RadarScan& scan, const Eigen::Isometry3d& world_from_ego);

  /// The ego view at the last integrated pose, or the one SetViewPose gave since (or at
  /// 'world_from_ego' with the overload).
  void RenderEgoView(EgoGrid& out) const;
  void RenderEgoView(const Eigen::Isometry3d& world_from_ego, EgoGrid& out) const;

  /// The metrics of the ego view RenderEgoView(out) draws, without drawing it (ShownCellStats):
  /// its counts exactly, its entropy within EntropyBound of ComputeMetrics' (it equals
  /// RecordMetrics of the drawn view). The first call reads the whole window; each later one only
  /// the cells that changed since the one before.
  GridMetrics EgoViewMetrics();
  /// Views and their metrics stand at 'world_from_ego' until the next Integrate (a spinning
  /// radar's sector is integrated at its own pose, its sweep's view drawn at the sweep's stamp).
  void SetViewPose(const Eigen::Isometry3d& world_from_ego) { last_world_from_ego_ = world_from_ego; }
  /// The window slots the last EgoViewMetrics re-read (those that may have changed since the one before).
  [[nodiscard]] std::size_t view_metrics_slots_read() const { return shown_stats_.last_update_slots(); }

  /// The accumulated layers, with the dynamic layer decayed to the last integrated scan.
  [[nodiscard]] const ScrollingLayers& layers() const { return layers_; }
  [[nodiscard]] const MapperConfig& config() const { return config_; }
  /// The ego view's side in cells (RenderEgoView's out.size_cells).
  [[nodiscard]] std::int64_t ego_view_cells() const { return ego_size_; }

 private:
  struct Sensor {
    SensorSetup setup;
    PolarRasterizer rasterizer;
  };

  void Split(const std::vector<RadarDetection>& detections);
  // Hit priority and the shield (MapperConfig): floors recorded before a scan's rasterisation,
  // enforced after it, and the cells they protect updated from the scan's occupied cells.
  void RecordFloors(std::int64_t stamp_us);
  // Drops the filtered detections that the map's surely occupied cells hide; returns how many.
  std::size_t DropOccluded();
  // The first cell at or above 'above' on the ray (x0, y0) + t·(dx, dy), t in [t0, t1): the t at
  // which the ray enters it, or a negative number for none.
  [[nodiscard]] double FirstSureCell(double x0, double y0, double dx, double dy, double t0, double t1,
                                     float above) const;
  // Whether a cell at or above occlusion_above lies on the ray (x0, y0) + t·(dx, dy), t in [t0, t1).
  [[nodiscard]] bool Occluded(double x0, double y0, double dx, double dy, double t0, double t1) const;
  // Ends the model's evidence at the range gate, and its free evidence past line of sight at the
  // first cell at or above negative_stop_above in that bin's direction.
  void ClipToGateAndMap();

  // Flags the blocks that this scan's occupied cells (hit_slots_) at or above the lower of
  // occlusion_above and negative_stop_above lie in.
  void FlagOcclusionBlocks();
  void EnforceFloors(std::int64_t stamp_us);
  void CheckEvidence(const Sensor& sensor) const;

  MapperConfig config_;
  RadarFilter filter_;
  std::int64_t ego_size_;
  ScrollingLayers layers_;
  std::vector<Sensor> sensors_;
  std::map<std::string, std::size_t> sensor_index_;
  std::array<bool, 256> moving_dyn_prop_{};
  std::int64_t last_stamp_us_ = INT64_MIN;
  bool scrolled_once_ = false;  // the window is centred on the first scan's reference view
  Eigen::Isometry3d last_world_from_ego_ = Eigen::Isometry3d::Identity();
  ShownCellStats shown_stats_;
  // Scratch, reused across scans.
  RadarScan filtered_;
  std::vector<std::uint8_t> dynamic_;
  PolarEvidence evidence_;
  std::vector<std::uint32_t> frame_hits_;                // cells hit within hit_priority_s
  std::vector<std::int64_t> last_hit_us_;                // per slot: its latest hit (hit priority)
  std::vector<std::uint32_t> sure_;                      // cells at or above shield_above
  std::vector<std::uint8_t> marks_;                      // per slot: 1 in sure_, 2 in frame_hits_
  std::vector<std::pair<std::uint32_t, float>> floors_;  // this scan's: slot, lowest value allowed
  std::vector<std::uint32_t> hit_slots_;                 // this scan's static occupied cells
  // Occlusion: world blocks of kOcclusionBlock² cells that may hold a surely occupied cell, in a
  // ring of occlusion_side_² entries holding the world block they were set for (so a block that
  // scrolled out does not flag the one that took its place); never cleared otherwise: a block
  // whose cells fell below the threshold costs only a walk through it.
  static constexpr std::int64_t kOcclusionBlock = 8;
  struct BlockKey {
    std::int64_t bx = std::numeric_limits<std::int64_t>::min(), by = std::numeric_limits<std::int64_t>::min();
  };
  std::vector<float> edge_stop_m_;   // ClipToGateAndMap: where each group edge's ray meets a sure cell
  float block_above_ = 0.0F;         // the lower of the thresholds that are on (0: none)
  std::int64_t occlusion_side_ = 0;  // a power of two
  [[nodiscard]] std::size_t BlockIndex(std::int64_t bx, std::int64_t by) const {
    const std::int64_t mask = occlusion_side_ - 1;  // two's complement: -1 & mask = mask
    return static_cast<std::size_t>((by & mask) * occlusion_side_ + (bx & mask));
  }
  std::vector<BlockKey> occlusion_blocks_;
};

/// Heading of an isometry's x axis in the map plane.
double YawOf(const Eigen::Isometry3d& pose);

}  // namespace parmg
