// SPDX-License-Identifier: BSD-3-Clause
// The LiDAR-visible reference (docs/map-outputs.md, "Scores against the drive's own LiDAR"): what a
// drive's LIDAR_TOP sweeps say is free and occupied, over the cells its radars could see, for
// scoring a map on a real drive, where there is no ground truth.
#pragma once

#include <climits>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "parmg/core/ego_view.hpp"
#include "parmg/io/ground_truth.hpp"
#include "parmg/io/lidar_pcd_bin.hpp"
#include "parmg/io/nuscenes_dataset.hpp"

namespace parmg {

struct LidarReferenceOptions {
  /// Returns whose height in the ego frame (z up from the ground under the rear axle) lies in
  /// [band_min_m, band_max_m] are surfaces; lower ones are the ground, higher ones overhangs,
  /// branches and signs a radar at bumper height does not see: both only free the cells before them.
  double band_min_m = 0.3;
  double band_max_m = 2.0;
  /// A ray passes a cell (says nothing stands there) only where it runs at most this high: a ray
  /// 1.5 m up passes over a car's bonnet and a hedge that a radar at bumper height sees.
  double pass_max_m = 1.0;
  /// Returns within this of the ego origin (horizontally) are the vehicle itself: skipped.
  double own_vehicle_m = 3.0;
  /// An annotated object that moves faster than this between two annotations is moving there.
  double moving_mps = 0.5;
  /// Boxes grow by this on every side, for returns on their surfaces.
  double box_margin_m = 0.25;
};

/// What a scene gives the reference: its LiDAR sweeps and, where the root has them, annotations.
struct LidarReferenceInput {
  std::vector<NuScenesSweep> sweeps;            ///< LIDAR_TOP, in time order
  std::vector<NuScenesAnnotation> annotations;  ///< by instance, then time; empty: none
  LidarReferenceOptions options;
};

/// A scene's LIDAR_TOP sweeps and annotations from a nuScenes root (the sweeps' files are read
/// later, as the scene is scored). The sweeps whose file is not on disk are left out (a root with
/// the key frames' samples/ and no sweeps/ is scored on those); null, with 'why' set to a line
/// for summary.json, when none is left.
std::shared_ptr<const LidarReferenceInput> LidarReferenceFor(const NuScenesDataset& data, const std::string& scene,
                                                             std::string* why = nullptr,
                                                             const LidarReferenceOptions& options = {});

/// The boxes of the annotated objects moving at 'stamp_us', interpolated between an instance's two
/// annotations around it (none outside its first and last): an object is moving between two
/// annotations if its centre moved faster than 'moving_mps' between them.
std::vector<OrientedBox> MovingBoxesAt(const std::vector<NuScenesAnnotation>& annotations, std::int64_t stamp_us,
                                       double moving_mps, double margin_m);

/// The LiDAR-visible reference, accumulated over a scene on a world-aligned grid of the map's
/// resolution, covering [x0, x1] x [y0, y1] m:
/// 1. Each LiDAR return is a ray from the LiDAR: a return in the height band hits its cell; the
///    ray passes the cells before it where it runs no higher than pass_max_m, and a return below
///    the band (the ground) passes its own cell too. Per cell and sweep, one hit and one pass at
///    most. A cell is a surface where its hits are at least as many as its passes, free where
///    passes are more. A return inside an annotated moving object's box is a moving hit, a surface
///    for 0.1 s like the ground truth's; with no annotations, a car that drives off is passed by
///    the rays that follow and becomes free road.
/// 2. Each radar scan casts its rays (field of view, range gate) against the LiDAR's surfaces so
///    far: the cells up to and including the first surface are what the radar could see, and only
///    those are scored; past it they are hidden (for leaked_free). What neither saw is unseen.
class LidarReference {
 public:
  LidarReference(std::shared_ptr<const LidarReferenceInput> input, double resolution_m, RadarFieldOfView radar_fov,
                 double x0_m, double y0_m, double x1_m, double y1_m);

  /// Adds the LiDAR sweeps up to 'stamp_us' (reading their files: InputError naming a file that
  /// cannot be read), then casts the rays of a radar at (x, y) heading 'yaw_rad'.
  void AddScan(std::int64_t stamp_us, double x_m, double y_m, double yaw_rad);
  /// One sweep's returns, in the sensor frame.
  void AddSweep(std::int64_t stamp_us, const Eigen::Isometry3d& world_from_ego,
                const Eigen::Isometry3d& ego_from_sensor, const std::vector<LidarPoint>& points);
  /// A VisibleLabel for every cell of 'view' (kUnseen where no radar looked).
  void Label(const EgoGrid& view, std::vector<std::uint8_t>& labels) const;

  [[nodiscard]] std::size_t sweeps() const { return sweeps_added_; }
  /// The returns in the height band of the last kRecentSweeps sweeps added, in the world frame
  /// (x, y): what a picture of the map over the LiDAR draws.
  [[nodiscard]] std::vector<Eigen::Vector2d> RecentSurfacePoints() const;
  static constexpr std::size_t kRecentSweeps = 5;

 private:
  [[nodiscard]] std::int64_t CellIndex(double x_m, double y_m) const;
  void Cover(std::int64_t stamp_us, double x_m, double y_m, double yaw_rad);
  // What a cell is at 'stamp_us': a surface (a recent moving hit, or static hits at least as many
  // as passes), free (passed more often), or unseen.
  [[nodiscard]] std::uint8_t Classify(std::size_t i, std::int64_t stamp_us) const;
  void Pass(std::size_t i, std::uint32_t sweep);

  std::shared_ptr<const LidarReferenceInput> input_;
  double res_;
  RadarFieldOfView fov_;
  RadarRays rays_;
  std::int64_t gx0_ = 0, gy0_ = 0, w_ = 0, h_ = 0;
  std::vector<std::uint8_t> covered_;  // kRadarSeen, kRadarHidden, or 0: no radar ray reached it
  // Per cell: static hits and passes (one a sweep each, saturating), the last moving hit, and
  // the sweep (from 1) that last hit, passed and ended a ray in it, with the height classes ended.
  std::vector<std::uint16_t> hits_, passes_;
  std::vector<std::int64_t> moving_us_;
  std::vector<std::uint32_t> hit_in_, passed_in_, ended_in_;
  std::vector<std::uint8_t> ended_classes_;
  std::size_t next_sweep_ = 0, sweeps_added_ = 0;
  std::vector<LidarPoint> points_;
  std::vector<std::vector<Eigen::Vector2d>> recent_;  // the band returns of the last sweeps, oldest first
  static constexpr std::int64_t kNever = INT64_MIN;
  static constexpr std::uint8_t kRadarSeen = 1, kRadarHidden = 2;
};

}  // namespace parmg
