// SPDX-License-Identifier: BSD-3-Clause
#include "map_scene.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numeric>
#include <sstream>

#include <fmt/format.h>

#include "parmg/core/accuracy.hpp"
#include "parmg/core/error.hpp"
#include "parmg/core/metrics.hpp"
#include "parmg/io/map_exports.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/io/radar_pcd.hpp"
#include "parmg/io/sequence_dir.hpp"
#include "parmg/sim/radar_sim.hpp"

namespace parmg::cli {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

Progress::Progress() : tty(::isatty(STDERR_FILENO) != 0) {}

void Progress::Line(const std::string& text) {
  const std::lock_guard<std::mutex> lock(mutex);
  std::cerr << (tty ? "\r\033[K" : "") << text << "\n";
}

void Progress::Status(const std::string& scene, std::size_t scan, std::size_t scans, double scans_per_s) {
  if (!tty) return;
  const std::lock_guard<std::mutex> lock(mutex);
  const double eta = scans_per_s > 0 ? static_cast<double>(scans - scan) / scans_per_s : 0.0;
  std::cerr << fmt::format("\r\033[Kscene {}/{} {}: {}/{} scans, {:.0f} scans/s, ETA {:.0f} s", done.load() + 1, scenes,
                           scene, scan, scans, scans_per_s, eta)
            << std::flush;
}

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
  for (const auto& [channel, pose] : mounts) {
    SensorMount m;
    m.name = channel;
    m.ego_from_sensor = pose;
    in.mounts.push_back(m);
  }
  if (in.cycles.empty()) throw InputError("scene " + name + ": no radar sweeps");
  return in;
}

SceneInput FromSequence(const fs::path& dir) {
  Sequence seq = LoadSequenceDir(dir);
  SceneInput in;
  in.name = seq.name;
  in.format = "sequence";
  for (const SequenceSensor& s : seq.sensors) {
    SensorMount m;
    m.name = s.name;
    m.ego_from_sensor = s.ego_from_sensor;
    in.mounts.push_back(m);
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

namespace {

Json MetricsJson(const GridMetrics& m) {
  return {{"occupied", m.occupied}, {"empty", m.empty},       {"unknown", m.unknown},
          {"cells", m.cells},       {"sparsity", m.sparsity}, {"entropy", m.entropy}};
}

std::string Csv(double v) {
  return fmt::format("{:.6g}", v);
}

// NaN (a rate with nothing to count) is an empty CSV field and a JSON null.
std::string CsvRate(double v) {
  return std::isnan(v) ? "" : fmt::format("{:.6g}", v);
}
Json Rate(double v) {
  return std::isnan(v) ? Json(nullptr) : Json(v);
}

}  // namespace

const std::vector<std::pair<const char*, double AccuracyMetrics::*>>& AccuracyScores() {
  static const std::vector<std::pair<const char*, double AccuracyMetrics::*>> scores = {
      {"occupied_precision", &AccuracyMetrics::occupied_precision},
      {"occupied_recall", &AccuracyMetrics::occupied_recall},
      {"occupied_f1", &AccuracyMetrics::occupied_f1},
      {"free_precision", &AccuracyMetrics::free_precision},
      {"free_recall", &AccuracyMetrics::free_recall},
      {"coverage", &AccuracyMetrics::coverage},
      {"iou_occupied", &AccuracyMetrics::iou_occupied},
      {"iou_free", &AccuracyMetrics::iou_free},
      {"miou", &AccuracyMetrics::miou},
      {"roc_auc", &AccuracyMetrics::roc_auc}};
  return scores;
}

namespace {

Json AccuracyJson(const AccuracyMetrics& a) {
  Json j;
  for (const auto& [name, member] : AccuracyScores()) j[name] = Rate(a.*member);
  j["visible_surface"] = a.visible_surface;
  j["visible_free"] = a.visible_free;
  j["map_occupied"] = a.map_occupied;
  j["map_empty"] = a.map_empty;
  j["map_known"] = a.map_known;
  j["surface_empty"] = a.surface_empty;
  return j;
}

// Mean of the defined (non-NaN) values.
struct RateMean {
  double sum = 0.0;
  std::size_t n = 0;
  void Add(double v) {
    if (!std::isnan(v)) sum += v, ++n;
  }
  [[nodiscard]] Json Value() const { return n == 0 ? Json(nullptr) : Json(sum / static_cast<double>(n)); }
};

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

}  // namespace

Json MapScene(const SceneInput& in, const ConfigFile& config, const std::shared_ptr<const SensorModel>& config_model,
              const fs::path& dir, const MapOptions& opt, const std::string& input_identity, Progress& progress,
              const SceneExtras& extras) {
  const auto t_start = Clock::now();
  const fs::path frames = dir / "frames";
  std::error_code ec;
  if (!opt.scores_only) fs::create_directories(frames, ec);
  if (ec) throw InputError(frames.string() + ": cannot create: " + ec.message());

  // Sensors: a sensor's own model from the config, else the one a sequence names for it (with no
  // params), else the config's model (made once, shared: models are stateless).
  std::map<std::string, std::shared_ptr<const SensorModel>> models;
  std::map<std::string, std::string> model_labels;
  models[""] = config_model;
  model_labels[""] = SensorModelLabel(config.model);
  std::vector<SensorSetup> sensors;
  Json sensors_json = Json::array();
  for (const SensorMount& m : in.mounts) {
    std::string name;
    if (const auto it = in.models.find(m.name); it != in.models.end() && it->second != config.model.name)
      name = it->second;
    if (const auto own = extras.sensor_models.find(m.name); own != extras.sensor_models.end()) {
      sensors.push_back(SensorSetup{m.name, m.ego_from_sensor, own->second.model, own->second.label});
      sensors_json.push_back(
          {{"name", m.name}, {"model", own->second.name}, {"from", "config sensors[].sensor_model"}});
      continue;
    }
    if (models.count(name) == 0) {
      const SensorModelChoice choice{name, "", ModelParams("params")};
      models[name] = MakeSensorModel(choice);
      model_labels[name] = SensorModelLabel(choice);
    }
    sensors.push_back(SensorSetup{m.name, m.ego_from_sensor, models[name], model_labels[name]});
    sensors_json.push_back({{"name", m.name},
                            {"model", name.empty() ? config.model.name : name},
                            {"from", name.empty() ? "config sensor_model" : "sequence.yaml"}});
  }
  Mapper mapper(config.mapper, sensors);
  const RadarFilter filter(config.mapper.filter);
  const auto occupied_z = static_cast<float>(config.mapper.reference_view_in_ego.z());

  // Scores against what the ground truth lets the radars see (docs/map-outputs.md, "Accuracy").
  // The field of view is the simulated radar's (the ground truth's own sensor), cut at the range gate.
  std::unique_ptr<VisibleGroundTruth> visible;
  if (extras.ground_truth) {
    const sim::RadarSimConfig radar;
    RadarFieldOfView fov;
    fov.near_half_fov_deg = radar.near_half_fov_deg;
    fov.near_range_at_deg = {0.0, radar.near_full_range_deg, radar.near_half_fov_deg};
    fov.near_range_m = {radar.near_range_m, radar.near_range_m, radar.near_range_edge_m};
    fov.far_half_fov_deg = radar.far_half_fov_deg;
    fov.far_range_m = radar.far_range_m;
    fov.range_gate_m = config.mapper.filter.max_range_m;
    visible = std::make_unique<VisibleGroundTruth>(extras.ground_truth, config.mapper.resolution_m, fov);
  }
  const bool full = !opt.scores_only;
  std::ostringstream csv;
  csv << "timestamp_us,sensor,points_in,points_kept,dynamic,occupied,empty,unknown,sparsity,entropy,"
         "raw_occupied,raw_sparsity,raw_entropy,emitted";
  for (const auto& score : AccuracyScores()) csv << ",gt_" << score.first;
  csv << ",update_ms\n";
  std::vector<std::uint8_t> labels;
  AccuracyMetrics accuracy;
  std::size_t frames_scored = 0;
  bool last_scored = false;  // the last scan's view was scored already: its scores are the final ones
  std::vector<RateMean> means(AccuracyScores().size());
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
  // Bad ground truth fails before anything is mapped or written: a scene it cannot score, or a
  // radar whose field of view leaves it.
  if (visible) {
    if (by_key_frames && emit_channel.empty()) {
      throw InputError("scene " + in.name + ": no frame to score against " + extras.ground_truth_path +
                       " (the scene has no key frame)");
    }
    for (const Cycle& c : in.cycles) {
      const auto mount =
          std::find_if(sensors.begin(), sensors.end(), [&](const SensorSetup& s) { return s.name == c.sensor; });
      if (mount == sensors.end()) continue;  // Integrate names the unknown sensor
      const Eigen::Vector3d at = (c.world_from_ego * mount->ego_from_sensor).translation();
      visible->CheckCovers(c.stamp_us, at.x(), at.y());
    }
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
    const auto mount =
        std::find_if(sensors.begin(), sensors.end(), [&](const SensorSetup& s) { return s.name == c.sensor; });
    if (visible && mount != sensors.end()) {
      const Eigen::Isometry3d world_from_sensor = c.world_from_ego * mount->ego_from_sensor;
      visible->AddScan(c.stamp_us, world_from_sensor.translation().x(), world_from_sensor.translation().y(),
                       YawOf(world_from_sensor));
    }

    bool emit = false;
    if (by_key_frames) {
      emit = c.key_frame && c.sensor == emit_channel;
    } else if (c.stamp_us >= next_emit) {
      emit = true;
      while (next_emit <= c.stamp_us) next_emit += cadence_us;
    }
    if (full || emit || i + 1 == in.cycles.size()) mapper.RenderEgoView(view);
    if (full) {
      // The raw baseline: the latest kept detections of every radar, on the same ego grid.
      filter.Apply(scan.detections, kept);
      auto& world = last_world_detections[c.sensor];
      world.clear();
      for (const RadarDetection& d : kept)
        world.push_back(c.world_from_ego * mount->ego_from_sensor * Eigen::Vector3d(d.x_m, d.y_m, d.z_m));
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
    }
    if (emit && full) {
      WriteFrame(frames, std::to_string(c.stamp_us), view, occupied_z, opt.frames_3d, mapper.layers());
      ++frames_written;
    }
    const bool scored = emit && visible;
    last_scored = scored;
    if (scored) {
      visible->Label(view, labels);
      accuracy = ScoreAgainstVisibleTruth(view.probability, labels, view.size_cells);
      ++frames_scored;
      for (std::size_t k = 0; k < means.size(); ++k) means[k].Add(accuracy.*(AccuracyScores()[k].second));
    }
    if (extras.on_view) extras.on_view(view, c);
    if (full) {
      csv << c.stamp_us << ',' << c.sensor << ',' << stats.detections_in << ',' << stats.detections_kept << ','
          << stats.dynamic_detections << ',' << map_metrics.occupied << ',' << map_metrics.empty << ','
          << map_metrics.unknown << ',' << Csv(map_metrics.sparsity) << ',' << Csv(map_metrics.entropy) << ','
          << raw_metrics.occupied << ',' << Csv(raw_metrics.sparsity) << ',' << Csv(raw_metrics.entropy) << ','
          << (emit ? 1 : 0);
      for (const auto& score : AccuracyScores()) csv << ',' << (scored ? CsvRate(accuracy.*(score.second)) : "");
      csv << ',' << Csv(ms) << '\n';
    }
    const double elapsed = std::chrono::duration<double>(Clock::now() - t_loop).count();
    if (i % 25 == 0)
      progress.Status(in.name, i + 1, in.cycles.size(), elapsed > 0 ? static_cast<double>(i + 1) / elapsed : 0.0);
  }

  // Once per scene: the final view and the 3D exports of the accumulated map.
  if (full) {
    WriteFrame(dir, "final", view, occupied_z, true, mapper.layers());
    WriteFileAtomically(dir / "metrics.csv", [&](std::ostream& o) { o << csv.str(); });
  }

  std::sort(update_ms.begin(), update_ms.end());
  Json summary;
  summary["schema"] = "parmg.map-summary/1";
  summary["scene"] = in.name;
  summary["input"] = {
      {"format", in.format}, {"path", input_identity}, {"version", in.format == "nuscenes" ? opt.version : ""}};
  summary["config"] = EffectiveConfigJson(config);  // every key of the table (config_file.hpp)
  summary["sensors"] = sensors_json;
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
                        {"update_ms_median", update_ms.empty() ? 0.0 : update_ms[update_ms.size() / 2]},
                        {"update_ms_total", std::accumulate(update_ms.begin(), update_ms.end(), 0.0)}};
  summary["final_metrics"] = MetricsJson(map_metrics);
  summary["final_raw_metrics"] = MetricsJson(raw_metrics);
  if (visible) {
    if (!last_scored) {
      visible->Label(view, labels);
      accuracy = ScoreAgainstVisibleTruth(view.probability, labels, view.size_cells);
    }
    if (full) {
      // What the map is scored against, drawn like a map: surfaces occupied, visible free empty.
      EgoGrid truth = view;
      for (std::size_t k = 0; k < labels.size(); ++k)
        truth.probability[k] = labels[k] == kVisibleSurface ? 1.0F : labels[k] == kVisibleFree ? 0.0F : 0.5F;
      WritePng(dir / "final_visible_truth.png", truth);
      WriteNpy(dir / "final_visible_truth.npy", truth);
    }
    Json mean;
    for (std::size_t k = 0; k < means.size(); ++k) mean[AccuracyScores()[k].first] = means[k].Value();
    summary["accuracy"] = {{"ground_truth", extras.ground_truth_path},
                           {"definition", "visible ground truth, ray-cast from the radars (docs/map-outputs.md)"},
                           {"tolerance_cells", 1},
                           {"frames_scored", frames_scored},
                           {"final", AccuracyJson(accuracy)},
                           {"mean_over_frames", mean}};
  } else {
    summary["accuracy"] = nullptr;
  }
  summary["complete"] = true;
  if (full) WriteFileAtomically(dir / "summary.json", [&](std::ostream& o) { o << summary.dump(2) << "\n"; });
  return summary;
}

}  // namespace parmg::cli
