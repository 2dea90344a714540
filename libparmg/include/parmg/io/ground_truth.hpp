// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "parmg/core/ego_view.hpp"

namespace parmg {

/// The static occupancy of a world on a world-aligned raster. Row 0 is the lowest y.
struct GroundTruthRaster {
  double resolution_m = 0.1;
  double origin_x_m = 0.0;  ///< World position of the lower-left corner of cell (0, 0).
  double origin_y_m = 0.0;
  std::int64_t width = 0;
  std::int64_t height = 0;
  std::vector<std::uint8_t> occupied;  ///< width·height, 1 = occupied

  /// Whether the world point falls in an occupied cell (outside the raster: free).
  [[nodiscard]] bool OccupiedAt(double x_m, double y_m) const;
};

/// One moving object's box at one time.
struct GroundTruthObject {
  std::int64_t stamp_us = 0;
  std::string instance;  ///< nuScenes instance token
  std::string category;  ///< nuScenes category name
  double x_m = 0.0;      ///< box centre, world frame
  double y_m = 0.0;
  double yaw_rad = 0.0;
  double length_m = 0.0;
  double width_m = 0.0;
  double height_m = 0.0;
};

/// Writes a ground-truth folder (docs/simulator.md): `static.pgm` + `static.yaml` (ROS map_server:
/// black = occupied, white = free, origin = the lower-left pixel) and `dynamic_objects.csv`
/// (timestamp_us,instance,category,x,y,yaw,length,width,height). Each file atomically.
void WriteGroundTruth(const std::filesystem::path& dir, const GroundTruthRaster& raster,
                      const std::vector<GroundTruthObject>& objects);

/// A moving object's box in the map plane at one time: centre, heading, half length and width.
struct OrientedBox {
  double x_m, y_m, cos_yaw, sin_yaw, half_length_m, half_width_m;
  [[nodiscard]] bool Contains(double x, double y) const {
    const double u = cos_yaw * (x - x_m) + sin_yaw * (y - y_m), v = -sin_yaw * (x - x_m) + cos_yaw * (y - y_m);
    return u >= -half_length_m && u <= half_length_m && v >= -half_width_m && v <= half_width_m;
  }
};

/// A ground-truth folder, read back (VisibleGroundTruth labels ego views with it).
class GroundTruth {
 public:
  /// Throws InputError naming the file (and line, key or value) that is missing or malformed.
  explicit GroundTruth(const std::filesystem::path& dir);

  /// The moving objects at 'stamp_us', interpolated along their tracks (an object is absent
  /// more than 60 ms before its first or after its last sample).
  void ObjectsAt(std::int64_t stamp_us, std::vector<OrientedBox>& boxes) const;
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }

  [[nodiscard]] const GroundTruthRaster& raster() const { return raster_; }
  [[nodiscard]] std::size_t tracks() const { return tracks_.size(); }

 private:
  std::filesystem::path dir_;
  GroundTruthRaster raster_;
  std::map<std::string, std::vector<GroundTruthObject>> tracks_;  // by instance, in time order
};

/// Where a radar sees, for ray-casting the ground truth (sensor frame): the near scan within
/// ±near_half_fov_deg out to a range interpolated through (near_range_at_deg, near_range_m), the
/// far scan within ±far_half_fov_deg out to far_range_m, both cut at range_gate_m. The defaults
/// are the ARS 408-21 datasheet's, as the simulator's radar has them, and the 50 m gate.
struct RadarFieldOfView {
  double near_half_fov_deg = 60.0;
  std::vector<double> near_range_at_deg = {0.0, 45.0, 60.0};
  std::vector<double> near_range_m = {70.0, 70.0, 20.0};
  double far_half_fov_deg = 9.0;
  double far_range_m = 250.0;
  double range_gate_m = 50.0;
  /// The range seen at |azimuth| (degrees); 0 outside both scans.
  [[nodiscard]] double RangeAt(double abs_azimuth_deg) const;
};

/// The rays of a radar's field of view, sensor frame: azimuths at most half a cell apart at the
/// farthest range, each with the range seen along it.
struct RadarRays {
  std::vector<double> sin, cos, range;
  double max_range_m = 0.0;
};
RadarRays RadarRayFan(const RadarFieldOfView& fov, double resolution_m);

/// What the ground truth lets the radars see, accumulated over a scene (docs/map-outputs.md,
/// "Accuracy"), on a world-aligned grid of the map's resolution (cell (gx, gy) covers
/// [gx·res, (gx+1)·res) like the map's layers). A cell is occupied where any ground-truth raster
/// cell overlapping it is, or where a moving object's box at the scan's time holds its centre.
/// Each scan casts rays from the radar within its field of view; along a ray the cells before the
/// first occupied one are visible free, that one is a visible surface. A cell keeps the label of
/// the latest ray through it (a car that drove off leaves free road behind). A surface of a moving
/// object counts only while it is recent (kMovingSurfaceKeep_us before the scored view): where the
/// object was before, and nobody has looked since, is unseen, not a surface.
class VisibleGroundTruth {
 public:
  /// 'resolution_m' > 0: the map's cell edge.
  VisibleGroundTruth(std::shared_ptr<const GroundTruth> truth, double resolution_m, RadarFieldOfView fov = {});

  /// Casts the rays of a radar at (x, y) heading 'yaw_rad' at 'stamp_us'. Throws InputError naming
  /// the ground truth's static.yaml when the field of view reaches beyond the raster.
  void AddScan(std::int64_t stamp_us, double x_m, double y_m, double yaw_rad);
  /// The same check alone: throws the InputError AddScan would for a radar at (x, y).
  void CheckCovers(std::int64_t stamp_us, double x_m, double y_m) const;

  /// A VisibleLabel for every cell of 'view', from the world cell its centre lies in.
  void Label(const EgoGrid& view, std::vector<std::uint8_t>& labels) const;

  [[nodiscard]] std::size_t scans() const { return scans_; }
  [[nodiscard]] double resolution_m() const { return res_; }

  /// How long a moving object's surface stays a surface without a new ray: one fused frame of
  /// 13 Hz radars and a little (the map's dynamic layer forgets with τ = 0.1 s).
  static constexpr std::int64_t kMovingSurfaceKeep_us = 100000;
  /// How far behind a ray's first occupied cell its cells count as hidden (leaked_free): a facade
  /// and the building behind it, not every block out to the range gate.
  static constexpr double kHiddenDepth_m = 10.0;

 private:
  [[nodiscard]] bool Inside(std::int64_t cx, std::int64_t cy) const { return cx >= 0 && cy >= 0 && cx < w_ && cy < h_; }
  std::shared_ptr<const GroundTruth> truth_;
  double res_;
  RadarFieldOfView fov_;
  std::int64_t gx0_ = 0, gy0_ = 0, w_ = 0, h_ = 0;  // the grid: world cells gx0 .. gx0 + w - 1
  std::vector<std::uint8_t> occupied_;              // static occupancy at res_; bit 1: a box this scan
  std::vector<std::uint8_t> labels_;                // VisibleLabel, or kMovingSurface
  std::vector<std::int64_t> seen_us_;               // when a kMovingSurface cell was seen
  static constexpr std::uint8_t kMovingSurface = 3;
  std::vector<std::size_t> box_cells_;                 // cells marked by this scan's boxes
  std::vector<OrientedBox> boxes_;                     // this scan's moving objects
  std::vector<double> ray_sin_, ray_cos_, ray_range_;  // per ray, sensor frame
  double max_range_m_ = 0.0;
  std::size_t scans_ = 0;
};

}  // namespace parmg
