// SPDX-License-Identifier: BSD-3-Clause
// summary.json from a SceneSummary: the keys, their order and their null rules are the file's
// schema (parmg.map-summary/1), so they live here once.
#include <cmath>

#include "parmg/pipeline/scene_run.hpp"

namespace parmg::pipeline {
namespace {

using Json = nlohmann::ordered_json;

Json MetricsJson(const GridMetrics& m) {
  return {{"occupied", m.occupied}, {"empty", m.empty},       {"unknown", m.unknown},
          {"cells", m.cells},       {"sparsity", m.sparsity}, {"entropy", m.entropy}};
}

// NaN (a rate with nothing to count) is a JSON null.
Json Rate(double v) {
  return std::isnan(v) ? Json(nullptr) : Json(v);
}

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

Json AccuracySection(const SceneSummary::Accuracy& a) {
  Json mean;
  for (const auto& [name, member] : AccuracyScores()) mean[name] = Rate(a.mean_over_frames.*member);
  if (!a.not_scored.empty()) return {{"reference", a.reference}, {"not_scored", a.not_scored}};
  const char* definition =
      a.reference == "lidar" ? "LiDAR-visible reference: the drive's own LiDAR rays (LIDAR_TOP, RADIATE's velo_lidar) "
                               "over what the radars could see (docs/map-outputs.md)"
      : a.reference == "radar_scan" ? "the radar's own dense scan at the view's sweep: its strongest 5 % of cells "
                                      "surfaces, its weakest 50 % free "
                                      "(docs/spinning-radar.md)"
                                    : "visible ground truth, ray-cast from the radars (docs/map-outputs.md)";
  Json j = {{"reference", a.reference}, {"ground_truth", a.ground_truth},   {"definition", definition},
            {"tolerance_cells", 1},     {"frames_scored", a.frames_scored}, {"final", AccuracyJson(a.final)},
            {"mean_over_frames", mean}};
  if (a.reference == "lidar") j["lidar_sweeps"] = a.lidar_sweeps;
  return j;
}

}  // namespace

Json SummaryJson(const SceneSummary& s) {
  Json summary;
  summary["schema"] = "parmg.map-summary/1";
  summary["scene"] = s.scene;
  summary["input"] = {{"format", s.format}, {"path", s.input_path}, {"version", s.version}};
  summary["fingerprint"] = s.fingerprint;
  summary["config"] = EffectiveConfigJson(s.config);  // every key of the table (config_file.hpp)
  Json sensors = Json::array();
  for (const SensorUse& u : s.sensors) sensors.push_back({{"name", u.name}, {"model", u.model}, {"from", u.from}});
  summary["sensors"] = sensors;
  summary["grid"] = {{"resolution_m", s.resolution_m},
                     {"size_cells", s.size_cells},
                     {"convention",
                      "row 0 = farthest ahead, column 0 = farthest left; image up = vehicle forward, image left = "
                      "vehicle left; the reference view is the centre cell"},
                     {"world_exports",
                      "final.pcd, final.bt and final.ot are in the world frame, one point or voxel "
                      "per known cell at its centre; occupied at z = the reference view's height, "
                      "empty at z = 0; final.gridmap.gz (MRPT) is the world window, every cell"}};
  summary["counts"] = {{"scans", s.counts.scans},
                       {"frames", s.counts.frames},
                       {"points_in", s.counts.points_in},
                       {"points_kept", s.counts.points_kept},
                       {"sensors", s.counts.sensors}};
  const SceneSummary::Timings::Stages& st = s.timings.stages;
  summary["timings"] = {{"total_s", s.timings.total_s},
                        {"update_ms_median", s.timings.update_ms_median},
                        {"update_ms_total", s.timings.update_ms_total},
                        {"stages_s",
                         {{"read", st.read},
                          {"integrate", st.integrate},
                          {"truth", st.truth},
                          {"views", st.views},
                          {"metrics", st.metrics},
                          {"scoring", st.scoring},
                          {"outputs", st.outputs},
                          {"other", st.other}}},
                        {"metrics_recounted_scans", s.timings.metrics_recounted},
                        {"peak_rss_mb", s.timings.peak_rss_mb}};
  summary["final_metrics"] = MetricsJson(s.final_metrics);
  summary["final_raw_metrics"] = MetricsJson(s.final_raw_metrics);
  summary["accuracy"] = s.accuracy ? AccuracySection(*s.accuracy) : Json(nullptr);
  summary["complete"] = s.complete;
  return summary;
}

}  // namespace parmg::pipeline
