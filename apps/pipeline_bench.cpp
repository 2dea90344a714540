// SPDX-License-Identifier: BSD-3-Clause
// parmg bench --pipeline: one simulated scene, mapped by `parmg map` in a process of its own (as a
// user runs it: its wall time, peak RSS and the stage times its summary.json records), once as real
// data (no ground truth) and once scored; then OctoMap and MRPT on the same sweeps, read from the
// same files by the same reader, one scan at a time.
#include "pipeline_bench.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "bench/peers.hpp"
#include "commands.hpp"
#include "parmg/core/error.hpp"
#include "parmg/core/simd.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/io/radar_pcd.hpp"
#include "parmg/pipeline/scene_run.hpp"
#include "parmg/sim/simulate.hpp"
#include "scratch_dir.hpp"

namespace parmg::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

// One `parmg map` run in a child process: wall time, peak RSS and its summary.json.
struct MapRun {
  double wall_s = 0.0;
  double peak_rss_mb = 0.0;
  Json summary;
};

// One parmg run (args[0] is the command) in a child process: wall time, peak RSS, and the
// summary.json of each scene it wrote into 'out_dir' (one: as it is; several: counts and stage
// times added up).
MapRun RunParmg(const std::vector<std::string>& args, const fs::path& out_dir, const fs::path& log) {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw InputError("/proc/self/exe: cannot read: " + ec.message());
  std::vector<std::string> argv_s = {self.string()};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&files, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  const auto t0 = Clock::now();
  const int rc = posix_spawn(&pid, self.c_str(), &files, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  if (rc != 0) throw InputError(self.string() + ": cannot start: " + std::strerror(rc));
  int status = 0;
  struct rusage usage {};
  if (::wait4(pid, &status, 0, &usage) != pid) throw InputError("parmg " + args.front() + ": lost its child process");
  MapRun run;
  run.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  (void)usage;  // its ru_maxrss counts the parent's memory at the spawn: the scenes report their own
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ifstream in(log);
    std::cerr << in.rdbuf();
    throw InputError("parmg " + args.front() + " failed (its output is above)");
  }
  if (out_dir.empty()) return run;
  for (const auto& e : fs::directory_iterator(out_dir)) {
    if (!fs::exists(e.path() / "summary.json")) continue;
    const Json one = Json::parse(std::ifstream(e.path() / "summary.json"));
    run.peak_rss_mb = std::max(run.peak_rss_mb, one["timings"]["peak_rss_mb"].get<double>());
    if (run.summary.is_null()) {
      run.summary = one;
      continue;
    }
    Json& counts = run.summary["counts"];
    Json& t = run.summary["timings"];
    const Json& u = one["timings"];
    counts["scans"] = counts["scans"].get<double>() + one["counts"]["scans"].get<double>();
    t["total_s"] = t["total_s"].get<double>() + u["total_s"].get<double>();
    t["metrics_recounted_scans"] =
        t["metrics_recounted_scans"].get<double>() + u["metrics_recounted_scans"].get<double>();
    for (auto& [stage, v] : t["stages_s"].items()) v = v.get<double>() + u["stages_s"][stage].get<double>();
  }
  if (run.summary.is_null()) throw InputError(out_dir.string() + ": parmg map wrote no summary.json");
  return run;
}

// The row of one map run: scans/s end to end, and its stages in seconds and ms a scan.
Json MapResult(const MapRun& run) {
  const Json& t = run.summary["timings"];
  const auto scans = run.summary["counts"]["scans"].get<double>();
  Json r;
  r["scans"] = scans;
  r["wall_s"] = run.wall_s;
  r["scenes_s"] = t["total_s"];  // the scenes' own times added up (with --jobs 2 they overlap)
  r["scans_per_s"] = scans / run.wall_s;
  r["scene_scans_per_s"] = scans / t["total_s"].get<double>();
  r["peak_rss_mb"] = run.peak_rss_mb;
  r["stages_s"] = t["stages_s"];
  Json per_scan;
  for (const auto& [stage, seconds] : t["stages_s"].items()) per_scan[stage] = seconds.get<double>() * 1e3 / scans;
  r["stages_ms_per_scan"] = per_scan;
  r["metrics_recounted_scans"] = t["metrics_recounted_scans"];
  return r;
}

// The scene's sweeps, read from their files as parmg map reads them, one scan a frame.
std::vector<bench::LoadFrame> ReadSweeps(const pipeline::SceneInput& in, double& read_s) {
  std::map<std::string, Eigen::Isometry3d> mounts;
  for (const SensorMount& m : in.mounts) mounts[m.name] = m.ego_from_sensor;
  std::vector<bench::LoadFrame> frames;
  const auto t0 = Clock::now();
  for (const pipeline::Cycle& c : in.cycles) {
    bench::LoadScan s;
    s.scan.sensor = c.sensor;
    s.scan.stamp_us = c.stamp_us;
    s.scan.detections = ReadRadarPcd(c.pcd).detections;
    s.world_from_ego = c.world_from_ego;
    s.ego_from_sensor = mounts.at(c.sensor);
    frames.push_back(bench::LoadFrame{{std::move(s)}});
  }
  read_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return frames;
}

Json PeerResult(const bench::PeerTimes& t, double read_s, std::size_t scans) {
  double insert_s = 0.0;
  for (const double s : t.frame_s) insert_s += s;
  return {{"read_s", read_s},
          {"insert_s", insert_s},
          {"scans_per_s", static_cast<double>(scans) / (read_s + insert_s)},
          {"cells", t.cells},
          {"known_cells", t.known_cells}};
}

void PrintTable(const Json& doc) {
  const Json& scene = doc["scene"];
  fmt::print(
      "PARMG bench --pipeline: {} simulated scene(s) of {:.0f} s, {} radar scans, at {:g} m ({} x {} ego view), "
      "parmg map --jobs {} ({}, {} kernels)\n",
      scene["scenes"].get<int>(), scene["duration_s"].get<double>(), scene["scans"].get<std::size_t>(),
      doc["resolution_m"].get<double>(), doc["view_cells"].get<std::int64_t>(), doc["view_cells"].get<std::int64_t>(),
      doc["jobs"].get<int>(), doc["cpu"].get<std::string>(), doc["simd"].get<std::string>());
  fmt::print(
      "stages: ms a scan in the scenes; scans/s: end to end, process start to exit (in scenes: their own time); "
      "RSS: the process's peak, {:.1f} MB of it before any scene (parmg's shared libraries)\n\n",
      doc["process_baseline_rss_mb"].get<double>());
  const std::vector<std::string> stages = {"read",    "integrate", "truth",   "views",
                                           "metrics", "scoring",   "outputs", "other"};
  fmt::print("{:<26} {:>8} {:>7}", "run", "scans/s", "wall s");
  for (const std::string& s : stages) fmt::print(" {:>9}", s);
  fmt::print(" {:>10} {:>7}\n", "in scenes", "RSS MB");
  for (const char* key : {"map", "map_scored"}) {
    const Json& r = doc[key];
    fmt::print("{:<26} {:>8.0f} {:>7.2f}", key == std::string("map") ? "parmg map (no truth)" : "parmg map, scored",
               r["scans_per_s"].get<double>(), r["wall_s"].get<double>());
    for (const std::string& s : stages) fmt::print(" {:>9.4f}", r["stages_ms_per_scan"][s].get<double>());
    fmt::print(" {:>10.0f} {:>7.1f}\n", r["scene_scans_per_s"].get<double>(), r["peak_rss_mb"].get<double>());
  }
  const Json& e = doc["engine"];
  fmt::print("{:<26} {:>8.0f} {:>7.2f}   (the integration stage alone, from the same run)\n", "engine only",
             e["scans_per_s"].get<double>(), e["integrate_s"].get<double>());
  for (const char* peer : {"octomap", "mrpt"}) {
    if (doc[peer].is_null()) continue;
    const Json& p = doc[peer];
    fmt::print("{:<26} {:>8.0f} {:>7.2f}   read {:.3f} s + insert {:.3f} s; {:.1f}x parmg map's time\n",
               peer == std::string("octomap") ? "OctoMap (read + insert)" : "MRPT (read + insert)",
               p["scans_per_s"].get<double>(), p["read_s"].get<double>() + p["insert_s"].get<double>(),
               p["read_s"].get<double>(), p["insert_s"].get<double>(), p["over_parmg_map"].get<double>());
  }
  fmt::print(
      "\nparmg map writes metrics.csv (a row a scan), ego-view frames at {} Hz and the final exports; the "
      "peers only map.\n",
      "the key frames' 2");
}

}  // namespace

int RunPipelineBench(const PipelineOptions& o) {
  const double baseline_rss_mb = pipeline::PeakRssMb();  // this parmg process so far: its libraries, nothing mapped
  if (!(o.resolution_m > 0.0) || !std::isfinite(o.resolution_m))
    throw InputError("--resolution: must be a positive number, got " + fmt::format("{}", o.resolution_m));
  if (!(o.duration_s >= 1.0 && o.duration_s <= 600.0))
    throw InputError("--duration: must lie in [1, 600] s for --pipeline, got " + fmt::format("{}", o.duration_s));
  if (o.scenes < 1 || o.scenes > 100)
    throw InputError("--scenes: 1 to 100 for --pipeline, got " + std::to_string(o.scenes));
  if (o.jobs < 1) throw InputError("--jobs: at least 1, got " + std::to_string(o.jobs));
  const std::string config_path = o.config.empty() ? DefaultConfig() : ResolveConfig(o.config);
  std::vector<std::string> sets = {fmt::format("grid.resolution_m={:.17g}", o.resolution_m)};
  sets.insert(sets.end(), o.sets.begin(), o.sets.end());
  const ConfigFile config = LoadConfigFile(config_path, sets);  // a bad key fails before anything runs
  const ScratchDir tmp("pipeline");

  // 1. One scene, simulated once; a second dataroot without its ground truth (real data has none).
  sim::SimulateOptions so;
  so.out = tmp.path / "scored";
  so.scenes = o.scenes;
  so.seed = o.seed;
  so.duration_s = o.duration_s;
  so.lidar = false;
  so.radars = RadarsFromConfig(config);
  std::cerr << fmt::format("bench: simulating {} x {:.0f} s of a street (seed {}) ...\n", o.scenes, o.duration_s,
                           o.seed);
  const std::vector<sim::SimulatedScene> simulated = sim::SimulateDataset(so);
  const sim::SimulatedScene& scene = simulated.front();  // the peers map the first
  std::size_t scans = 0;
  for (const sim::SimulatedScene& one : simulated) scans += one.radar_sweeps;
  const fs::path plain = tmp.path / "plain";
  fs::create_directories(plain);
  for (const char* part : {"samples", "sweeps"}) fs::create_directory_symlink(so.out / part, plain / part);
  fs::create_directory_symlink(so.out / so.version, plain / so.version);

  // 2. parmg map on each, as a user runs it.
  auto map_args = [&](const fs::path& root, const fs::path& out) {
    std::vector<std::string> a = {"map",      root.string(), "--out",     out.string(), "--version",
                                  so.version, "--config",    config_path, "--jobs",     std::to_string(o.jobs)};
    for (const std::string& s : sets) a.insert(a.end(), {"--set", s});
    return a;
  };
  std::cerr << "bench: parmg map ...\n";
  const MapRun unscored = RunParmg(map_args(plain, tmp.path / "out_plain"), tmp.path / "out_plain", tmp.path / "a.log");
  std::cerr << "bench: parmg map, scored against the ground truth ...\n";
  const MapRun scored =
      RunParmg(map_args(so.out, tmp.path / "out_scored"), tmp.path / "out_scored", tmp.path / "b.log");

  Json doc;
  doc["schema"] = "parmg.bench-pipeline/1";
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string cpu = "unknown";
  for (std::string line; std::getline(cpuinfo, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  doc["cpu"] = cpu;
  doc["simd"] = SimdName(ActiveSimd());
  doc["config"] = config_path;
  doc["resolution_m"] = config.mapper.resolution_m;
  doc["view_cells"] = unscored.summary["grid"]["size_cells"];
  doc["jobs"] = o.jobs;
  doc["process_baseline_rss_mb"] = baseline_rss_mb;
  doc["scene"] = {{"scenes", o.scenes}, {"duration_s", o.duration_s}, {"seed", o.seed}, {"scans", scans}};
  doc["map"] = MapResult(unscored);
  doc["map_scored"] = MapResult(scored);
  const double integrate_s = unscored.summary["timings"]["stages_s"]["integrate"].get<double>();
  doc["engine"] = {{"integrate_s", integrate_s},
                   {"scans_per_s", static_cast<double>(scans) / integrate_s},
                   {"update_ms_median", unscored.summary["timings"]["update_ms_median"]}};

  // 3. The peers on the same sweeps, read the same way.
  doc["octomap"] = nullptr;
  doc["mrpt"] = nullptr;
  if (!o.no_peers) {
    const NuScenesDataset data(plain, so.version);
    const pipeline::SceneInput in = pipeline::FromNuScenes(data, scene.name);
    double read_s = 0.0;
    std::cerr << "bench: octomap and mrpt on the same sweeps ...\n";
    const std::vector<bench::LoadFrame> sweeps = ReadSweeps(in, read_s);
    const double range = config.mapper.filter.max_range_m;
    for (const char* peer : {"octomap", "mrpt"}) {
      double again_s = 0.0;
      const std::vector<bench::LoadFrame> own = peer == std::string("octomap") ? sweeps : ReadSweeps(in, again_s);
      const bench::PeerTimes t = peer == std::string("octomap") ? bench::RunOctoMap(own, o.resolution_m, range)
                                                                : bench::RunMrpt(own, o.resolution_m, range);
      Json r = PeerResult(t, peer == std::string("octomap") ? read_s : again_s, in.cycles.size());
      r["over_parmg_map"] = (r["read_s"].get<double>() + r["insert_s"].get<double>()) / unscored.wall_s;
      r["over_parmg_engine"] = r["insert_s"].get<double>() / integrate_s;
      doc[peer] = r;
    }
  }
  if (o.json) {
    std::cout << doc.dump(2) << "\n";
  } else {
    PrintTable(doc);
  }
  return 0;
}

}  // namespace parmg::cli
