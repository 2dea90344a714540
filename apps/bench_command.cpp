// SPDX-License-Identifier: BSD-3-Clause
// parmg bench: the engine on a realistic synthetic load, against OctoMap and MRPT on the same data.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "bench/peers.hpp"
#include "bench/synthetic_load.hpp"
#include "commands.hpp"
#include "lidar_bench.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"
#include "pipeline_bench.hpp"
#include "quality_bench.hpp"

namespace parmg::cli {
namespace {

using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

struct Summary {
  double median = 0.0, p90 = 0.0, max = 0.0;
};

// Nearest-rank percentiles of 'values' (in the unit given by 'scale').
Summary Summarize(std::vector<double> values, double scale) {
  Summary s;
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  auto rank = [&](double q) {
    const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size()))) - 1;
    return values[std::min(i, values.size() - 1)] * scale;
  };
  s.median = rank(0.5);
  s.p90 = rank(0.9);
  s.max = values.back() * scale;
  return s;
}

Json SummaryJson(const Summary& s) {
  return {{"median", s.median}, {"p90", s.p90}, {"max", s.max}};
}

std::string CpuName() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

// Runs parmg_bench_engine (next to this executable) and parses what it prints.
Json RunEngineProcess(const std::string& config, const std::vector<std::string>& sets, double edge_m, int frames,
                      std::uint32_t seed, const std::vector<double>& resolutions) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path engine = self.parent_path() / "parmg_bench_engine";
  if (ec || !std::filesystem::exists(engine)) throw InputError(engine.string() + ": the engine benchmark is missing");
  std::vector<std::string> args = {engine.string(), config, fmt::format("{:.17g}", edge_m), std::to_string(frames),
                                   std::to_string(seed)};
  for (const double r : resolutions) args.push_back(fmt::format("{:.17g}", r));
  for (const std::string& set : sets) args.insert(args.end(), {"--set", set});
  int pipe_fds[2];
  if (::pipe(pipe_fds) != 0) throw std::runtime_error("pipe failed");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, engine.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipe_fds[1]);
  if (rc != 0) {
    ::close(pipe_fds[0]);
    throw InputError(engine.string() + ": cannot start: " + std::strerror(rc));
  }
  std::string text;
  char buffer[65536];
  ssize_t n = 0;
  while ((n = ::read(pipe_fds[0], buffer, sizeof buffer)) > 0) text.append(buffer, static_cast<std::size_t>(n));
  ::close(pipe_fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw InputError(engine.string() + ": failed (exit " +
                     std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + "); its error is above");
  }
  return Json::parse(text);
}

struct BenchOptions {
  bool json = false;
  double resolution_m = 0.0;
  double edge_m = 100.0;
  int frames = 100;
  bool no_peers = false;
  std::vector<std::string> configs;
  std::uint32_t seed = 1;
  bool quality = false;
  bool pipeline = false;
  bool lidar = false;
  int scenes = 1;
  QualityOptions q;
};

// The options and flags of parmg bench; returns --resolution (whether it was given matters).
CLI::Option* AddBenchOptions(CLI::App* sub, BenchOptions& opt) {
  sub->add_flag("--json", opt.json, "Print the results as JSON (schema in docs/bench-json.md)");
  CLI::Option* resolution =
      sub->add_option("--resolution", opt.resolution_m,
                      "Cell edge in metres; default: the sweep 101, 201, 401, 601, 801, 1601 cells per side");
  sub->add_option("--edge", opt.edge_m, "Ego-view edge in metres")->capture_default_str();
  sub->add_option("--frames", opt.frames, "Fused frames (five scans each) per size")->capture_default_str();
  sub->add_option("--config", opt.configs,
                  "Config with the sensor model and radar mounts (default nuscenes); with --quality, the "
                  "configurations to compare (repeatable; default thesis, line_of_sight, nuscenes)");
  sub->add_flag("--pipeline", opt.pipeline,
                "Time parmg map end to end on a simulated scene (--duration, default 20 s; --resolution, default "
                "0.125 m): scans/s, the stages, peak RSS, and OctoMap and MRPT fed the same sweeps");
  sub->add_flag("--lidar", opt.lidar,
                "parmg fuse and parmg fog on a simulated scene with LiDAR: sweeps per second and by stage");
  sub->add_flag("--quality", opt.quality,
                "Compare configurations on simulated scenes against their visible ground truth instead of timing");
  sub->add_option("--reference", opt.q.reference,
                  "With --quality: score against the ground truth (truth), the scenes' own LIDAR_TOP sweeps (lidar; "
                  "docs/map-outputs.md) or, with --dataroot, a spinning radar's own dense scans (radar)")
      ->check(CLI::IsMember({"truth", "lidar", "radar"}))
      ->capture_default_str();
  sub->add_option("--dataroot", opt.q.dataroot,
                  "With --quality: the scenes of this input (a nuScenes dataroot, a sequence directory or a spinning "
                  "radar's folder, as parmg map takes) instead of simulated seeds");
  sub->add_option("--scene", opt.q.scenes,
                  "With --quality --dataroot: a scene to compare on (repeatable; default all)");
  sub->add_option("--version", opt.q.version, "With --quality --dataroot: the nuScenes version folder")
      ->capture_default_str();
  sub->add_option("--seeds", opt.q.seeds, "With --quality: simulator seeds, e.g. 101-108 or 1,4,7-9")
      ->capture_default_str();
  sub->add_option("--duration", opt.q.duration_s, "With --quality, --pipeline or --lidar: seconds per simulated scene")
      ->capture_default_str();
  sub->add_option("--set", opt.q.sets,
                  "Override a config key: --set filter.max_range_m=40 (repeatable; keys in docs/config.md); with "
                  "--quality in every configuration");
  sub->add_option("--scenes", opt.scenes, "With --pipeline: simulated scenes, mapped by one parmg map run")
      ->capture_default_str();
  sub->add_option("--jobs", opt.q.jobs,
                  "With --quality or --pipeline: scenes mapped in parallel (--pipeline: 1 unless given)")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  sub->add_option("--seed", opt.seed, "Seed of the synthetic load")->capture_default_str();
  sub->add_flag("--no-peers", opt.no_peers, "Skip OctoMap and MRPT");
  return resolution;
}

// Checks the timing bench's options; returns the config's path.
std::string CheckTimingOptions(const BenchOptions& opt, bool one_resolution) {
  if (opt.configs.size() > 1) throw InputError("--config: one config for the timing bench (several: --quality)");
  const std::string config_path = opt.configs.empty() ? DefaultConfig() : ResolveConfig(opt.configs.front());
  if (opt.frames < 1) throw InputError("--frames: must be at least 1, got " + std::to_string(opt.frames));
  if (!(opt.edge_m > 0.0) || !std::isfinite(opt.edge_m)) throw InputError("--edge: must be a positive number");
  if (one_resolution && !(opt.resolution_m > 0.0 && std::isfinite(opt.resolution_m))) {
    throw InputError("--resolution: must be a positive number, got " + std::to_string(opt.resolution_m));
  }
  // The timing bench sets the grid itself (--resolution, --edge): a --set of it would be ignored.
  for (const std::string& set : opt.q.sets) {
    for (const char* key : {"grid.resolution_m", "grid.edge_m"}) {
      if (set.rfind(std::string(key) + "=", 0) == 0)
        throw InputError("--set " + set + ": the timing bench sets " + key + " with --resolution and --edge");
    }
  }
  return config_path;
}

// The engine's figures for one resolution, as the results list holds them.
Json EngineResult(const Json& run, double res, double edge_m, Summary& integrate) {
  const auto cells = static_cast<std::int64_t>(std::llround(edge_m / res)) + 1;
  integrate = Summarize(run["integrate_s"].get<std::vector<double>>(), 1e3);
  Json r;
  r["cells_per_side"] = cells;
  r["resolution_m"] = res;
  r["window_cells_per_side"] = run["window_cells_per_side"];
  r["integrate_ms"] = SummaryJson(integrate);
  r["ego_view_ms"] = SummaryJson(Summarize(run["ego_view_s"].get<std::vector<double>>(), 1e3));
  r["view_metrics_ms"] = SummaryJson(Summarize(run["view_metrics_s"].get<std::vector<double>>(), 1e3));
  const Summary touched = Summarize(run["cells_touched"].get<std::vector<double>>(), 1.0);
  r["cells_touched_per_frame"] = {{"median", touched.median}, {"max", touched.max}};
  r["ns_per_cell_touched"] = touched.median > 0 ? integrate.median * 1e6 / touched.median : 0.0;
  r["peak_rss_mb"] = run["peak_rss_mb"];
  r["final_view"] = {{"occupied_fraction", run["occupied_fraction"]}, {"empty_fraction", run["empty_fraction"]}};
  return r;
}

// OctoMap and MRPT on the same load at one resolution (null with --no-peers), against PARMG's median.
void AddPeerResults(Json& r, bool no_peers, const std::vector<bench::LoadFrame>& load, double res, double max_range_m,
                    const Summary& integrate) {
  if (no_peers) {
    r["octomap_ms"] = nullptr;
    r["mrpt_ms"] = nullptr;
    r["octomap_over_parmg"] = nullptr;
    r["mrpt_over_parmg"] = nullptr;
    return;
  }
  std::cerr << fmt::format("bench: octomap and mrpt at {:.4g} m ...\n", res);
  const bench::PeerTimes octo = bench::RunOctoMap(load, res, max_range_m);
  const bench::PeerTimes mrpt = bench::RunMrpt(load, res, max_range_m);
  const Summary o = Summarize(octo.frame_s, 1e3), m = Summarize(mrpt.frame_s, 1e3);
  r["octomap_ms"] = SummaryJson(o);
  r["mrpt_ms"] = SummaryJson(m);
  r["octomap_over_parmg"] = o.median / integrate.median;
  r["octomap_leaf_nodes"] = octo.cells;
  r["mrpt_known_cells"] = mrpt.known_cells;
  r["mrpt_scans_inserted"] = mrpt.inserted;
  r["mrpt_over_parmg"] = m.median / integrate.median;
}

// The human-readable table of a bench document.
void PrintBenchTable(const Json& doc, const bench::LoadSpec& spec, std::size_t radars, double baseline_rss) {
  fmt::print(
      "PARMG bench: {} fused frames of {} radars, {} detections per frame out to {:g} m, one core ({}, {} "
      "kernels)\n",
      spec.frames, radars, spec.detections_per_frame, spec.max_range_m, doc["cpu"].get<std::string>(),
      doc["simd"].get<std::string>());
  fmt::print("times in ms per fused frame: median / p90 / max; RSS: peak of the engine's own process\n\n");
  fmt::print("{:>6} {:>8} | {:>22} | {:>22} | {:>22} | {:>9} {:>7} | {:>9} {:>6} | {:>9} {:>6}\n", "cells", "res [m]",
             "integrate", "ego view", "view metrics", "touched", "RSS MB", "OctoMap", "x", "MRPT", "x");
  for (const Json& r : doc["results"]) {
    auto triple = [](const Json& j) {
      return fmt::format("{:.3f} / {:.3f} / {:.3f}", j["median"].get<double>(), j["p90"].get<double>(),
                         j["max"].get<double>());
    };
    const bool peers = !r["octomap_ms"].is_null();
    fmt::print("{:>6} {:>8.4f} | {:>22} | {:>22} | {:>22} | {:>9.0f} {:>7.1f} | {:>9} {:>6} | {:>9} {:>6}\n",
               r["cells_per_side"].get<std::int64_t>(), r["resolution_m"].get<double>(), triple(r["integrate_ms"]),
               triple(r["ego_view_ms"]), triple(r["view_metrics_ms"]),
               r["cells_touched_per_frame"]["median"].get<double>(), r["peak_rss_mb"].get<double>(),
               peers ? fmt::format("{:.3f}", r["octomap_ms"]["median"].get<double>()) : "-",
               peers ? fmt::format("{:.1f}", r["octomap_over_parmg"].get<double>()) : "-",
               peers ? fmt::format("{:.3f}", r["mrpt_ms"]["median"].get<double>()) : "-",
               peers ? fmt::format("{:.1f}", r["mrpt_over_parmg"].get<double>()) : "-");
  }
  fmt::print(
      "\nx: the peer's median integration time over PARMG's. Engine process RSS before mapping: {:.1f} MB.\n"
      "For scale, the thesis reports 166.5 s per 801 x 801 map on one process (table 5.1).\n",
      baseline_rss);
}

// The timing bench: the engine in its own process at each resolution, the peers in this one; JSON or a table.
int RunTimingBench(const BenchOptions& opt, bool one_resolution) {
  const std::string config_path = CheckTimingOptions(opt, one_resolution);
  const ConfigFile config = LoadConfigFile(config_path, opt.q.sets);
  if (config.sensors.empty()) throw InputError(config_path + ": sensors: the bench needs radar mounts");
  bench::LoadSpec spec;
  spec.frames = opt.frames;
  spec.seed = opt.seed;
  spec.max_range_m = config.mapper.filter.max_range_m;
  const std::vector<bench::LoadFrame> load = bench::MakeLoad(config.sensors, spec);

  std::vector<double> resolutions;
  if (one_resolution) {
    resolutions.push_back(opt.resolution_m);
  } else {
    for (const int cells : {101, 201, 401, 601, 801, 1601}) resolutions.push_back(opt.edge_m / (cells - 1));
  }
  std::cerr << fmt::format("bench: parmg ({} size(s), {} frames) in a process of its own ...\n", resolutions.size(),
                           spec.frames);
  const Json engine = RunEngineProcess(config_path, opt.q.sets, opt.edge_m, spec.frames, spec.seed, resolutions);
  const double baseline_rss = engine["baseline_rss_mb"].get<double>();
  Json results = Json::array();
  for (std::size_t k = 0; k < resolutions.size(); ++k) {
    Summary integrate;
    Json r = EngineResult(engine["runs"][k], resolutions[k], opt.edge_m, integrate);
    AddPeerResults(r, opt.no_peers, load, resolutions[k], spec.max_range_m, integrate);
    results.push_back(r);
  }

  Json doc;
  doc["schema"] = "parmg.bench/1";
  doc["cpu"] = CpuName();
  doc["threads"] = 1;
  doc["load"] = {{"frames", spec.frames},
                 {"radars", config.sensors.size()},
                 {"detections_per_frame", spec.detections_per_frame},
                 {"max_range_m", spec.max_range_m},
                 {"speed_mps", spec.speed_mps},
                 {"yaw_rate_radps", spec.yaw_rate_radps},
                 {"seed", spec.seed},
                 {"config", config_path}};
  doc["edge_m"] = opt.edge_m;
  doc["baseline_rss_mb"] = baseline_rss;
  doc["simd"] = engine.value("simd", "");  // the kernels that ran
  doc["results"] = results;
  doc["thesis_seconds_per_801_map"] = 166.54;

  if (opt.json) {
    std::cout << doc.dump(2) << "\n";
    return 0;
  }
  PrintBenchTable(doc, spec, config.sensors.size(), baseline_rss);
  return 0;
}

}  // namespace

Action RegisterBench(CLI::App& app) {
  auto opt = std::make_shared<BenchOptions>();
  CLI::App* sub = app.add_subcommand(
      "bench",
      "Time the engine on a synthetic five-radar load (integration and ego view), with OctoMap and MRPT "
      "on the same detections; one core");
  CLI::Option* resolution = AddBenchOptions(sub, *opt);
  CLI::Option* jobs = sub->get_option("--jobs");
  auto sub_option_count = [sub](const char* name) { return sub->get_option(name)->count(); };

  return [opt, resolution, jobs, sub_option_count]() {
    if (static_cast<int>(opt->quality) + static_cast<int>(opt->pipeline) + static_cast<int>(opt->lidar) > 1) {
      throw InputError("--quality, --pipeline and --lidar: one bench at a time");
    }
    if (opt->lidar) {
      LidarBenchOptions l;
      if (resolution->count() > 0) l.resolution_m = opt->resolution_m;
      l.duration_s = opt->q.duration_s;
      l.seed = opt->seed;
      if (opt->configs.size() > 1) throw InputError("--config: one config for --lidar");
      l.config = opt->configs.empty() ? "" : opt->configs.front();
      l.sets = opt->q.sets;
      l.json = opt->json;
      return RunLidarBench(l);
    }
    if (opt->pipeline) {
      PipelineOptions p;
      if (resolution->count() > 0) p.resolution_m = opt->resolution_m;
      p.duration_s = opt->q.duration_s;
      p.scenes = opt->scenes;
      p.jobs = jobs->count() > 0 ? opt->q.jobs : 1;
      p.seed = opt->seed;
      if (opt->configs.size() > 1) throw InputError("--config: one config for --pipeline");
      p.config = opt->configs.empty() ? "" : opt->configs.front();
      p.sets = opt->q.sets;
      p.json = opt->json;
      p.no_peers = opt->no_peers;
      return RunPipelineBench(p);
    }
    if (opt->quality) {
      if (!opt->q.dataroot.empty()) {
        for (const char* name : {"--seeds", "--duration"}) {
          if (sub_option_count(name) > 0)
            throw InputError(std::string(name) + ": simulated scenes only, not with --dataroot");
        }
      } else if (!opt->q.scenes.empty()) {
        throw InputError("--scene: only with --dataroot (simulated scenes are chosen by --seeds)");
      }
      opt->q.json = opt->json;
      opt->q.configs = opt->configs;
      if (resolution->count() > 0) opt->q.resolution_m = opt->resolution_m;
      return RunQualityBench(opt->q);
    }
    const bool one_resolution = resolution->count() > 0;  // given, even as 0: then it must be valid
    return RunTimingBench(*opt, one_resolution);
  };
}

}  // namespace parmg::cli
