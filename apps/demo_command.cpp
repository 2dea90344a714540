// SPDX-License-Identifier: BSD-3-Clause
// parmg demo: the main job on an embedded default. Simulates one street scene in nuScenes layout,
// maps it as `parmg map` would, scores it against the simulator's ground truth and writes the maps,
// an animation, the metrics and the 3D exports.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/io/lidar_bev.hpp"
#include "parmg/io/lidar_pcd_bin.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/lidar/fog.hpp"
#include "parmg/lidar/fog_root.hpp"
#include "parmg/lidar/fusion.hpp"
#include "parmg/pipeline/scene_run.hpp"
#include "parmg/sim/simulate.hpp"
#include "progress.hpp"

namespace parmg::cli {
namespace {

namespace fs = std::filesystem;
using pipeline::Cycle;
using pipeline::SceneExtras;
using pipeline::SceneSummary;

struct DemoOptions {
  std::string out = "out/demo";
  double resolution_m = 0.25;
  double duration_s = 20.0;
  std::uint64_t seed = 1;
  std::string config = DefaultConfig();
  std::vector<std::string> sets;
  bool lidar = true;
};

// NaN (a score with nothing to count) prints as "-", as summary.json's null.
std::string Fixed(double v, int digits) {
  if (std::isnan(v)) return "-";
  return fmt::format("{:.{}f}", v, digits);
}

// What the demo ran on, for its printout.
struct DemoRun {
  const DemoOptions& opt;
  const sim::SimulatedScene& scene;
  double resolution_m;
  fs::path out, dataset;
};

// The printed tables: cell states of the raw baseline and the three maps, then their scores.
void PrintResults(const DemoRun& run, const SceneSummary& s, const SceneSummary& thesis, const SceneSummary& los,
                  double sim_s, double total_s, std::size_t video_frames) {
  const sim::SimulatedScene& scene = run.scene;
  const GridMetrics& m = s.final_metrics;
  const GridMetrics& raw = s.final_raw_metrics;
  const GridMetrics& tm = thesis.final_metrics;
  const GridMetrics& lm = los.final_metrics;
  const auto cells = static_cast<long long>(s.size_cells);
  const double edge_m = static_cast<double>(cells - 1) * run.resolution_m;
  fmt::print(
      "\nPARMG demo: a simulated {:.0f} s street scene (seed {}), five ARS 408-21 radars, {} sweeps,\n"
      "mapped at {} m: {} x {} cells = {:.0f} m x {:.0f} m around the vehicle.\n\n",
      run.opt.duration_s, run.opt.seed, scene.radar_sweeps, run.resolution_m, cells, cells, edge_m, edge_m);
  const auto row = [](const std::string& label, const std::string& a, const std::string& b, const std::string& c,
                      const std::string& d) { fmt::print("{:<40}{:>12}{:>16}{:>16}{:>16}\n", label, a, b, c, d); };
  row("at the end of the scene", "raw radar", "PARMG", "thesis", "line of sight");
  row("points per fused frame, kept (all ranges)",
      fmt::format("{:.0f} ± {:.0f}", scene.fused_kept_mean, scene.fused_kept_sd), "", "", "");
  row("points per fused frame, kept, within 50 m",
      fmt::format("{:.0f} ± {:.0f}", scene.fused_kept_50m_mean, scene.fused_kept_50m_sd), "", "", "");
  const auto count = [](std::size_t v) { return std::to_string(v); };
  row("occupied cells", count(raw.occupied), count(m.occupied), count(tm.occupied), count(lm.occupied));
  row("empty cells", count(raw.empty), count(m.empty), count(tm.empty), count(lm.empty));
  row("sparsity (share of unknown cells)", Fixed(raw.sparsity, 4), Fixed(m.sparsity, 4), Fixed(tm.sparsity, 4),
      Fixed(lm.sparsity, 4));
  row("entropy [bit per cell]", Fixed(raw.entropy, 4), Fixed(m.entropy, 4), Fixed(tm.entropy, 4), Fixed(lm.entropy, 4));
  fmt::print(
      "\naccuracy against what the ground truth lets the radars see, last key frame (mean over the {} key frames)\n",
      s.accuracy->frames_scored);
  const auto both = [](const SceneSummary& summary, double AccuracyMetrics::*score) {
    return Fixed(summary.accuracy->final.*score, 3) + " (" + Fixed(summary.accuracy->mean_over_frames.*score, 3) + ")";
  };
  using Score = std::pair<std::string, double AccuracyMetrics::*>;
  for (const auto& [label, score] :
       std::vector<Score>{{"occupied precision (within 1 cell)", &AccuracyMetrics::occupied_precision},
                          {"occupied recall (visible surfaces)", &AccuracyMetrics::occupied_recall},
                          {"occupied F1", &AccuracyMetrics::occupied_f1},
                          {"free precision", &AccuracyMetrics::free_precision},
                          {"free recall", &AccuracyMetrics::free_recall},
                          {"coverage (visible cells known)", &AccuracyMetrics::coverage},
                          {"IoU occupied", &AccuracyMetrics::iou_occupied},
                          {"IoU free", &AccuracyMetrics::iou_free},
                          {"mIoU", &AccuracyMetrics::miou},
                          {"ROC AUC (unknown at 0.5)", &AccuracyMetrics::roc_auc}}) {
    row(label, "", both(s, score), both(thesis, score), both(los, score));
  }
  fmt::print(
      "PARMG: config/nuscenes.yaml (the default, docs/radar-ism.md says why); thesis: config/thesis.yaml (the\n"
      "thesis's penetration-aware empty area exactly); line of sight: config/line_of_sight.yaml (LiDAR-style).\n");
  const double per_scan = s.timings.update_ms_median;
  const double per_frame =
      s.timings.update_ms_total / static_cast<double>(std::max<std::size_t>(1, scene.fused_frames));
  fmt::print(
      "\ntime: {:.2f} ms per radar scan (median), {:.2f} ms per fused five-radar frame (mean); simulation {:.1f} s, "
      "whole demo {:.1f} s\n",
      per_scan, per_frame, sim_s, total_s);
  fmt::print(
      "wrote {}: frames/ ({} key frames as PNG, NPY, PGM + YAML), demo.mp4 ({} frames), metrics.csv,\n"
      "summary.json, final.png, final.pcd, final.bt, final.ot, final.gridmap.gz, compare.png (the three final maps),\n"
      "thesis/, line_of_sight/; the simulated nuScenes dataset in {}\n",
      run.out.string(), s.counts.frames, video_frames, run.dataset.string());
}

// What the LiDAR half of the demo made (thesis 5.4): the fused scene and its pictures.
struct LidarDemo {
  std::size_t sweeps = 0;
  double radar_points_mean = 0.0, sweeps_per_s = 0.0;
  std::size_t frame_lidar = 0, frame_radar = 0;
  std::vector<std::size_t> foggy_points;  // the frame's LiDAR points at each beta
};

// Fuses the scene as `parmg fuse` does into <out>/fused, draws its middle key frame
// (fused_frame.png), and that frame's LiDAR clear and at the thesis's four fog densities
// (foggy_frames.png, figure 5.12).
LidarDemo FuseAndFog(const fs::path& dataset, const fs::path& out, const ConfigFile& config,
                     const std::shared_ptr<const SensorModel>& model, const std::string& scene_name,
                     const std::string& version) {
  lidar::FuseRootRequest r;
  r.input = dataset;
  r.out = out / "fused";
  r.version = version;
  r.config = &config;
  r.config_model = model;
  r.pictures = lidar::KeyFramePictures::kNone;
  ConfigFile recorded = config;
  recorded.mapper.resolution_m = r.points.resolution_m;
  r.config_json = EffectiveConfigJson(recorded);
  const lidar::FuseRootResult fused = lidar::FuseDataroot(r);
  if (!fused.failed.empty()) throw InputError("fusing the demo's scene: " + fused.failed.front().second);
  const lidar::SceneFusion& f = fused.scenes.at(0);
  LidarDemo d;
  d.sweeps = f.frames.size();
  for (const lidar::FrameAlignment& a : f.frames) d.radar_points_mean += static_cast<double>(a.radar_points);
  d.radar_points_mean /= static_cast<double>(std::max<std::size_t>(1, d.sweeps));
  d.sweeps_per_s = static_cast<double>(d.sweeps) / f.timings.total;

  const NuScenesDataset data(dataset, version);
  std::vector<NuScenesSweep> keys;
  for (const NuScenesSweep& s : data.Scene(scene_name, "LIDAR_TOP").sweeps) {
    if (s.key_frame) keys.push_back(s);
  }
  const NuScenesSweep& key = keys.at(keys.size() / 2);
  const std::vector<LidarPoint> fused_points = ReadLidarPcdBin(r.out / key.filename);
  const std::vector<LidarPoint> clear = ReadLidarPcdBin(key.file);
  d.frame_lidar = clear.size();
  d.frame_radar = fused_points.size() - clear.size();
  LidarBevStyle style;
  style.caption = fmt::format("{} fused, middle key frame ({:.2g} m blocks, causal sync)", scene_name,
                              r.points.resolution_m * r.points.downsample);
  WriteLidarBevPng(out / "fused_frame.png", fused_points, style);

  const std::vector<double>& betas = lidar::kThesisBetas;
  std::vector<std::vector<LidarPoint>> foggy(betas.size());
  std::vector<const std::vector<LidarPoint>*> shown = {&clear};
  std::vector<std::string> captions = {"clear"};
  for (std::size_t k = 0; k < betas.size(); ++k) {
    lidar::FogOptions fog;
    fog.beta = betas[k];
    lidar::Fogger fogger(fog);
    lidar::FogStats stats;
    fogger.Apply(clear, key.file.filename().string(), foggy[k], stats);
    d.foggy_points.push_back(foggy[k].size());
    shown.push_back(&foggy[k]);
    captions.push_back(fmt::format("beta {} /m (visibility {:.1f} m)", betas[k], lidar::ThesisVisibility(betas[k])));
  }
  LidarBevStyle fog_style;
  fog_style.pixels = 480;
  fog_style.intensity_label = "intensity (raw 0..255)";
  WriteLidarBevMontage(out / "foggy_frames.png", shown, captions, fog_style);
  return d;
}

}  // namespace

Action RegisterDemo(CLI::App& app) {
  auto opt = std::make_shared<DemoOptions>();
  CLI::App* sub = app.add_subcommand(
      "demo", "Simulate one street scene, map it, score it against ground truth, and print what came out");
  sub->add_option("--out", opt->out, "Output folder (the simulated dataset goes to <out>/dataset)")
      ->capture_default_str();
  sub->add_option("--resolution", opt->resolution_m, "Cell edge in metres")->capture_default_str();
  sub->add_option("--duration", opt->duration_s, "Seconds of the simulated scene")->capture_default_str();
  sub->add_option("--seed", opt->seed, "Seed of the simulated scene")->capture_default_str();
  AddConfigOptions(sub, opt->config, opt->sets,
                   "radar mounts, sensor model, grid; --set applies to the thesis and line-of-sight maps too");
  sub->add_flag(
      "--no-lidar", [opt](std::int64_t) { opt->lidar = false; }, "Do not simulate LIDAR_TOP");

  return [opt]() {
    const auto t0 = std::chrono::steady_clock::now();
    if (!(opt->resolution_m > 0.0) || !std::isfinite(opt->resolution_m))
      throw InputError(fmt::format("--resolution {}: must be a positive number of metres", opt->resolution_m));
    // --resolution is a --set that comes first, so an explicit --set grid.resolution_m wins. Every
    // configuration is read before anything is simulated: a bad key fails at once.
    std::vector<std::string> sets = {fmt::format("grid.resolution_m={}", opt->resolution_m)};
    sets.insert(sets.end(), opt->sets.begin(), opt->sets.end());
    const ConfigFile config = LoadConfig(opt->config, sets);
    const double resolution_m = config.mapper.resolution_m;
    // The same scene with the thesis's model and with the LiDAR-style empty area, for comparison.
    struct Comparison {
      std::string preset, label;
      ConfigFile config;
      SceneSummary summary;
      EgoGrid final_view;
    };
    std::vector<Comparison> others = {{"thesis", "thesis", LoadConfig("thesis", sets), {}, {}},
                                      {"line_of_sight", "line of sight", LoadConfig("line_of_sight", sets), {}, {}}};
    const fs::path out = opt->out;
    const fs::path dataset = out / "dataset";
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec || !fs::is_directory(out)) throw InputError(opt->out + ": cannot create the output folder");
    // The demo owns <out>/dataset when it wrote it before (it holds our ground truth).
    if (fs::is_directory(dataset / "parmg_ground_truth", ec)) fs::remove_all(dataset, ec);

    // 1. Simulate.
    sim::SimulateOptions so;
    so.out = dataset;
    so.scenes = 1;
    so.seed = opt->seed;
    so.duration_s = opt->duration_s;
    so.lidar = opt->lidar;
    so.radars = RadarsFromConfig(config);
    std::cerr << fmt::format("simulating {:.0f} s of a street (seed {}) into {} ...\n", opt->duration_s, opt->seed,
                             dataset.string());
    const sim::SimulatedScene scene = sim::SimulateDataset(so).front();
    const auto t_sim = std::chrono::steady_clock::now();

    // 2. Map it as `parmg map` does, with the ground truth and an animation at RADAR_FRONT's rate.
    const NuScenesDataset data(dataset, so.version);
    const pipeline::SceneInput in = pipeline::FromNuScenes(data, scene.name);
    pipeline::SceneRunOptions run;
    run.input_path = dataset.string();
    SceneExtras extras;
    extras.ground_truth_path = (dataset / "parmg_ground_truth" / scene.name).string();
    extras.ground_truth = std::make_shared<const GroundTruth>(extras.ground_truth_path);
    MapVideo video(out / "demo.mp4", so.radar.cycle_hz);
    const std::int64_t start_us = in.cycles.front().stamp_us;
    Progress progress;
    progress.scenes = 1;
    extras.on_progress = progress.For(in.name);
    std::cerr << fmt::format("mapping {} scans at {} m ...\n", in.cycles.size(), resolution_m);
    const std::shared_ptr<const SensorModel> model = MakeSensorModel(config.model);
    EgoGrid final_default;
    const auto keep_final = [&in](EgoGrid& into) {
      return [&in, &into](const EgoGrid& view, const Cycle& cycle) {
        if (&cycle == &in.cycles.back()) into = view;
      };
    };
    extras.on_view = [&, keep = keep_final(final_default)](const EgoGrid& view, const Cycle& cycle) {
      keep(view, cycle);
      if (cycle.sensor != "RADAR_FRONT") return;
      video.Add(view, fmt::format("{} (simulated)  t = {:4.1f} s  {:.3g} m cells", scene.name,
                                  static_cast<double>(cycle.stamp_us - start_us) * 1e-6, view.resolution_m));
    };
    extras.view_wanted = [&in](const Cycle& cycle) {
      return cycle.sensor == "RADAR_FRONT" || &cycle == &in.cycles.back();
    };
    const SceneSummary s = pipeline::RunScene(in, config, model, out, run, extras);
    video.Close();
    for (Comparison& o : others) {
      std::cerr << fmt::format("mapping it again with config/{}.yaml ...\n", o.preset);
      const ConfigFile& other = o.config;
      SceneExtras other_extras;
      other_extras.ground_truth = extras.ground_truth;
      other_extras.ground_truth_path = extras.ground_truth_path;
      other_extras.on_view = keep_final(o.final_view);
      other_extras.view_wanted = [&in](const Cycle& cycle) { return &cycle == &in.cycles.back(); };
      other_extras.on_progress = extras.on_progress;
      fs::create_directories(out / o.preset, ec);
      o.summary = pipeline::RunScene(in, other, MakeSensorModel(other.model), out / o.preset, run, other_extras);
    }
    WritePngSideBySide(out / "compare.png", {&final_default, &others[0].final_view, &others[1].final_view},
                       {"PARMG default", "thesis (penetrating)", "line of sight"});
    std::optional<LidarDemo> lidar_demo;
    if (opt->lidar) {
      std::cerr << "fusing the radar map into the LiDAR sweeps, and fog on a key frame ...\n";
      lidar_demo = FuseAndFog(dataset, out, config, model, scene.name, so.version);
    }
    const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    // 3. What came out.
    PrintResults({*opt, scene, resolution_m, out, dataset}, s, others[0].summary, others[1].summary,
                 std::chrono::duration<double>(t_sim - t0).count(), total_s, video.frames());
    if (lidar_demo) {
      const LidarDemo& d = *lidar_demo;
      fmt::print(
          "\nLiDAR (thesis 5.4): {} LIDAR_TOP sweeps fused with the radar map ({:.0f} points of 0.3 m blocks a sweep, "
          "{:.0f} sweeps/s) into {}/fused;\n"
          "fused_frame.png: the middle key frame, {} LiDAR + {} radar points; foggy_frames.png: its LiDAR clear and "
          "at beta 0.05 / 0.067 / 0.084 / 0.1 /m: {} -> {} / {} / {} / {} points\n",
          d.sweeps, d.radar_points_mean, d.sweeps_per_s, out.string(), d.frame_lidar, d.frame_radar, d.frame_lidar,
          d.foggy_points[0], d.foggy_points[1], d.foggy_points[2], d.foggy_points[3]);
    }
    return 0;
  };
}

}  // namespace parmg::cli
