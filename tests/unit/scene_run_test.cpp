// SPDX-License-Identifier: BSD-3-Clause
// The scene runner (parmg::pipeline): the typed summary of a run, checked against what its input
// implies, and summary.json as that summary.
#include "parmg/pipeline/scene_run.hpp"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <utility>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "files.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/sim/simulate.hpp"
#include "temp_dir.hpp"

namespace parmg::pipeline {
namespace {

namespace fs = std::filesystem;

const fs::path kStreet = fs::path(PARMG_FIXTURES_DIR) / "sequence_street";
const fs::path kPreset = fs::path(PARMG_FIXTURES_DIR) / "../../config/nuscenes.yaml";

// What detections.csv holds: its rows, and the (timestamp, sensor) cycles they form.
struct CsvCounts {
  std::size_t rows = 0;
  std::set<std::pair<std::int64_t, std::string>> cycles;
  std::int64_t first_us = INT64_MAX, last_us = INT64_MIN;
};

CsvCounts CountDetections(const fs::path& csv) {
  CsvCounts counts;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::size_t a = line.find(','), b = line.find(',', a + 1);
    const std::int64_t stamp = std::stoll(line.substr(0, a));
    counts.cycles.emplace(stamp, line.substr(a + 1, b - a - 1));
    counts.first_us = std::min(counts.first_us, stamp);
    counts.last_us = std::max(counts.last_us, stamp);
    ++counts.rows;
  }
  return counts;
}

std::size_t Lines(const fs::path& path) {
  std::istringstream text(test::Slurp(path));
  std::size_t n = 0;
  for (std::string line; std::getline(text, line);) ++n;
  return n;
}

class SceneRunStreet : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = LoadConfigFile(kPreset, {"grid.resolution_m=0.25"});
    model_ = MakeSensorModel(config_.model);
    input_ = FromSequence(kStreet);
  }
  ConfigFile config_;
  std::shared_ptr<const SensorModel> model_;
  SceneInput input_;
};

TEST_F(SceneRunStreet, SummaryCountsWhatTheSequenceHolds) {
  const test::TempDir out("scene_run");
  SceneRunOptions options;
  options.input_path = kStreet.string();
  std::size_t progress_calls = 0;
  SceneExtras extras;
  extras.on_progress = [&](std::size_t, std::size_t scans, double) {
    ++progress_calls;
    EXPECT_EQ(scans, input_.cycles.size());
  };
  const SceneSummary s = RunScene(input_, config_, model_, out.path(), options, extras);

  const CsvCounts csv = CountDetections(kStreet / "detections.csv");
  EXPECT_EQ(s.scene, "street");  // sequence.yaml's name
  EXPECT_EQ(s.format, "sequence");
  EXPECT_EQ(s.version, "");  // only nuScenes inputs have one
  EXPECT_EQ(s.input_path, kStreet.string());
  EXPECT_EQ(s.counts.scans, csv.cycles.size());  // one scan per (timestamp, sensor)
  EXPECT_EQ(s.counts.points_in, csv.rows);       // every detection is offered to the mapper
  EXPECT_LE(s.counts.points_kept, s.counts.points_in);
  EXPECT_EQ(s.counts.sensors, 2U);  // FRONT and LEFT
  // A sequence emits at 2 Hz from its first scan: t0, t0 + 0.5 s, ... up to the last scan (the
  // radars cycle far faster than 2 Hz, so every half second has a scan to emit at).
  EXPECT_EQ(s.counts.frames, static_cast<std::size_t>((csv.last_us - csv.first_us) / 500000 + 1));
  EXPECT_EQ(progress_calls, (s.counts.scans + 24) / 25);  // scans 1, 26, 51, ...

  // Both radars use the config's model: sequence.yaml names none.
  ASSERT_EQ(s.sensors.size(), 2U);
  EXPECT_EQ(s.sensors[0].name, "FRONT");
  EXPECT_EQ(s.sensors[1].name, "LEFT");
  for (const SensorUse& u : s.sensors) {
    EXPECT_EQ(u.model, config_.model.name);
    EXPECT_EQ(u.from, "config sensor_model");
  }

  // The ego view is the configured grid; every cell is in exactly one state.
  EXPECT_DOUBLE_EQ(s.resolution_m, 0.25);
  const auto cells = static_cast<std::size_t>(s.size_cells * s.size_cells);
  for (const GridMetrics* m : {&s.final_metrics, &s.final_raw_metrics}) {
    EXPECT_EQ(m->cells, cells);
    EXPECT_EQ(m->occupied + m->empty + m->unknown, cells);
    EXPECT_DOUBLE_EQ(m->sparsity, static_cast<double>(m->unknown) / static_cast<double>(cells));
  }
  EXPECT_GT(s.final_metrics.occupied, 0U);  // a wall and two poles
  // The raw baseline marks only detection cells; the map also clears the space before them.
  EXPECT_EQ(s.final_raw_metrics.empty, 0U);
  EXPECT_GT(s.final_metrics.empty, 0U);

  EXPECT_FALSE(s.accuracy.has_value());  // no ground truth given
  EXPECT_TRUE(s.complete);
  EXPECT_GE(s.timings.total_s, 0.0);
  EXPECT_LE(s.timings.update_ms_median, s.timings.update_ms_total);

  // The files: metrics.csv has a row per scan, frames/ one PNG per emitted frame, and
  // summary.json is SummaryJson of the returned summary.
  EXPECT_EQ(Lines(out / "metrics.csv"), s.counts.scans + 1);
  std::size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(out / "frames")) pngs += e.path().extension() == ".png" ? 1 : 0;
  EXPECT_EQ(pngs, s.counts.frames);
  for (const fs::path& p : s.written) EXPECT_TRUE(fs::is_regular_file(p)) << p;
  ASSERT_FALSE(s.written.empty());
  EXPECT_EQ(s.written.back(), out / "summary.json");
  EXPECT_EQ(test::Slurp(out / "summary.json"), SummaryJson(s).dump(2) + "\n");
  const nlohmann::json j = nlohmann::json::parse(test::Slurp(out / "summary.json"));
  EXPECT_EQ(j["counts"]["scans"].get<std::size_t>(), s.counts.scans);
  EXPECT_TRUE(j["accuracy"].is_null());
}

TEST_F(SceneRunStreet, CadenceSetsTheFrames) {
  const test::TempDir out("scene_run");
  SceneRunOptions options;
  options.cadence_hz = 1.0;
  const SceneSummary s = RunScene(input_, config_, model_, out.path(), options);
  const CsvCounts csv = CountDetections(kStreet / "detections.csv");
  EXPECT_EQ(s.counts.frames, static_cast<std::size_t>((csv.last_us - csv.first_us) / 1000000 + 1));
}

TEST_F(SceneRunStreet, ScoresOnlyWritesNothing) {
  const test::TempDir out("scene_run", test::TempDir::Create::kNo);
  SceneRunOptions options;
  options.scores_only = true;
  const SceneSummary s = RunScene(input_, config_, model_, out.path(), options);
  EXPECT_FALSE(fs::exists(out.path()));
  EXPECT_TRUE(s.written.empty());
  EXPECT_EQ(s.counts.frames, 0U);  // frames counts the frames written
  EXPECT_EQ(s.counts.scans, input_.cycles.size());
}

// A simulated nuScenes scene with its ground truth: one scored frame per sample (key frame).
TEST(SceneRunSimulated, ScoresEveryKeyFrame) {
  const test::TempDir tmp("scene_run");
  sim::SimulateOptions so;
  so.out = tmp / "dataset";
  so.scenes = 1;
  so.seed = 5;
  so.duration_s = 2.0;
  so.lidar = false;
  const sim::SimulatedScene scene = sim::SimulateDataset(so).front();
  const NuScenesDataset data(so.out, so.version);
  const SceneInput in = FromNuScenes(data, scene.name);
  const ConfigFile config = LoadConfigFile(kPreset, {"grid.resolution_m=0.5"});
  SceneExtras extras;
  extras.ground_truth_path = (so.out / "parmg_ground_truth" / scene.name).string();
  extras.ground_truth = std::make_shared<const GroundTruth>(extras.ground_truth_path);
  SceneRunOptions options;
  options.version = so.version;
  const SceneSummary s = RunScene(in, config, MakeSensorModel(config.model), tmp / "map", options, extras);

  // The samples: the key frames of the channel that has the first one.
  std::string channel;
  std::size_t samples = 0;
  for (const Cycle& c : in.cycles) {
    if (c.key_frame && channel.empty()) channel = c.sensor;
    samples += c.key_frame && c.sensor == channel ? 1 : 0;
  }
  EXPECT_GT(samples, 0U);
  EXPECT_EQ(s.format, "nuscenes");
  EXPECT_EQ(s.version, so.version);
  EXPECT_EQ(s.counts.scans, scene.radar_sweeps);
  EXPECT_EQ(s.counts.frames, samples);
  ASSERT_TRUE(s.accuracy.has_value());
  EXPECT_EQ(s.accuracy->ground_truth, extras.ground_truth_path);
  EXPECT_EQ(s.accuracy->frames_scored, samples);
  const AccuracyMetrics& a = s.accuracy->final;
  EXPECT_GT(a.visible_surface, 0U);  // the street has buildings in range
  EXPECT_LE(a.map_known, a.visible_surface + a.visible_free);
  for (const auto& [name, member] : AccuracyScores()) {
    const double v = a.*member, mean = s.accuracy->mean_over_frames.*member;
    EXPECT_TRUE(std::isnan(v) || (v >= 0.0 && v <= 1.0)) << name;
    EXPECT_TRUE(std::isnan(mean) || (mean >= 0.0 && mean <= 1.0)) << name;
  }
  EXPECT_TRUE(fs::is_regular_file(tmp / "map" / "final_visible_truth.png"));
  const nlohmann::json j = nlohmann::json::parse(test::Slurp(tmp / "map" / "summary.json"));
  EXPECT_EQ(j["accuracy"]["frames_scored"].get<std::size_t>(), samples);
}

}  // namespace
}  // namespace parmg::pipeline
