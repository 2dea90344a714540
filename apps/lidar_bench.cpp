// SPDX-License-Identifier: BSD-3-Clause
// parmg bench --lidar: fusion and fog on a simulated scene, frames per second and by stage.
#include "lidar_bench.hpp"

#include <algorithm>
#include <iostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "fog_bench.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/lidar/fusion.hpp"
#include "parmg/sim/simulate.hpp"
#include "scratch_dir.hpp"

namespace parmg::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

struct Stage {
  const char* name;
  double lidar::FusionTimings::*field;
};

const std::vector<Stage>& FusionStages() {
  static const std::vector<Stage> stages = {
      {"radar_read", &lidar::FusionTimings::radar_read},   {"integrate", &lidar::FusionTimings::integrate},
      {"map_points", &lidar::FusionTimings::map_points},   {"intensity", &lidar::FusionTimings::intensity},
      {"transform", &lidar::FusionTimings::transform},     {"lidar_read", &lidar::FusionTimings::lidar_read},
      {"lidar_write", &lidar::FusionTimings::lidar_write}, {"other", &lidar::FusionTimings::other}};
  return stages;
}

}  // namespace

int RunLidarBench(const LidarBenchOptions& o) {
  const std::string config_path = o.config.empty() ? DefaultConfig() : ResolveConfig(o.config);
  const ConfigFile config = LoadConfigFile(config_path, o.sets);
  if (!(o.duration_s >= 1.0 && o.duration_s <= 600.0))
    throw InputError("--duration: must lie in [1, 600] s for --lidar");
  lidar::MapPointOptions points;
  points.resolution_m = o.resolution_m;
  lidar::ValidateMapPointOptions(points);
  const ScratchDir tmp("lidar");
  sim::SimulateOptions so;
  so.out = tmp.path / "sim";
  so.seed = o.seed;
  so.duration_s = o.duration_s;
  so.radars = RadarsFromConfig(config);
  std::cerr << fmt::format("bench: simulating {:.0f} s of a street with LiDAR (seed {}) ...\n", o.duration_s, o.seed);
  (void)sim::SimulateDataset(so);

  lidar::FuseRootRequest r;
  r.input = so.out;
  r.config = &config;
  r.config_model = MakeSensorModel(config.model);
  r.points = points;
  r.pictures = lidar::KeyFramePictures::kNone;  // the command's work on the sweeps, not a PNG
  r.jobs = 1;
  // The best of the runs: the whole command's work (sharing the files, every sweep, fusion.json),
  // and the scene's stages.
  lidar::FuseRootResult best;
  for (int run = 0; run < std::max(1, o.runs); ++run) {
    r.out = tmp.path / fmt::format("fused{}", run);
    lidar::FuseRootResult result = lidar::FuseDataroot(r);
    if (!result.failed.empty()) throw InputError("bench --lidar: " + result.failed.front().second);
    if (run == 0 || result.total_s < best.total_s) best = std::move(result);
    std::error_code ec;
    fs::remove_all(r.out, ec);
  }
  const lidar::SceneFusion& scene = best.scenes.at(0);
  const double sweeps = static_cast<double>(scene.frames.size());
  double lidar_points = 0.0, radar_points = 0.0;
  for (const lidar::FrameAlignment& a : scene.frames) {
    lidar_points += static_cast<double>(a.lidar_points);
    radar_points += static_cast<double>(a.radar_points);
  }
  Json doc;
  doc["schema"] = "parmg.bench-lidar/1";
  doc["scene"] = {{"duration_s", o.duration_s},
                  {"seed", o.seed},
                  {"lidar_sweeps", scene.frames.size()},
                  {"radar_scans", scene.radar_scans},
                  {"lidar_points_mean", lidar_points / sweeps},
                  {"radar_points_mean", radar_points / sweeps}};
  Json fusion;
  fusion["resolution_m"] = o.resolution_m;
  fusion["runs"] = std::max(1, o.runs);
  fusion["command_s"] = best.total_s;
  fusion["sweeps_per_s"] = sweeps / best.total_s;
  fusion["scene_sweeps_per_s"] = sweeps / scene.timings.total;
  Json stages;
  for (const Stage& s : FusionStages()) stages[s.name] = scene.timings.*s.field / sweeps * 1e3;
  fusion["stages_ms_per_sweep"] = stages;
  doc["fusion"] = fusion;
  // The fog: parmg fog's per-file work (read, fog at the thesis's lightest beta, write), its own
  // simulated scene of the same length and seed.
  FogBenchOptions fo;
  fo.duration_s = o.duration_s;
  fo.seed = o.seed;
  const FogBenchResult fog = RunFogBench(fo);
  doc["fog"] = {{"beta", fo.beta},
                {"intensity", lidar::FogIntensityName(fo.intensity)},
                {"passes", fo.passes},
                {"frames", fog.frames},
                {"points_per_frame", fog.points_per_frame},
                {"frames_per_s", fog.frames_per_s},
                {"stages_ms_per_frame", {{"read", fog.read_ms}, {"fog", fog.fog_ms}, {"write", fog.write_ms}}},
                {"total_ms_per_frame", fog.total_ms}};
  if (o.json) {
    std::cout << doc.dump(2) << "\n";
    return 0;
  }
  std::cout << fmt::format(
      "LiDAR bench: a simulated {:.0f} s scene, {} LiDAR sweeps ({:.0f} points each) and {} radar scans; one core, "
      "files read and written, best of {} runs\n\n",
      o.duration_s, scene.frames.size(), lidar_points / sweeps, scene.radar_scans, std::max(1, o.runs));
  std::cout << fmt::format(
      "fusion at {:.3g} m: {:.0f} sweeps/s for the whole command ({:.2f} s, every file shared and "
      "written), {:.0f} sweeps/s in the scene; {:.0f} radar points a sweep\n",
      o.resolution_m, sweeps / best.total_s, best.total_s, sweeps / scene.timings.total, radar_points / sweeps);
  std::cout << "  ms a sweep:";
  for (const Stage& s : FusionStages()) std::cout << fmt::format(" {} {:.3f}", s.name, stages[s.name].get<double>());
  std::cout << "\n\n";
  PrintFogBench(fog, fo, std::cout);
  return 0;
}

}  // namespace parmg::cli
