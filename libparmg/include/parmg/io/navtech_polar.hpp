// SPDX-License-Identifier: BSD-3-Clause
// Spinning-radar folders as they ship (docs/spinning-radar.md): Oxford-format polar PNGs
// (Oxford Radar RobotCar; Boreas and MulRan share the layout) and RADIATE's Navtech_Polar, with
// their pose sources.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace parmg {

struct LidarReferenceInput;
struct EgoGrid;

enum class NavtechLayout {
  kOxford,   ///< radar/<stamp>.png (a row per azimuth: 8 bytes stamp, 2 counter, 1 valid, then power), radar.timestamps
  kRadiate,  ///< Navtech_Polar/<frame>.png (a row per range bin, a column per azimuth), Navtech_Polar.txt
};

/// One sweep: a row of power per azimuth, when and where it points.
struct NavtechSweep {
  std::filesystem::path file;
  std::int64_t stamp_us = 0;             ///< the sweep's stamp (Oxford: its first azimuth's; RADIATE: its line's)
  std::vector<std::int64_t> azimuth_us;  ///< when each azimuth was swept
  std::vector<double> azimuth_rad;       ///< clockwise from forward seen from above, in [0, 2π)
  std::int32_t range_bins = 0;           ///< power values per azimuth
  std::vector<std::uint8_t> power;       ///< azimuths × range_bins
  [[nodiscard]] const std::uint8_t* Row(std::size_t a) const {
    return power.data() + a * static_cast<std::size_t>(range_bins);
  }
};

/// A spinning-radar folder: its sweeps in time order and what places them.
struct NavtechFolder {
  NavtechLayout layout = NavtechLayout::kOxford;
  std::filesystem::path dir;
  std::string name;               ///< the folder's name
  double range_step_m = 0.0;      ///< metres per range bin; bin k lies k·step out
  bool range_step_given = false;  ///< by the config: then an Oxford-layout PNG of any width is read (Boreas, MulRan)
  std::vector<std::filesystem::path> files;
  std::vector<std::int64_t> stamps_us;
  std::filesystem::path stamps_file;  ///< radar.timestamps | Navtech_Polar.txt
  std::filesystem::path pose_file;    ///< gt/radar_odometry.csv | derived/kiss_icp_lidar_poses.txt | ego_poses.csv
  double sweep_period_s = 0.25;       ///< RADIATE: the median gap between stamps (an azimuth's time is spread over it)
  double pose_time_offset_s = 0.0;    ///< RADIATE: the LiDAR's sync offset (config/config.yaml sync.lidar)
};

/// The layout a folder holds, recognised by its files: radar.timestamps and radar/ (Oxford), or
/// Navtech_Polar.txt and Navtech_Polar/ (RADIATE); none otherwise.
std::optional<NavtechLayout> NavtechLayoutOf(const std::filesystem::path& dir);

/// Lists a folder's sweeps from its stamps file. 'range_step_m' > 0 overrides the format's own
/// (Oxford: 0.0432 m, for 3779-pixel rows; RADIATE: config/config.yaml range_res, else 0.173611 m).
/// InputError naming the file and line: a stamps file that lists a missing image or stamps that do
/// not increase, a missing pose source.
NavtechFolder OpenNavtechFolder(const std::filesystem::path& dir, double range_step_m = 0.0);

/// Reads sweep 'index'. InputError naming the file (and row): an unreadable or truncated PNG, a
/// width that is not the format's, azimuth counters that do not increase, stamps that go
/// backwards, a first stamp out of step with the stamps file.
NavtechSweep ReadNavtechSweep(const NavtechFolder& folder, std::size_t index);

/// The radar's world pose over time (x forward, y left, z up), interpolated by MRPT (linear
/// position, SLERP rotation) between the pose source's samples, never extrapolated.
class RadarPoseTrack {
 public:
  RadarPoseTrack();
  ~RadarPoseTrack();
  RadarPoseTrack(RadarPoseTrack&&) noexcept;
  RadarPoseTrack& operator=(RadarPoseTrack&&) noexcept;
  void Add(std::int64_t t_us, const Eigen::Isometry3d& world_from_radar);
  [[nodiscard]] bool Covers(std::int64_t t_us) const;
  /// The pose at t; InputError naming 'what' (a file) when t lies outside the samples.
  [[nodiscard]] Eigen::Isometry3d At(std::int64_t t_us, const std::string& what) const;
  [[nodiscard]] std::int64_t first_us() const;
  [[nodiscard]] std::int64_t last_us() const;
  std::filesystem::path file;

 private:
  friend RadarPoseTrack ReadNavtechPoses(const NavtechFolder& folder);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The folder's poses: Oxford's ground-truth radar odometry chained (gt/radar_odometry.csv, each
/// row the later scan in the earlier one's frame, at source_radar_timestamp), RADIATE's LiDAR
/// odometry turned into the radar's axes (derived/kiss_icp_lidar_poses.txt, LiDAR x right y
/// forward, its times plus the LiDAR sync offset), or a plain ego_poses.csv (timestamp_us, x, y,
/// z, qw, qx, qy, qz; the radar at the ego origin), which wins where present.
RadarPoseTrack ReadNavtechPoses(const NavtechFolder& folder);

/// RADIATE's LiDAR as the stream of the LiDAR-visible reference (parmg/io/lidar_reference.hpp):
/// the frames velo_lidar.txt stamps (frames without a stamp are left out, and so are those whose
/// file is missing), each at its stamp plus the LiDAR's sync offset on the radar's clock, placed
/// by 'poses' (the radar's) with the LiDAR's axes (x right, y forward) turned into the radar's and
/// the ground, 2.1 m below the LiDAR (shared/data/radiate_fog_6_0/README.md), at the ego frame's
/// z = 0. Null, with 'why' set, for a folder without velo_lidar.txt or a usable frame; no
/// annotations (moving things are freed by the rays that follow them, lidar_reference.hpp).
std::shared_ptr<const LidarReferenceInput> RadiateLidarStream(const NavtechFolder& folder, const RadarPoseTrack& poses,
                                                              std::string* why);

/// A reference from the radar's own scans (shared/tools/score-radar-scan's idea, docs/spinning-radar.md):
/// for a view, the sweep it stands in (the latest stamp not after the view's), every bin between
/// min_range_m and max_range_m placed by the pose at its azimuth's time and max-splatted onto the
/// view's cells; of the cells a bin reached, those at least as strong as the (1 - strong_fraction)
/// quantile and stronger than the weak_fraction quantile are surfaces (kVisibleSurface), those
/// weaker than the weak_fraction quantile free (kVisibleFree), the rest and the cells no bin
/// reached unseen. It says what this radar returns strongly from, not what stands there: a
/// radar's view of a radar's map.
class DenseScanReference {
 public:
  DenseScanReference(NavtechFolder folder, double min_range_m, double max_range_m, double strong_fraction = 0.05,
                     double weak_fraction = 0.5);
  /// A VisibleLabel for every cell of 'view'. InputError naming the sweep's file if it cannot be read.
  void Label(const EgoGrid& view, std::vector<std::uint8_t>& labels) const;

 private:
  NavtechFolder folder_;
  RadarPoseTrack poses_;
  double min_range_m_, max_range_m_, strong_, weak_;
};

}  // namespace parmg
