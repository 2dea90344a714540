// SPDX-License-Identifier: BSD-3-Clause
// parmg fuse: a nuScenes dataroot whose LIDAR_TOP sweeps carry the radar map's points (docs/lidar.md).
#include <iostream>
#include <map>
#include <memory>

#include <fmt/format.h>

#include "commands.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/lidar/fusion.hpp"
#include "progress.hpp"

namespace parmg::cli {
namespace {

struct FuseOptions {
  std::string input;
  std::string out;
  std::string config = DefaultConfig();
  std::vector<std::string> sets;
  std::vector<std::string> scenes;
  std::string version = "v1.0-mini";
  int jobs = 1;
  std::string sync = "causal";
  std::string intensity = "quantile";
  std::vector<float> band = {0.45F, 0.55F};
  std::string bev = "middle";
  lidar::MapPointOptions points;
};

}  // namespace

Action RegisterFuse(CLI::App& app) {
  auto opt = std::make_shared<FuseOptions>();
  CLI::App* sub = app.add_subcommand(
      "fuse",
      "Write a nuScenes dataroot whose LIDAR_TOP sweeps (key frames and sweeps) hold the LiDAR's points followed by "
      "the radar map's (thesis 5.4.3)");
  sub->add_option("dataroot", opt->input, "nuScenes dataroot with LIDAR_TOP and radar sweeps")->required();
  sub->add_option("--out", opt->out, "The fused dataroot to write (tables and other files shared by hard links)")
      ->required();
  sub->add_option("--scene", opt->scenes, "Scene to fuse (repeatable; default: all)");
  sub->add_option("--version", opt->version, "nuScenes version folder")->capture_default_str();
  AddConfigOptions(sub, opt->config, opt->sets, "the radar map's settings (its grid.resolution_m is --resolution's)");
  sub->add_option("--jobs", opt->jobs, "Scenes fused at the same time")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  sub->add_option("--sync", opt->sync,
                  "causal: the map of every radar scan up to the LiDAR's time, at the LiDAR's pose; nearest: the "
                  "thesis's rule, the map of the nearest radar sample (a RADAR_FRONT scan; the earlier on a tie), "
                  "taken as the LiDAR's")
      ->capture_default_str()
      ->check(CLI::IsMember({"causal", "nearest"}));
  sub->add_option("--resolution", opt->points.resolution_m, "The radar map's cell [m] (the thesis: 0.15)")
      ->capture_default_str();
  sub->add_option("--downsample", opt->points.downsample, "Blocks of N x N cells become one point (the thesis: 2)")
      ->capture_default_str();
  sub->add_option("--band", opt->band, "The uncertainty band dropped, low,high (the thesis: 0.45,0.55)")
      ->delimiter(',')
      ->expected(2);
  sub->add_flag("--keep-empty", opt->points.keep_empty, "Also add the empty blocks, on the road (z = 0)");
  sub->add_option("--intensity", opt->intensity,
                  "quantile: the radar points take the sweep's LiDAR intensities at their probability ranks; "
                  "median: the sweep's median intensity")
      ->capture_default_str()
      ->check(CLI::IsMember({"quantile", "median"}));
  sub->add_option("--bev", opt->bev,
                  "Bird's-eye PNGs of fused key frames in parmg_fusion/<scene>/: none, middle (each scene's middle "
                  "key frame) or all")
      ->capture_default_str();
  return [opt]() {
    const ConfigFile config = LoadConfig(opt->config, opt->sets);
    lidar::FuseRootRequest r;
    r.input = opt->input;
    r.out = opt->out;
    r.version = opt->version;
    r.scenes = opt->scenes;
    r.config = &config;
    r.sync = opt->sync == "nearest" ? lidar::SyncRule::kNearest : lidar::SyncRule::kCausal;
    r.points = opt->points;
    r.points.band_low = opt->band.at(0);
    r.points.band_high = opt->band.at(1);
    r.points.intensity = opt->intensity == "median" ? lidar::IntensityRule::kMedian : lidar::IntensityRule::kQuantile;
    r.jobs = opt->jobs;
    r.pictures = lidar::ParseKeyFramePictures(opt->bev, "--bev");
    ConfigFile recorded = config;
    recorded.mapper.resolution_m = r.points.resolution_m;
    r.config_json = EffectiveConfigJson(recorded);
    // Made here, in one thread: reading ModelParams is not thread-safe.
    r.config_model = MakeSensorModel(config.model);
    for (const SensorMount& m : config.sensors) {
      if (m.has_model) r.sensor_models[m.name] = {MakeSensorModel(m.model), m.model.name, SensorModelLabel(m.model)};
    }
    Progress progress;
    r.on_line = [&](const std::string& line) { progress.Line(line); };
    r.on_progress = [&](const std::string& scene, std::size_t done, std::size_t total) {
      if (done % 20 == 0 || done == total) progress.Status(scene, done, total, 0.0);
    };
    const lidar::FuseRootResult result = lidar::FuseDataroot(r);
    std::size_t sweeps = 0;
    for (const lidar::SceneFusion& f : result.scenes) sweeps += f.frames.size();
    std::cout << fmt::format(
        "fused {} of {} scene(s), {} LiDAR sweeps, into {} ({} files shared, {:.1f} s, {:.0f} sweeps/s){}\n",
        result.scenes.size(), result.scenes.size() + result.failed.size(), sweeps, opt->out, result.shared_files,
        result.total_s, result.total_s > 0 ? static_cast<double>(sweeps) / result.total_s : 0.0,
        result.failed.empty() ? ""
                              : fmt::format("; {} failed: their LIDAR_TOP files are left out", result.failed.size()));
    return result.failed.empty() ? 0 : 1;
  };
}

}  // namespace parmg::cli
