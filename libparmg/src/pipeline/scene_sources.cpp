// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/pipeline/scene_sources.hpp"

#include <system_error>

#include "parmg/core/error.hpp"
#include "parmg/io/navtech_polar.hpp"

namespace parmg::pipeline {
namespace fs = std::filesystem;

ReferenceKind ParseReferenceKind(const std::string& text) {
  if (text == "truth") return ReferenceKind::kTruth;
  if (text == "lidar") return ReferenceKind::kLidar;
  if (text == "radar") return ReferenceKind::kRadar;
  throw InputError("--reference " + text + ": expected truth, lidar or radar");
}

SceneSources::SceneSources(const fs::path& input, const std::string& version,
                           const std::vector<std::string>& scene_names, const ConfigFile& config,
                           ReferenceKind reference)
    : input_(input), config_(config), reference_(reference) {
  std::error_code ec;
  if (!fs::exists(input, ec)) throw InputError(input.string() + ": no such file or folder");
  // 1. What the path holds, by its contents.
  if (fs::is_regular_file(input / "sequence.yaml", ec)) {
    jobs_.emplace_back(input.filename().string(), [input] { return FromSequence(input); });
  } else if (NavtechLayoutOf(input)) {
    spinning_ = true;
    const SpinningRadarConfig spinning = config.spinning;
    const double gate_m = config.mapper.filter.max_range_m;
    jobs_.emplace_back(fs::absolute(input).lexically_normal().filename().string(),
                       [input, spinning, gate_m] { return FromNavtech(input, spinning, gate_m); });
  } else if (fs::is_directory(input / version, ec)) {
    dataset_ = std::make_unique<NuScenesDataset>(input, version);
    const std::vector<std::string> names = scene_names.empty() ? dataset_->SceneNames() : scene_names;
    for (const std::string& name : names) {
      const NuScenesDataset* data = dataset_.get();
      jobs_.emplace_back(name, [data, name] { return FromNuScenes(*data, name); });
    }
  } else {
    throw InputError(input.string() +
                     ": neither a sequence directory (sequence.yaml), a spinning-radar folder "
                     "(radar.timestamps or Navtech_Polar.txt) nor a nuScenes dataroot (" +
                     version + "/)");
  }
  // 2. Whether it holds what the reference is made from.
  if (reference == ReferenceKind::kRadar && !spinning_)
    throw InputError(input.string() + ": --reference radar needs a spinning-radar folder (its own dense scans)");
  if (reference == ReferenceKind::kLidar && !dataset_ && !spinning_)
    throw InputError(input.string() +
                     ": --reference lidar needs a nuScenes dataroot with LIDAR_TOP sweeps or a RADIATE folder "
                     "with velo_lidar/");
}

void SceneSources::AttachReference(const SceneInput& in, SceneExtras& extras) const {
  extras.ground_truth_path.clear();
  switch (reference_) {
    case ReferenceKind::kTruth:
      extras.ground_truth_path = GroundTruthPath(input_, in);
      break;
    case ReferenceKind::kRadar:
      extras.scan_reference =
          std::make_shared<const DenseScanReference>(OpenNavtechFolder(input_, config_.spinning.range_step_m),
                                                     config_.spinning.min_range_m, config_.mapper.filter.max_range_m);
      break;
    case ReferenceKind::kLidar:
      if (dataset_) {
        extras.lidar_reference = LidarReferenceFor(*dataset_, in.name, &extras.not_scored);
      } else {
        extras.lidar_reference = in.lidar;  // the folder's own stream (RADIATE's velo_lidar)
        if (!in.lidar) extras.not_scored = in.no_lidar;
      }
      break;
  }
}

std::string GroundTruthPath(const fs::path& input, const SceneInput& in) {
  if (in.format != "nuscenes") return "";
  const fs::path gt = input / "parmg_ground_truth" / in.name;
  std::error_code ec;
  return fs::is_regular_file(gt / "static.yaml", ec) ? gt.string() : "";
}

}  // namespace parmg::pipeline
