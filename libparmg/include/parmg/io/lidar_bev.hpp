// SPDX-License-Identifier: BSD-3-Clause
// Bird's-eye pictures of LiDAR sweeps for people (`parmg fog`, `parmg fuse`): the points seen from
// above in the sensor frame, coloured by intensity, radar points (ring == kRadarRing) as marks, the
// ego vehicle outlined, range rings and a caption. Written atomically as PNG.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "parmg/io/lidar_pcd_bin.hpp"

namespace parmg {

/// How a bird's-eye picture looks. The picture is the sensor frame's x-y plane seen from above,
/// turned so that the vehicle's forward ('forward_deg') points up. nuScenes's LIDAR_TOP has x to
/// the vehicle's right and y forward (its calibrated_sensor rotation is a -90 degree yaw from the
/// ego frame, whose x is forward), so by default +y is up and +x right.
struct LidarBevStyle {
  int pixels = 800;            ///< side of the (square) picture
  double half_width_m = 50.0;  ///< metres from the sensor to the picture's edges
  double ring_step_m = 10.0;   ///< range rings every this many metres, labelled; 0: none
  double max_intensity = 255;  ///< top of the colour scale (values above are clipped)
  bool log_intensity = true;   ///< colour by log(1 + I) (nuScenes: median 12 of 0..255), else linear
  int point_pixels = 2;        ///< side of a LiDAR point's square
  int radar_pixels = 7;        ///< side of a radar point's mark
  double min_z_m = -1e9;       ///< points outside [min_z_m, max_z_m] (the sensor frame) are left out
  double max_z_m = 1e9;
  double forward_deg = 90.0;       ///< the vehicle's forward in the sensor frame, degrees from +x to +y
  double vehicle_length_m = 4.08;  ///< the ego outline (Renault Zoe), centred at ...
  double vehicle_width_m = 1.73;
  double vehicle_ahead_m = 0.35;              ///< ... this far ahead of the sensor (nuScenes: LIDAR_TOP 0.94 m ahead
                                              ///< of the rear axle, the car's middle 1.29 m)
  std::string caption;                        ///< top left; plain ASCII (OpenCV's fonts have no Greek)
  std::string intensity_label = "intensity";  ///< under the colour bar, e.g. "intensity (raw 0..255)"
  bool colour_bar = true;
};

/// One picture; InputError naming 'path' if it cannot be written.
void WriteLidarBevPng(const std::filesystem::path& path, const std::vector<LidarPoint>& points,
                      const LidarBevStyle& style = {});

/// Several clouds side by side, each drawn as WriteLidarBevPng draws it with its own caption
/// (style.caption is ignored), e.g. the thesis's figure 5.12: the clear sweep and each fog
/// density. 'captions' has one entry per cloud; InputError naming 'path' otherwise.
void WriteLidarBevMontage(const std::filesystem::path& path, const std::vector<const std::vector<LidarPoint>*>& clouds,
                          const std::vector<std::string>& captions, const LidarBevStyle& style = {});

}  // namespace parmg
