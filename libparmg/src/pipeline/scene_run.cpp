// SPDX-License-Identifier: BSD-3-Clause
// One scene's run: per-sensor models, the mapper, the raw-detection baseline, the emit cadence,
// scoring against visible ground truth, metrics.csv, the frame and final exports, the summary.
#include "parmg/pipeline/scene_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>

#include <fmt/format.h>

#include "parmg/core/cell_stats.hpp"
#include "parmg/core/error.hpp"
#include "parmg/core/radar_filter.hpp"
#include "parmg/io/map_exports.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/io/radar_pcd.hpp"
#include "parmg/mapping/mapper.hpp"
#include "parmg/pipeline/fingerprint.hpp"
#include "parmg/pipeline/stage_clock.hpp"
#include "parmg/sim/radar_sim.hpp"

namespace parmg::pipeline {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::vector<std::pair<const char*, double AccuracyMetrics::*>>& AccuracyScores() {
  static const std::vector<std::pair<const char*, double AccuracyMetrics::*>> scores = {
      {"occupied_precision", &AccuracyMetrics::occupied_precision},
      {"occupied_recall", &AccuracyMetrics::occupied_recall},
      {"occupied_f1", &AccuracyMetrics::occupied_f1},
      {"free_precision", &AccuracyMetrics::free_precision},
      {"free_recall", &AccuracyMetrics::free_recall},
      {"leaked_free", &AccuracyMetrics::leaked_free},
      {"coverage", &AccuracyMetrics::coverage},
      {"iou_occupied", &AccuracyMetrics::iou_occupied},
      {"iou_free", &AccuracyMetrics::iou_free},
      {"miou", &AccuracyMetrics::miou},
      {"roc_auc", &AccuracyMetrics::roc_auc}};
  return scores;
}

namespace {

std::string Csv(double v) {
  return fmt::format("{:.6g}", v);
}

// NaN (a rate with nothing to count) is an empty CSV field.
std::string CsvRate(double v) {
  return std::isnan(v) ? "" : fmt::format("{:.6g}", v);
}

// Mean of the defined (non-NaN) values; NaN when there is none.
struct RateMean {
  double sum = 0.0;
  std::size_t n = 0;
  void Add(double v) {
    if (!std::isnan(v)) sum += v, ++n;
  }
  [[nodiscard]] double Value() const { return n == 0 ? std::nan("") : sum / static_cast<double>(n); }
};

// The field of view the ground truth is ray-cast with: the simulated radar's (the ground truth's
// own sensor), cut at the filter's range gate.
RadarFieldOfView SimulatedRadarFov(double range_gate_m) {
  const sim::RadarSimConfig radar;
  RadarFieldOfView fov;
  fov.near_half_fov_deg = radar.near_half_fov_deg;
  fov.near_range_at_deg = {0.0, radar.near_full_range_deg, radar.near_half_fov_deg};
  fov.near_range_m = {radar.near_range_m, radar.near_range_m, radar.near_range_edge_m};
  fov.far_half_fov_deg = radar.far_half_fov_deg;
  fov.far_range_m = radar.far_range_m;
  fov.range_gate_m = range_gate_m;
  return fov;
}

// The LiDAR reference of a scene: over the world rectangle its radars can see from every pose
// (the range gate, or 100 m without one, and a margin).
std::unique_ptr<LidarReference> MakeLidarReference(const SceneInput& in,
                                                   const std::shared_ptr<const LidarReferenceInput>& input,
                                                   const MapperConfig& mapper) {
  const double reach = std::min(mapper.filter.max_range_m, 100.0) + 10.0;
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const Cycle& c : in.cycles) {
    const Eigen::Vector3d p = c.world_from_ego.translation();
    x0 = std::min(x0, p.x() - reach), x1 = std::max(x1, p.x() + reach);
    y0 = std::min(y0, p.y() - reach), y1 = std::max(y1, p.y() + reach);
  }
  return std::make_unique<LidarReference>(input, mapper.resolution_m, SimulatedRadarFov(mapper.filter.max_range_m), x0,
                                          y0, x1, y1);
}

// Writes the ego-view outputs of one emitted frame; appends the files to 'written'.
void WriteFrame(const fs::path& dir, const std::string& stem, const EgoGrid& view, float occupied_z, bool with_3d,
                const ScrollingLayers& layers, float log_odds_limit, std::vector<fs::path>& written) {
  WritePng(dir / (stem + ".png"), view);
  WriteNpy(dir / (stem + ".npy"), view);
  WriteRosMap(dir / (stem + ".pgm"), view);
  for (const char* ext : {".png", ".npy", ".pgm", ".yaml"}) written.push_back(dir / (stem + ext));
  if (with_3d) {
    std::vector<SlicePoint> cells;
    TwoSliceWorldCells(layers, occupied_z, CellStateThresholds{}, cells);
    WriteSlicesPcd(dir / (stem + ".pcd"), cells);
    WriteOctoMap(dir / (stem + ".bt"), cells, view.resolution_m, log_odds_limit);
    WriteOctoMap(dir / (stem + ".ot"), cells, view.resolution_m, log_odds_limit);
    for (const char* ext : {".pcd", ".bt", ".ot"}) written.push_back(dir / (stem + ext));
  }
}

// What one cycle's step decided and measured, for its metrics.csv row.
struct Step {
  ScanStats stats;
  bool emit = false;
  bool scored = false;
  double ms = 0.0;
};

class SceneRun {
 public:
  SceneRun(const SceneInput& in, const ConfigFile& config, const std::shared_ptr<const SensorModel>& config_model,
           const fs::path& dir, const SceneRunOptions& opt, const SceneExtras& extras)
      : in_(in), config_(config), dir_(dir), opt_(opt), extras_(extras), full_(!opt.scores_only) {
    const fs::path frames = dir / "frames";
    std::error_code ec;
    if (full_) fs::create_directories(frames, ec);
    if (ec) throw InputError(frames.string() + ": cannot create: " + ec.message());
    SetUpSensors(config_model);
    mapper_ = std::make_unique<Mapper>(config.mapper, sensors_);
    filter_ = std::make_unique<RadarFilter>(config.mapper.filter);
    // Scores against what the ground truth lets the radars see (docs/map-outputs.md, "Accuracy").
    if (extras.scan_reference) {
      scan_reference_ = extras.scan_reference;
    } else if (extras.lidar_reference) {
      lidar_ = MakeLidarReference(in, extras.lidar_reference, config.mapper);
    } else if (extras.ground_truth) {
      visible_ = std::make_unique<VisibleGroundTruth>(extras.ground_truth, config.mapper.resolution_m,
                                                      SimulatedRadarFov(config.mapper.filter.max_range_m));
    }
    csv_ << "timestamp_us,sensor,points_in,points_kept,dynamic,occupied,empty,unknown,sparsity,entropy,"
            "raw_occupied,raw_sparsity,raw_entropy,emitted";
    for (const auto& score : AccuracyScores()) csv_ << ",gt_" << score.first;
    csv_ << ",update_ms\n";
    next_emit_ = in.cycles.front().stamp_us;
    by_key_frames_ = in.key_frames && opt.cadence_hz <= 0.0;
    cadence_us_ = static_cast<std::int64_t>(std::llround(1e6 / (opt.cadence_hz > 0.0 ? opt.cadence_hz : 2.0)));
    for (const Cycle& c : in.cycles) {
      if (c.key_frame && emit_channel_.empty()) emit_channel_ = c.sensor;  // one key frame per sample
    }
    CheckTruth();
  }

  SceneSummary Run(Clock::time_point t_start) {
    const auto t_loop = Clock::now();
    for (std::size_t i = 0; i < in_.cycles.size(); ++i) {
      const Step step = Integrate(in_.cycles[i], i + 1 == in_.cycles.size());
      if (full_) CsvRow(in_.cycles[i], step);
      clock_.Lap(stages_.outputs);
      const double elapsed = std::chrono::duration<double>(Clock::now() - t_loop).count();
      if (i % 25 == 0 && extras_.on_progress)
        extras_.on_progress(i + 1, in_.cycles.size(), elapsed > 0 ? static_cast<double>(i + 1) / elapsed : 0.0);
    }
    // Once per scene: the final view and the 3D exports of the accumulated map.
    clock_.Lap(stages_.other);
    if (full_) {
      WriteFrame(dir_, "final", view_, OccupiedZ(), true, mapper_->layers(), config_.mapper.log_odds_limit,
                 summary_.written);
      WriteMrptGridMap(dir_ / "final.gridmap.gz", mapper_->layers());
      summary_.written.push_back(dir_ / "final.gridmap.gz");
      if (lidar_) {  // the map over the LiDAR's returns of its last sweeps, for people
        WritePngWithPoints(dir_ / "final_lidar.png", view_, lidar_->RecentSurfacePoints(),
                           "radar map, LiDAR returns 0.3-2.0 m up (green), last " +
                               std::to_string(LidarReference::kRecentSweeps) + " sweeps");
        summary_.written.push_back(dir_ / "final_lidar.png");
      }
      WriteFileAtomically(dir_ / "metrics.csv", [&](std::ostream& o) { o << csv_.str(); });
      summary_.written.push_back(dir_ / "metrics.csv");
    }
    clock_.Lap(stages_.outputs);
    if (visible_ || lidar_ || scan_reference_) FinalAccuracy();
    if (!extras_.not_scored.empty()) {
      summary_.accuracy = SceneSummary::Accuracy{};
      summary_.accuracy->reference = "lidar";
      summary_.accuracy->not_scored = extras_.not_scored;
    }
    Summarise(t_start);
    if (full_) {
      WriteFileAtomically(dir_ / "summary.json", [&](std::ostream& o) { o << SummaryJson(summary_).dump(2) << "\n"; });
      summary_.written.push_back(dir_ / "summary.json");
    }
    return std::move(summary_);
  }

 private:
  // A sensor's own model from the config, else the one a sequence names for it (with no params),
  // else the config's model (made once, shared: models are stateless).
  void SetUpSensors(const std::shared_ptr<const SensorModel>& config_model) {
    std::map<std::string, std::shared_ptr<const SensorModel>> models;
    std::map<std::string, std::string> model_labels;
    models[""] = config_model;
    model_labels[""] = SensorModelLabel(config_.model);
    for (const SensorMount& m : in_.mounts) {
      std::string name;
      if (const auto it = in_.models.find(m.name); it != in_.models.end() && it->second != config_.model.name)
        name = it->second;
      if (const auto own = extras_.sensor_models.find(m.name); own != extras_.sensor_models.end()) {
        sensors_.push_back(SensorSetup{m.name, m.ego_from_sensor, own->second.model, own->second.label});
        summary_.sensors.push_back({m.name, own->second.name, "config sensors[].sensor_model"});
        continue;
      }
      if (models.count(name) == 0) {
        const SensorModelChoice choice{name, "", ModelParams("params")};
        models[name] = MakeSensorModel(choice);
        model_labels[name] = SensorModelLabel(choice);
      }
      sensors_.push_back(SensorSetup{m.name, m.ego_from_sensor, models[name], model_labels[name]});
      summary_.sensors.push_back(
          {m.name, name.empty() ? config_.model.name : name, name.empty() ? "config sensor_model" : "sequence.yaml"});
    }
  }

  // Bad ground truth fails before anything is mapped or written: a scene it cannot score, or a
  // radar whose field of view leaves it.
  void CheckTruth() const {
    if (!visible_) return;
    if (by_key_frames_ && emit_channel_.empty()) {
      throw InputError("scene " + in_.name + ": no frame to score against " + extras_.ground_truth_path +
                       " (the scene has no key frame)");
    }
    for (const Cycle& c : in_.cycles) {
      const SensorSetup* mount = MountOf(c.sensor);
      if (mount == nullptr) continue;  // Integrate names the unknown sensor
      const Eigen::Vector3d at = (c.world_from_ego * mount->ego_from_sensor).translation();
      visible_->CheckCovers(c.stamp_us, at.x(), at.y());
    }
  }

  [[nodiscard]] const SensorSetup* MountOf(const std::string& sensor) const {
    const auto it =
        std::find_if(sensors_.begin(), sensors_.end(), [&](const SensorSetup& s) { return s.name == sensor; });
    return it == sensors_.end() ? nullptr : &*it;
  }

  [[nodiscard]] float OccupiedZ() const { return static_cast<float>(config_.mapper.reference_view_in_ego.z()); }

  // Integrates one cycle, renders what is needed, writes an emitted frame and scores it.
  Step Integrate(const Cycle& c, bool last) {
    Step step;
    RadarScan scan;
    scan.sensor = c.sensor;
    scan.stamp_us = c.stamp_us;
    clock_.Lap(stages_.other);
    scan.detections = c.pcd.empty() ? c.detections : ReadRadarPcd(c.pcd).detections;
    clock_.Lap(stages_.read);
    const auto t0 = Clock::now();
    step.stats = mapper_->Integrate(scan, c.world_from_ego);
    if (c.view_world_from_ego) mapper_->SetViewPose(*c.view_world_from_ego);
    step.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    clock_.Lap(stages_.integrate);
    update_ms_.push_back(step.ms);
    summary_.counts.points_in += step.stats.detections_in;
    summary_.counts.points_kept += step.stats.detections_kept;
    const SensorSetup* mount = MountOf(c.sensor);  // Integrate threw for a sensor without one
    if ((visible_ || lidar_) && mount != nullptr) {
      const Eigen::Isometry3d world_from_sensor = c.world_from_ego * mount->ego_from_sensor;
      const double x = world_from_sensor.translation().x(), y = world_from_sensor.translation().y();
      if (visible_) visible_->AddScan(c.stamp_us, x, y, YawOf(world_from_sensor));
      if (lidar_) lidar_->AddScan(c.stamp_us, x, y, YawOf(world_from_sensor));
      clock_.Lap(stages_.truth);
    }
    if (by_key_frames_) {
      step.emit = c.key_frame && c.sensor == emit_channel_;
    } else if (c.stamp_us >= next_emit_) {
      step.emit = true;
      while (next_emit_ <= c.stamp_us) next_emit_ += cadence_us_;
    }
    // An ego view is drawn only where one is written, scored or asked for.
    const bool wanted = extras_.on_view && (!extras_.view_wanted || extras_.view_wanted(c));
    const bool drawn = step.emit || last || wanted;
    if (drawn) {
      mapper_->RenderEgoView(view_);
      clock_.Lap(stages_.views);
    }
    if (full_) {
      RawBaseline(c, scan, *mount, last);
      clock_.Lap(stages_.metrics);
    }
    if (step.emit && full_) {
      WriteFrame(dir_ / "frames", std::to_string(c.stamp_us), view_, OccupiedZ(), opt_.frames_3d, mapper_->layers(),
                 config_.mapper.log_odds_limit, summary_.written);
      ++summary_.counts.frames;
      clock_.Lap(stages_.outputs);
    }
    step.scored = step.emit && (visible_ || lidar_ || scan_reference_);
    last_scored_ = step.scored;
    if (step.scored) {
      Score();
      ++frames_scored_;
      for (std::size_t k = 0; k < means_.size(); ++k) means_[k].Add(accuracy_.*(AccuracyScores()[k].second));
      clock_.Lap(stages_.scoring);
    }
    if (wanted) extras_.on_view(view_, c);
    return step;
  }

  // The raw baseline: the latest kept detections of every radar, on the same ego grid; and the
  // cell-state figures of both: the map's from its records without a drawn view (Mapper::
  // EgoViewMetrics), except the last scan's, which summary.json holds in full: of the drawn view.
  void RawBaseline(const Cycle& c, const RadarScan& scan, const SensorSetup& mount, bool last) {
    filter_->Apply(scan.detections, kept_);
    auto& world = last_world_detections_[c.sensor];
    world.clear();
    for (const RadarDetection& d : kept_)
      world.push_back(c.world_from_ego * mount.ego_from_sensor * Eigen::Vector3d(d.x_m, d.y_m, d.z_m));
    const Eigen::Isometry3d ego_from_world = c.view_world_from_ego.value_or(c.world_from_ego).inverse();
    std::vector<std::pair<float, float>>& raw = raw_xy_;
    raw.clear();
    for (const auto& [sensor, points] : last_world_detections_) {
      for (const Eigen::Vector3d& p : points) {
        const Eigen::Vector3d e = ego_from_world * p - config_.mapper.reference_view_in_ego;
        raw.emplace_back(static_cast<float>(e.x()), static_cast<float>(e.y()));
      }
    }
    summary_.final_metrics = last ? ComputeMetrics(view_.probability) : MapMetrics();
    summary_.final_raw_metrics = RawDetectionMetrics(raw, mapper_->ego_view_cells(), config_.mapper.resolution_m);
  }

  // The map's metrics of this scan's view from the records. metrics.csv prints the entropy to six
  // digits: where the records' entropy, give or take EntropyBound, could print otherwise than
  // ComputeMetrics' of the drawn view, the view is drawn and counted as ComputeMetrics counts.
  GridMetrics MapMetrics() {
    const GridMetrics m = mapper_->EgoViewMetrics();
    const double bound = EntropyBound(m.cells);
    if (Csv(m.entropy - bound) == Csv(m.entropy + bound)) return m;
    ++recounted_;
    mapper_->RenderEgoView(view_);
    return ComputeMetrics(view_.probability);
  }

  void Score() {
    if (scan_reference_) {
      scan_reference_->Label(view_, labels_);
    } else if (lidar_) {
      lidar_->Label(view_, labels_);
    } else {
      visible_->Label(view_, labels_);
    }
    accuracy_ = ScoreAgainstVisibleTruth(view_.probability, labels_, view_.size_cells);
  }

  void CsvRow(const Cycle& c, const Step& step) {
    const GridMetrics& map = summary_.final_metrics;
    const GridMetrics& raw = summary_.final_raw_metrics;
    csv_ << c.stamp_us << ',' << c.sensor << ',' << step.stats.detections_in << ',' << step.stats.detections_kept << ','
         << step.stats.dynamic_detections << ',' << map.occupied << ',' << map.empty << ',' << map.unknown << ','
         << Csv(map.sparsity) << ',' << Csv(map.entropy) << ',' << raw.occupied << ',' << Csv(raw.sparsity) << ','
         << Csv(raw.entropy) << ',' << (step.emit ? 1 : 0);
    for (const auto& score : AccuracyScores()) csv_ << ',' << (step.scored ? CsvRate(accuracy_.*(score.second)) : "");
    csv_ << ',' << Csv(step.ms) << '\n';
  }

  void Summarise(Clock::time_point t_start) {
    SceneSummary& s = summary_;
    s.scene = in_.name;
    s.format = in_.format;
    s.input_path = opt_.input_path;
    s.version = in_.format == "nuscenes" ? opt_.version : "";
    s.config = config_;
    if (full_) {
      s.fingerprint = extras_.fingerprint.is_null() ? FingerprintJson(SceneFingerprint(in_, config_, opt_, extras_))
                                                    : extras_.fingerprint;
    }
    s.resolution_m = view_.resolution_m;
    s.size_cells = view_.size_cells;
    s.counts.scans = in_.cycles.size();
    s.counts.sensors = in_.mounts.size();
    std::sort(update_ms_.begin(), update_ms_.end());
    s.timings.update_ms_median = update_ms_.empty() ? 0.0 : update_ms_[update_ms_.size() / 2];
    s.timings.update_ms_total = std::accumulate(update_ms_.begin(), update_ms_.end(), 0.0);
    clock_.Lap(stages_.other);
    s.timings.stages = stages_;
    s.timings.stages.read += in_.read_s;  // what was read before the run
    s.timings.metrics_recounted = recounted_;
    s.timings.peak_rss_mb = PeakRssMb();
    s.timings.total_s = std::chrono::duration<double>(Clock::now() - t_start).count() + in_.read_s;
  }

  // The scores of the last scan's view (scored already when it was emitted), their means over the
  // emitted frames, and what the map is scored against, drawn like a map.
  void FinalAccuracy() {
    if (!last_scored_) Score();
    clock_.Lap(stages_.scoring);
    if (full_) {
      EgoGrid truth = view_;
      for (std::size_t k = 0; k < labels_.size(); ++k)
        truth.probability[k] = labels_[k] == kVisibleSurface ? 1.0F : labels_[k] == kVisibleFree ? 0.0F : 0.5F;
      WritePng(dir_ / "final_visible_truth.png", truth);
      WriteNpy(dir_ / "final_visible_truth.npy", truth);
      summary_.written.push_back(dir_ / "final_visible_truth.png");
      summary_.written.push_back(dir_ / "final_visible_truth.npy");
      clock_.Lap(stages_.outputs);
    }
    SceneSummary::Accuracy a;
    a.ground_truth = extras_.ground_truth_path;
    if (lidar_) {
      a.reference = "lidar";
      a.ground_truth = in_.root.string();
      a.lidar_sweeps = lidar_->sweeps();
    }
    if (scan_reference_) {
      a.reference = "radar_scan";
      a.ground_truth = in_.root.string();
    }
    a.frames_scored = frames_scored_;
    a.final = accuracy_;
    a.mean_over_frames = AccuracyMetrics{};
    for (std::size_t k = 0; k < means_.size(); ++k)
      a.mean_over_frames.*(AccuracyScores()[k].second) = means_[k].Value();
    summary_.accuracy = std::move(a);
  }

  const SceneInput& in_;
  const ConfigFile& config_;
  const fs::path dir_;
  const SceneRunOptions& opt_;
  const SceneExtras& extras_;
  const bool full_;
  SceneSummary summary_;
  std::vector<SensorSetup> sensors_;
  std::unique_ptr<Mapper> mapper_;
  std::unique_ptr<RadarFilter> filter_;
  std::unique_ptr<VisibleGroundTruth> visible_;
  std::unique_ptr<LidarReference> lidar_;
  std::shared_ptr<const DenseScanReference> scan_reference_;
  std::ostringstream csv_;
  std::int64_t next_emit_ = 0, cadence_us_ = 0;
  bool by_key_frames_ = false;
  std::string emit_channel_;
  std::vector<std::uint8_t> labels_;
  AccuracyMetrics accuracy_;
  std::size_t frames_scored_ = 0;
  bool last_scored_ = false;  // the last scan's view was scored already: its scores are the final ones
  std::vector<RateMean> means_ = std::vector<RateMean>(AccuracyScores().size());
  std::map<std::string, std::vector<Eigen::Vector3d>> last_world_detections_;
  std::vector<RadarDetection> kept_;
  std::vector<std::pair<float, float>> raw_xy_;
  StageClock clock_;
  std::size_t recounted_ = 0;  // scans whose metrics were counted on the drawn view (MapMetrics)
  SceneSummary::Timings::Stages stages_;
  EgoGrid view_;
  std::vector<double> update_ms_;
};

}  // namespace

double PeakRssMb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0.0;
}

SceneSummary RunScene(const SceneInput& in, const ConfigFile& config,
                      const std::shared_ptr<const SensorModel>& config_model, const fs::path& dir,
                      const SceneRunOptions& options, const SceneExtras& extras) {
  const auto t_start = Clock::now();
  if (in.cycles.empty()) throw InputError("scene " + in.name + ": no radar cycles");
  return SceneRun(in, config, config_model, dir, options, extras).Run(t_start);
}

}  // namespace parmg::pipeline
