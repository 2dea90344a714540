// SPDX-License-Identifier: BSD-3-Clause
// What an input path holds, and what its scenes are scored against: the one place `parmg map`,
// `map --status` and `bench --quality --dataroot` open an input (a nuScenes dataroot, a sequence
// directory or a spinning radar's folder) and attach a reference to a scene.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "parmg/io/config_file.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/pipeline/scene_run.hpp"

namespace parmg::pipeline {

/// A scene of the input by the name its output folder has (for a sequence directory, the folder's
/// name until sequence.yaml is read), and how to read it.
using SceneJob = std::pair<std::string, std::function<SceneInput()>>;

/// What scenes are scored against: nothing extra (the ground truth where a nuScenes root has it),
/// the drive's own LiDAR, or a spinning radar's own dense scans.
enum class ReferenceKind { kTruth, kLidar, kRadar };

/// `--reference truth|lidar|radar`; InputError naming the value otherwise.
ReferenceKind ParseReferenceKind(const std::string& text);

/// The scenes of an input path, each read on demand.
class SceneSources {
 public:
  /// Opens 'input': a sequence directory (sequence.yaml), a spinning-radar folder (radar.timestamps
  /// or Navtech_Polar.txt) or a nuScenes dataroot ('version'/), whose scenes are 'scene_names' or,
  /// when empty, all. 'config' gives a spinning radar's detection and range gate. InputError naming
  /// the path when it is none of these, or when 'reference' needs what it does not hold.
  SceneSources(const std::filesystem::path& input, const std::string& version,
               const std::vector<std::string>& scene_names, const ConfigFile& config, ReferenceKind reference);

  [[nodiscard]] const std::vector<SceneJob>& jobs() const { return jobs_; }
  /// The dataroot's tables (null unless the input is a nuScenes dataroot).
  [[nodiscard]] const NuScenesDataset* dataset() const { return dataset_.get(); }
  [[nodiscard]] ReferenceKind reference() const { return reference_; }
  /// Whether the input is a spinning radar's folder, whose scenes' reading depends on the config.
  [[nodiscard]] bool spinning() const { return spinning_; }

  /// Sets what 'in' is scored against in 'extras', as `parmg map` scores it: the ground truth's
  /// folder (truth, where `INPUT/parmg_ground_truth/<scene>/static.yaml` exists), the LiDAR-visible
  /// reference's input (lidar; or why not, in extras.not_scored) or the dense scans (radar). The
  /// ground truth itself is not read: that is the run's to do (GroundTruth is large).
  void AttachReference(const SceneInput& in, SceneExtras& extras) const;

 private:
  std::filesystem::path input_;
  ConfigFile config_;
  ReferenceKind reference_;
  std::unique_ptr<NuScenesDataset> dataset_;
  bool spinning_ = false;
  std::vector<SceneJob> jobs_;
};

/// The ground truth a nuScenes scene is scored against (`INPUT/parmg_ground_truth/<scene>/` when
/// it holds static.yaml), or "".
std::string GroundTruthPath(const std::filesystem::path& input, const SceneInput& in);

}  // namespace parmg::pipeline
