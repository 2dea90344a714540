// SPDX-License-Identifier: BSD-3-Clause
// parmg map: nuScenes scenes or plain sequence directories to maps, metrics, images and 3D exports.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "parmg/core/error.hpp"
#include "parmg/core/metrics.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/io/map_exports.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/io/radar_pcd.hpp"
#include "parmg/io/sequence_dir.hpp"
#include "report.hpp"

namespace parmg::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

struct MapOptions {
  std::string input;
  std::string out = "out/map";
  std::string config = PARMG_CONFIG_DIR "/nuscenes.yaml";
  std::vector<std::string> sets;
  std::vector<std::string> scenes;
  std::string version = "v1.0-mini";
  int jobs = 1;
  bool force = false;
  double cadence_hz = 0.0;  // 0: every key frame (nuScenes), 2 Hz (sequences)
  bool frames_3d = false;
};

// One radar cycle of a scene, with what is needed to read and place it.
struct Cycle {
  std::string sensor;
  std::int64_t stamp_us = 0;
  Eigen::Isometry3d world_from_ego = Eigen::Isometry3d::Identity();
  bool key_frame = false;
  fs::path pcd;                            // nuScenes: read when integrated
  std::vector<RadarDetection> detections;  // sequence directories: already read
};

struct SceneInput {
  std::string name;
  std::string format;  // "nuscenes" | "sequence"
  std::vector<SensorMount> mounts;
  std::map<std::string, std::string> models;  // per-sensor model names (sequence.yaml), if any
  std::vector<Cycle> cycles;
  bool key_frames = false;  // emit at key frames (nuScenes) or at the cadence (sequences)
};

SceneInput FromNuScenes(const NuScenesDataset& data, const std::string& name) {
  const NuScenesScene scene = data.Scene(name);
  SceneInput in;
  in.name = name;
  in.format = "nuscenes";
  in.key_frames = true;
  std::map<std::string, Eigen::Isometry3d> mounts;
  for (const NuScenesSweep& s : scene.sweeps) {
    const auto [it, first] = mounts.emplace(s.channel, s.ego_from_sensor);
    if (!first && !it->second.isApprox(s.ego_from_sensor, 1e-9)) {
      throw InputError("scene " + name + ": calibration of " + s.channel + " changes within the scene (sample_data '" +
                       s.token + "')");
    }
    Cycle c;
    c.sensor = s.channel;
    c.stamp_us = s.stamp_us;
    c.world_from_ego = s.world_from_ego;
    c.key_frame = s.key_frame;
    c.pcd = s.file;
    in.cycles.push_back(std::move(c));
  }
  for (const auto& [channel, pose] : mounts) in.mounts.push_back(SensorMount{channel, pose});
  if (in.cycles.empty()) throw InputError("scene " + name + ": no radar sweeps");
  return in;
}

SceneInput FromSequence(const fs::path& dir) {
  Sequence seq = LoadSequenceDir(dir);
  SceneInput in;
  in.name = seq.name;
  in.format = "sequence";
  for (const SequenceSensor& s : seq.sensors) {
    in.mounts.push_back(SensorMount{s.name, s.ego_from_sensor});
    if (!s.model.empty()) in.models[s.name] = s.model;
  }
  for (SequenceScan& scan : seq.scans) {
    Cycle c;
    c.sensor = scan.scan.sensor;
    c.stamp_us = scan.scan.stamp_us;
    c.world_from_ego = scan.world_from_ego;
    c.detections = std::move(scan.scan.detections);
    in.cycles.push_back(std::move(c));
  }
  if (in.cycles.empty()) throw InputError(dir.string() + ": detections.csv holds no detection");
  return in;
}

Json MetricsJson(const GridMetrics& m) {
  return {{"occupied", m.occupied}, {"empty", m.empty},       {"unknown", m.unknown},
          {"cells", m.cells},       {"sparsity", m.sparsity}, {"entropy", m.entropy}};
}

Json ConfigJson(const ConfigFile& c) {
  const MapperConfig& m = c.mapper;
  Json params;
  for (const auto& [k, v] : c.model.params.numbers()) params[k] = v.size() == 1 ? Json(v[0]) : Json(v);
  for (const auto& [k, v] : c.model.params.strings()) params[k] = v;
  return {
      {"grid", {{"resolution_m", m.resolution_m}, {"edge_m", m.edge_m}, {"memory_limit_mb", m.memory_limit_mb}}},
      {"layers",
       {{"log_odds_limit", m.log_odds_limit},
        {"dynamic_tau_s", m.dynamic_tau_s},
        {"dynamic_forget_below", m.dynamic_forget_below}}},
      {"split",
       {{"method", m.split == DynamicSplit::kVelocity ? "velocity" : "dyn_prop"},
        {"v_dynamic_mps", m.v_dynamic_mps},
        {"moving_dyn_props", m.moving_dyn_props}}},
      {"filter", FilterJson(m.filter)},
      {"vehicle",
       {{"reference_view", {m.reference_view_in_ego.x(), m.reference_view_in_ego.y(), m.reference_view_in_ego.z()}}}},
      {"sensor_model", {{"name", c.model.name}, {"plugin", c.model.plugin_path}, {"params", params}}}};
}

std::string Csv(double v) {
  return fmt::format("{:.6g}", v);
}

// Writes the ego-view outputs of one emitted frame.
void WriteFrame(const fs::path& dir, const std::string& stem, const EgoGrid& view, float occupied_z, bool with_3d,
                const ScrollingLayers& layers) {
  WritePng(dir / (stem + ".png"), view);
  WriteNpy(dir / (stem + ".npy"), view);
  WriteRosMap(dir / (stem + ".pgm"), view);
  if (with_3d) {
    std::vector<SlicePoint> cells;
    TwoSliceWorldCells(layers, occupied_z, CellStateThresholds{}, cells);
    WriteSlicesPcd(dir / (stem + ".pcd"), cells);
    WriteOctoMap(dir / (stem + ".bt"), cells, view.resolution_m);
    WriteOctoMap(dir / (stem + ".ot"), cells, view.resolution_m);
  }
}

struct Progress {
  std::mutex mutex;
  bool tty = ::isatty(STDERR_FILENO) != 0;
  std::size_t scenes = 0;
  std::atomic<std::size_t> done{0};
  Clock::time_point start = Clock::now();

  void Line(const std::string& text) {
    const std::lock_guard<std::mutex> lock(mutex);
    std::cerr << (tty ? "\r\033[K" : "") << text << "\n";
  }
  void Status(const std::string& scene, std::size_t scan, std::size_t scans, double scans_per_s) {
    if (!tty) return;
    const std::lock_guard<std::mutex> lock(mutex);
    const double eta = scans_per_s > 0 ? static_cast<double>(scans - scan) / scans_per_s : 0.0;
    std::cerr << fmt::format("\r\033[Kscene {}/{} {}: {}/{} scans, {:.0f} scans/s, ETA {:.0f} s", done.load() + 1,
                             scenes, scene, scan, scans, scans_per_s, eta)
              << std::flush;
  }
};

// Maps one scene into out/<scene>/; returns its summary.
Json MapScene(const SceneInput& in, const ConfigFile& config, const std::shared_ptr<const SensorModel>& config_model,
              const fs::path& out, const MapOptions& opt, const std::string& input_identity, Progress& progress) {
  const auto t_start = Clock::now();
  const fs::path dir = out / in.name;
  const fs::path frames = dir / "frames";
  std::error_code ec;
  fs::create_directories(frames, ec);
  if (ec) throw InputError(frames.string() + ": cannot create: " + ec.message());

  // Sensors: the config's model (made once, shared: models are stateless), or the one a sequence
  // names for a sensor (with no params).
  std::map<std::string, std::shared_ptr<const SensorModel>> models;
  models[""] = config_model;
  std::vector<SensorSetup> sensors;
  for (const SensorMount& m : in.mounts) {
    std::string name;
    if (const auto it = in.models.find(m.name); it != in.models.end() && it->second != config.model.name)
      name = it->second;
    if (models.count(name) == 0) models[name] = MakeSensorModel(SensorModelChoice{name, "", ModelParams("params")});
    sensors.push_back(SensorSetup{m.name, m.ego_from_sensor, models[name]});
  }
  Mapper mapper(config.mapper, sensors);
  const RadarFilter filter(config.mapper.filter);
  const auto occupied_z = static_cast<float>(config.mapper.reference_view_in_ego.z());

  std::ostringstream csv;
  csv << "timestamp_us,sensor,points_in,points_kept,dynamic,occupied,empty,unknown,sparsity,entropy,"
         "raw_occupied,raw_sparsity,raw_entropy,emitted,update_ms\n";
  std::map<std::string, std::vector<Eigen::Vector3d>> last_world_detections;  // the raw baseline
  std::vector<RadarDetection> kept;
  EgoGrid view;
  std::size_t frames_written = 0, points_in = 0, points_kept = 0;
  std::vector<double> update_ms;
  std::int64_t next_emit = in.cycles.front().stamp_us;
  const bool by_key_frames = in.key_frames && opt.cadence_hz <= 0.0;
  const auto cadence_us = static_cast<std::int64_t>(std::llround(1e6 / (opt.cadence_hz > 0.0 ? opt.cadence_hz : 2.0)));
  std::string emit_channel;
  for (const Cycle& c : in.cycles) {
    if (c.key_frame && emit_channel.empty()) emit_channel = c.sensor;  // one key frame per sample
  }
  GridMetrics map_metrics, raw_metrics;
  const auto t_loop = Clock::now();
  for (std::size_t i = 0; i < in.cycles.size(); ++i) {
    const Cycle& c = in.cycles[i];
    RadarScan scan;
    scan.sensor = c.sensor;
    scan.stamp_us = c.stamp_us;
    scan.detections = c.pcd.empty() ? c.detections : ReadRadarPcd(c.pcd).detections;
    const auto t0 = Clock::now();
    const ScanStats stats = mapper.Integrate(scan, c.world_from_ego);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    update_ms.push_back(ms);
    points_in += stats.detections_in;
    points_kept += stats.detections_kept;

    // The raw baseline: the latest kept detections of every radar, on the same ego grid.
    filter.Apply(scan.detections, kept);
    auto& world = last_world_detections[c.sensor];
    world.clear();
    const auto mount =
        std::find_if(sensors.begin(), sensors.end(), [&](const SensorSetup& s) { return s.name == c.sensor; });
    for (const RadarDetection& d : kept)
      world.push_back(c.world_from_ego * mount->ego_from_sensor * Eigen::Vector3d(d.x_m, d.y_m, d.z_m));
    mapper.RenderEgoView(view);
    const Eigen::Isometry3d ego_from_world = c.world_from_ego.inverse();
    std::vector<std::pair<float, float>> raw;
    for (const auto& [sensor, points] : last_world_detections) {
      for (const Eigen::Vector3d& p : points) {
        const Eigen::Vector3d e = ego_from_world * p - config.mapper.reference_view_in_ego;
        raw.emplace_back(static_cast<float>(e.x()), static_cast<float>(e.y()));
      }
    }
    map_metrics = ComputeMetrics(view.probability);
    raw_metrics = RawDetectionMetrics(raw, view.size_cells, view.resolution_m);

    bool emit = false;
    if (by_key_frames) {
      emit = c.key_frame && c.sensor == emit_channel;
    } else if (c.stamp_us >= next_emit) {
      emit = true;
      while (next_emit <= c.stamp_us) next_emit += cadence_us;
    }
    if (emit) {
      WriteFrame(frames, std::to_string(c.stamp_us), view, occupied_z, opt.frames_3d, mapper.layers());
      ++frames_written;
    }
    csv << c.stamp_us << ',' << c.sensor << ',' << stats.detections_in << ',' << stats.detections_kept << ','
        << stats.dynamic_detections << ',' << map_metrics.occupied << ',' << map_metrics.empty << ','
        << map_metrics.unknown << ',' << Csv(map_metrics.sparsity) << ',' << Csv(map_metrics.entropy) << ','
        << raw_metrics.occupied << ',' << Csv(raw_metrics.sparsity) << ',' << Csv(raw_metrics.entropy) << ','
        << (emit ? 1 : 0) << ',' << Csv(ms) << '\n';
    const double elapsed = std::chrono::duration<double>(Clock::now() - t_loop).count();
    if (i % 25 == 0)
      progress.Status(in.name, i + 1, in.cycles.size(), elapsed > 0 ? static_cast<double>(i + 1) / elapsed : 0.0);
  }

  // Once per scene: the final view and the 3D exports of the accumulated map.
  WriteFrame(dir, "final", view, occupied_z, true, mapper.layers());
  WriteFileAtomically(dir / "metrics.csv", [&](std::ostream& o) { o << csv.str(); });

  std::sort(update_ms.begin(), update_ms.end());
  Json summary;
  summary["schema"] = "parmg.map-summary/1";
  summary["scene"] = in.name;
  summary["input"] = {
      {"format", in.format}, {"path", input_identity}, {"version", in.format == "nuscenes" ? opt.version : ""}};
  summary["config"] = ConfigJson(config);
  summary["grid"] = {{"resolution_m", view.resolution_m},
                     {"size_cells", view.size_cells},
                     {"convention",
                      "row 0 = farthest ahead, column 0 = farthest left; image up = vehicle forward, image left = "
                      "vehicle left; the reference view is the centre cell"},
                     {"world_exports",
                      "final.pcd, final.bt and final.ot are in the world frame, one point or voxel "
                      "per known cell at its centre; occupied at z = the reference view's height, "
                      "empty at z = 0"}};
  summary["counts"] = {{"scans", in.cycles.size()},
                       {"frames", frames_written},
                       {"points_in", points_in},
                       {"points_kept", points_kept},
                       {"sensors", in.mounts.size()}};
  summary["timings"] = {{"total_s", std::chrono::duration<double>(Clock::now() - t_start).count()},
                        {"update_ms_median", update_ms.empty() ? 0.0 : update_ms[update_ms.size() / 2]}};
  summary["final_metrics"] = MetricsJson(map_metrics);
  summary["final_raw_metrics"] = MetricsJson(raw_metrics);
  summary["complete"] = true;
  WriteFileAtomically(dir / "summary.json", [&](std::ostream& o) { o << summary.dump(2) << "\n"; });
  return summary;
}

bool AlreadyComplete(const fs::path& summary) {
  std::ifstream in(summary);
  if (!in) return false;
  try {
    return nlohmann::json::parse(in).value("complete", false);
  } catch (const nlohmann::json::exception&) {
    return false;
  }
}

}  // namespace

Action RegisterMap(CLI::App& app) {
  auto opt = std::make_shared<MapOptions>();
  CLI::App* sub = app.add_subcommand(
      "map",
      "Map nuScenes scenes (a dataroot) or a plain sequence directory: ego-view maps (PNG, NPY, PGM + YAML), "
      "metrics.csv, summary.json, PCD and OctoMap exports per scene");
  sub->add_option("input", opt->input,
                  "A nuScenes dataroot (holds <version>/scene.json) or a sequence directory "
                  "(holds sequence.yaml)")
      ->required();
  sub->add_option("--out", opt->out, "Output folder; one sub-folder per scene")->capture_default_str();
  sub->add_option("--config", opt->config, "Config file, or the name of a preset in config/ (e.g. nuscenes)")
      ->capture_default_str();
  sub->add_option("--set", opt->sets, "Override a config key: --set grid.resolution_m=0.125 (repeatable)");
  sub->add_option("--scene", opt->scenes, "nuScenes scene name(s) to map; default: all");
  sub->add_option("--version", opt->version, "nuScenes version folder")->capture_default_str();
  sub->add_option("--jobs", opt->jobs, "Scenes mapped in parallel")->capture_default_str()->check(CLI::Range(1, 256));
  sub->add_flag("--force", opt->force, "Redo scenes whose summary.json is complete");
  sub->add_option("--cadence", opt->cadence_hz,
                  "Ego-view maps per second for sequence directories (nuScenes: every "
                  "key frame)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_flag("--frames-3d", opt->frames_3d,
                "Also write PCD and .bt for every emitted frame (always for the final one)");

  return [opt]() {
    // A bare name picks a preset from config/.
    std::error_code ec;
    std::string config_path = opt->config;
    if (!fs::exists(config_path, ec) && config_path.find('/') == std::string::npos) {
      const fs::path preset = fs::path(PARMG_CONFIG_DIR) / (config_path + ".yaml");
      if (fs::exists(preset, ec)) config_path = preset.string();
    }
    const ConfigFile config = LoadConfigFile(config_path, opt->sets);
    const fs::path input = opt->input;
    if (!fs::exists(input, ec)) throw InputError(input.string() + ": no such file or folder");
    fs::create_directories(opt->out, ec);
    if (ec || !fs::is_directory(opt->out)) throw InputError(opt->out + ": cannot create the output folder");
    if (::access(opt->out.c_str(), W_OK) != 0) throw InputError(opt->out + ": the output folder is not writable");

    // What to map: every scene of a dataroot, or the one sequence.
    std::vector<std::pair<std::string, std::function<SceneInput()>>> jobs;
    std::unique_ptr<NuScenesDataset> dataset;
    if (fs::is_regular_file(input / "sequence.yaml", ec)) {
      jobs.emplace_back(input.filename().string(), [input] { return FromSequence(input); });
    } else if (fs::is_directory(input / opt->version, ec)) {
      dataset = std::make_unique<NuScenesDataset>(input, opt->version);
      std::vector<std::string> names = opt->scenes.empty() ? dataset->SceneNames() : opt->scenes;
      for (const std::string& name : names) {
        const NuScenesDataset* data = dataset.get();
        jobs.emplace_back(name, [data, name] { return FromNuScenes(*data, name); });
      }
    } else {
      throw InputError(input.string() + ": neither a sequence directory (sequence.yaml) nor a nuScenes dataroot (" +
                       opt->version + "/)");
    }

    // Made here, in one thread: reading ModelParams is not thread-safe (it records used keys).
    const std::shared_ptr<const SensorModel> config_model = MakeSensorModel(config.model);
    Progress progress;
    progress.scenes = jobs.size();
    std::atomic<std::size_t> next{0};
    std::atomic<int> failed{0}, skipped{0};
    auto worker = [&] {
      for (std::size_t k = next++; k < jobs.size(); k = next++) {
        const std::string& label = jobs[k].first;
        try {
          if (!opt->force && AlreadyComplete(fs::path(opt->out) / label / "summary.json")) {
            ++skipped;
            progress.Line(fmt::format("scene {}: complete already, skipped (--force redoes it)", label));
          } else {
            const SceneInput in = jobs[k].second();
            const Json summary = MapScene(in, config, config_model, opt->out, *opt, input.string(), progress);
            progress.Line(fmt::format(
                "scene {}: {} scans, {} frames, sparsity {:.3f} (raw {:.3f}), entropy {:.4f} (raw "
                "{:.4f}), {:.1f} s",
                in.name, summary["counts"]["scans"].get<std::size_t>(), summary["counts"]["frames"].get<std::size_t>(),
                summary["final_metrics"]["sparsity"].get<double>(),
                summary["final_raw_metrics"]["sparsity"].get<double>(),
                summary["final_metrics"]["entropy"].get<double>(),
                summary["final_raw_metrics"]["entropy"].get<double>(), summary["timings"]["total_s"].get<double>()));
          }
        } catch (const std::exception& e) {
          ++failed;
          progress.Line(fmt::format("parmg: error: scene {}: {}", label, e.what()));
        }
        ++progress.done;
      }
    };
    std::vector<std::thread> threads;
    const int n = std::min<int>(opt->jobs, static_cast<int>(jobs.size()));
    for (int t = 1; t < n; ++t) threads.emplace_back(worker);
    worker();
    for (std::thread& t : threads) t.join();
    std::cout << fmt::format("mapped {} of {} scene(s) into {} ({} skipped, {} failed)\n",
                             jobs.size() - static_cast<std::size_t>(failed) - static_cast<std::size_t>(skipped),
                             jobs.size(), opt->out, skipped.load(), failed.load());
    return failed == 0 ? 0 : 1;
  };
}

}  // namespace parmg::cli
