// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "parmg/core/ego_view.hpp"

namespace parmg {

/// Writes a file atomically: 'write' fills a temporary file in the same folder, which is then
/// renamed over 'path', so a reader never sees half a file and an interrupted run leaves none.
/// Throws InputError naming 'path' if the folder cannot be written or 'write' fails.
void WriteFileAtomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

/// The same for writers that take a file name (PCL, OctoMap): 'write' writes the temporary path it
/// is given and returns whether it succeeded.
void WriteFileAtomicallyAt(const std::filesystem::path& path,
                           const std::function<bool(const std::filesystem::path& temporary)>& write);

/// Whether process 'pid' of this host still runs: it exists and is not a zombie (killed, not yet
/// reaped); this process always runs, a pid <= 0 never. What StagedFolder's cleanup trusts.
bool ProcessRuns(long pid);

/// A folder written under a hidden name beside its final one and moved into place whole by
/// Commit(), so that a reader (or a rerun) sees either the old folder or the new one, never a
/// half-written one. The staging folder is `.<name>.partial.<pid>.<n>` in the same parent; one a
/// killed process left behind (its pid no longer runs) is removed when the next StagedFolder of
/// the same name is made. Destroyed uncommitted, it removes what it wrote and leaves 'path' as it was.
class StagedFolder {
 public:
  /// Creates the staging folder; InputError naming it if it cannot be made.
  explicit StagedFolder(std::filesystem::path path);
  ~StagedFolder();
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;

  /// Where to write.
  [[nodiscard]] const std::filesystem::path& staging() const { return staging_; }
  /// 'message' with the staging folder's path replaced by the final one: an error naming a file
  /// being written names it where it would have been.
  [[nodiscard]] std::string AtFinalPlace(std::string message) const;
  /// Replaces 'path' (and whatever it held) with the staging folder; InputError if it cannot.
  void Commit();

 private:
  std::filesystem::path path_, staging_;
  bool committed_ = false;
};

/// The probabilities as a NumPy .npy file: float32, shape (size, size), C order, row 0 = the
/// farthest ahead, column 0 = the farthest left (numpy.load reads it).
void WriteNpy(const std::filesystem::path& path, const EgoGrid& view);

/// A ROS map_server map: `<stem>.pgm` (gray = round(255·(1 − p)): black occupied, white free) and
/// `<stem>.yaml` (resolution, origin of the lower-left pixel, negate 0, occupied/free thresholds
/// equal to the cell-state thresholds). The map frame: x to the image's right (the vehicle's
/// right), y up (forward), the reference view at (0, 0).
void WriteRosMap(const std::filesystem::path& pgm_path, const EgoGrid& view,
                 const CellStateThresholds& thresholds = {});

/// How the PNG for people looks.
struct PngStyle {
  int min_pixels = 600;            ///< Small grids are enlarged (whole pixels per cell) to at least this.
  double vehicle_length_m = 4.08;  ///< Drawn centred on the reference view (Renault Zoe).
  double vehicle_width_m = 1.73;
  double scale_bar_m = 10.0;
};

/// A PNG a person reads at a glance: empty cells in blues (darker = surer), unknown in grey,
/// occupied in orange to dark red; the vehicle outlined with its heading; a metre scale bar.
void WritePng(const std::filesystem::path& path, const EgoGrid& view, const CellStateThresholds& thresholds = {},
              const PngStyle& style = {});

/// The view as WritePng draws it with points of the world frame (x, y) over it as small marks, e.g.
/// the LiDAR's returns over the radar map (final_lidar.png); points outside the view are left out.
void WritePngWithPoints(const std::filesystem::path& path, const EgoGrid& view,
                        const std::vector<Eigen::Vector2d>& world_points, const std::string& caption,
                        const CellStateThresholds& thresholds = {}, const PngStyle& style = {});

/// Several views in one PNG, side by side, each drawn as WritePng draws it with its caption above
/// it (e.g. the demo's three configurations). 'captions' has one entry per view.
void WritePngSideBySide(const std::filesystem::path& path, const std::vector<const EgoGrid*>& views,
                        const std::vector<std::string>& captions, const CellStateThresholds& thresholds = {},
                        const PngStyle& style = {});

/// An animation of ego views for people: MP4 (H.264, or MPEG-4 where the FFmpeg backend lacks
/// it) at a fixed frame rate, every frame drawn as WritePng draws it, with an optional caption.
/// Written to a temporary file and renamed by Close(); destroyed unclosed, it leaves nothing.
class MapVideo {
 public:
  MapVideo(const std::filesystem::path& path, double fps, const PngStyle& style = {});
  ~MapVideo();
  MapVideo(const MapVideo&) = delete;
  MapVideo& operator=(const MapVideo&) = delete;

  /// Appends a frame; every frame must have the size of the first.
  void Add(const EgoGrid& view, const std::string& caption = "", const CellStateThresholds& thresholds = {});
  /// Finishes the file and moves it into place; InputError if there are no frames.
  void Close();
  [[nodiscard]] std::size_t frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace parmg
