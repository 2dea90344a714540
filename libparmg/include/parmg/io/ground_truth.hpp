// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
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

/// A ground-truth folder, read back; labels ego views with it.
class GroundTruth {
 public:
  /// Throws InputError naming the file (and line, key or value) that is missing or malformed.
  explicit GroundTruth(const std::filesystem::path& dir);

  /// Occupancy labels (1 = occupied) for every cell of 'view' at its stamp and pose: the static
  /// raster at the cell centre, and the boxes of the moving objects interpolated at the stamp.
  void Label(const EgoGrid& view, std::vector<std::uint8_t>& occupied) const;

  [[nodiscard]] const GroundTruthRaster& raster() const { return raster_; }
  [[nodiscard]] std::size_t tracks() const { return tracks_.size(); }

 private:
  GroundTruthRaster raster_;
  std::map<std::string, std::vector<GroundTruthObject>> tracks_;  // by instance, in time order
};

}  // namespace parmg
