// SPDX-License-Identifier: BSD-3-Clause
// `parmg fog` (docs/fog.md): a nuScenes dataroot in, one dataroot per fog density out, in which
// the LIDAR_TOP sweeps of the chosen scenes carry synthetic fog and every other file (tables,
// radar, cameras) is the input's own, shared by hard links.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "parmg/io/derived_root.hpp"
#include "parmg/lidar/fog.hpp"

namespace parmg::lidar {

/// The thesis's fog densities [1/m] (visibilities 50, 37.3, 29.7, 25 m).
inline const std::vector<double> kThesisBetas = {0.05, 0.067, 0.084, 0.1};

/// The output's marker and summary, relative to the output folder.
inline constexpr const char* kFogMarker = "parmg_fog.json";

/// Which key frames get bird's-eye pictures (`parmg fog` into `<out>/parmg_fog/`, `parmg fuse`
/// into `<out>/parmg_fusion/<scene>/`).
enum class KeyFramePictures {
  kNone,
  kMiddle,  ///< each scene's middle key frame (fog: clear and every beta side by side)
  kAll,     ///< every key frame
};
/// "none", "middle" or "all"; InputError naming 'what' and the value otherwise.
KeyFramePictures ParseKeyFramePictures(const std::string& name, const std::string& what);

/// Parses "0.05,0.067": numbers > 0, no duplicates, at least one; InputError naming 'what' and the
/// value for an empty list or item, a value that is not a number, <= 0, not finite or given twice.
std::vector<double> ParseBetaList(const std::string& text, const std::string& what = "--beta");
/// The output folder of a beta: "beta_" and its shortest decimal text ("beta_0.067").
std::string BetaFolder(double beta);

struct FogRootOptions {
  std::filesystem::path input;  ///< a nuScenes dataroot
  std::filesystem::path out;    ///< gets beta_<b>/ per beta, parmg_fog/ (pictures), parmg_fog.json
  std::string version = "v1.0-mini";
  std::vector<double> betas = kThesisBetas;
  std::vector<std::string> scenes;  ///< empty: every scene
  FogOptions model;                 ///< beta is taken from 'betas'
  int jobs = 1;                     ///< files fogged in parallel; the output does not depend on it
  KeyFramePictures pictures = KeyFramePictures::kMiddle;
};

/// One beta's output.
struct FogRootBeta {
  double beta = 0.0;
  std::string folder;  ///< relative to out
  FogStats stats;
  MirrorStats mirror;
};

struct FogRootReport {
  std::vector<std::string> scenes;                          ///< fogged, in the order asked
  std::vector<std::pair<std::string, std::string>> failed;  ///< scene, its one-line error
  std::size_t files = 0;                                    ///< LIDAR_TOP files fogged (per beta), of the scenes fogged
  std::size_t key_frames = 0;
  std::vector<FogRootBeta> betas;               ///< statistics over the scenes fogged
  std::vector<std::filesystem::path> pictures;  ///< relative to out
};

/// Progress: 'file' after each input file (all its betas written, or the file failed or was
/// skipped; from any thread, one at a time), 'scene' when the last file of a scene is done (and
/// its pictures), 'failed' instead when the scene failed (its files removed again).
struct FogRootProgress {
  std::function<void(std::size_t done, std::size_t files)> file;
  std::function<void(const std::string& scene, std::size_t files)> scene;
  std::function<void(const std::string& scene, const std::string& error)> failed;
};

/// Makes the foggy dataroots. The whole output folder is written under a staging name and moved
/// into place at the end, so a failure of the run (a folder that cannot be made, a kill) leaves it
/// as it was (absent, or a previous output). InputError, before anything is written, for bad betas
/// or options, an output inside the input (CheckDerivedRoot), an unknown scene, a root whose chosen
/// scenes have no LIDAR_TOP sweeps. A scene one of whose files cannot be read (missing, truncated,
/// not finite) or written, or whose pictures cannot be made, fails on its own: it is listed in
/// 'failed' and parmg_fog.json's "failed" with its error (naming the file), its LIDAR_TOP files are
/// left out of every beta root (no half scene), its statistics and pictures are left out, and the
/// other scenes are fogged and published (even when every scene failed, as `parmg fuse` does).
/// The LIDAR_TOP files of scenes not chosen are left out of the output (a foggy root never holds
/// clear LiDAR); so is every other file under samples/LIDAR_TOP* and sweeps/LIDAR_TOP*.
FogRootReport FogDataroot(const FogRootOptions& options, const FogRootProgress& progress = {});

}  // namespace parmg::lidar
