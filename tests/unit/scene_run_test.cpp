// SPDX-License-Identifier: BSD-3-Clause
// The scene runner (parmg::pipeline): the typed summary of a run, checked against what its input
// implies, and summary.json as that summary.
#include "parmg/pipeline/scene_run.hpp"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <utility>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "files.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/pipeline/fingerprint.hpp"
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

TEST_F(SceneRunStreet, TheFingerprintChangesWithEachThingThatMadeTheOutputs) {
  const test::TempDir tmp("fingerprint");
  fs::copy(kStreet, tmp / "street", fs::copy_options::recursive);
  SceneInput in = FromSequence(tmp / "street");
  const SceneRunOptions options;
  const Fingerprint base = SceneFingerprint(in, config_, options, {});
  EXPECT_EQ(base.parmg_version, ParmgVersion());
  EXPECT_EQ(base.input.files, 3U);
  EXPECT_EQ(base.input.bytes, fs::file_size(kStreet / "sequence.yaml") + fs::file_size(kStreet / "ego_poses.csv") +
                                  fs::file_size(kStreet / "detections.csv"));
  EXPECT_EQ(base.models.files, 1U);  // radar_ism's library
  EXPECT_EQ(base.digest.size(), 32U);
  EXPECT_EQ(SceneFingerprint(in, config_, options, {}).digest, base.digest);  // a function of its inputs

  // Each part alone changes it, and only its own part.
  const ConfigFile other = LoadConfigFile(kPreset, {"grid.resolution_m=0.25", "sensor_model.params.penetration=0.5"});
  const Fingerprint by_config = SceneFingerprint(in, other, options, {});
  EXPECT_NE(by_config.config_md5, base.config_md5);
  EXPECT_EQ(by_config.input.md5, base.input.md5);
  EXPECT_NE(by_config.digest, base.digest);
  SceneRunOptions cadence;
  cadence.cadence_hz = 4;
  EXPECT_NE(SceneFingerprint(in, config_, cadence, {}).digest, base.digest);
  SceneRunOptions frames_3d;
  frames_3d.frames_3d = true;
  EXPECT_NE(SceneFingerprint(in, config_, frames_3d, {}).digest, base.digest);
  fs::last_write_time(tmp / "street/ego_poses.csv",
                      fs::last_write_time(tmp / "street/ego_poses.csv") + std::chrono::seconds(1));
  const Fingerprint by_time = SceneFingerprint(in, config_, options, {});
  EXPECT_NE(by_time.input.md5, base.input.md5);
  EXPECT_EQ(by_time.config_md5, base.config_md5);
  // The names are the input's own, not where it lies: a copy elsewhere with the same times matches.
  fs::copy(tmp / "street", tmp / "moved", fs::copy_options::recursive);
  for (const char* f : {"sequence.yaml", "ego_poses.csv", "detections.csv"})
    fs::last_write_time(tmp / "moved" / f, fs::last_write_time(tmp / "street" / f));
  EXPECT_EQ(SceneFingerprint(FromSequence(tmp / "moved"), config_, options, {}).input.md5, by_time.input.md5);
  fs::remove(tmp / "street/ego_poses.csv");
  EXPECT_THROW(SceneFingerprint(in, config_, options, {}), InputError);
}

TEST_F(SceneRunStreet, WhyOutdatedNamesThePartThatDiffers) {
  const test::TempDir out("outdated");
  const Fingerprint now = SceneFingerprint(input_, config_, {}, {});
  EXPECT_EQ(WhyOutdated(out / "summary.json", now, config_), "no summary.json");
  RunScene(input_, config_, model_, out.path(), {});
  EXPECT_EQ(WhyOutdated(out / "summary.json", now, config_), "");
  const ConfigFile other = LoadConfigFile(kPreset, {"grid.resolution_m=0.5", "filter.max_range_m=40"});
  EXPECT_EQ(WhyOutdated(out / "summary.json", SceneFingerprint(input_, other, {}, {}), other),
            "the configuration changed (filter.max_range_m, grid.resolution_m)");
  SceneRunOptions cadence;
  cadence.cadence_hz = 4;
  EXPECT_EQ(WhyOutdated(out / "summary.json", SceneFingerprint(input_, config_, cadence, {}), config_)
                .rfind("the options changed (", 0),
            0U);
  nlohmann::json s = nlohmann::json::parse(test::Slurp(out / "summary.json"));
  s["fingerprint"]["digest"] = "0";  // the digest is what decides; the parts say why
  s["fingerprint"]["input"]["md5"] = "0";
  std::ofstream(out / "summary.json") << s.dump();
  EXPECT_EQ(WhyOutdated(out / "summary.json", now, config_), "the input changed (files, sizes or modification times)");
  s["fingerprint"]["parmg_version"] = "0.0.1";
  std::ofstream(out / "summary.json") << s.dump();
  EXPECT_EQ(WhyOutdated(out / "summary.json", now, config_),
            std::string("parmg's version changed (0.0.1 -> ") + ParmgVersion() + ")");
  s["complete"] = false;
  std::ofstream(out / "summary.json") << s.dump();
  EXPECT_EQ(WhyOutdated(out / "summary.json", now, config_), "its summary.json is not complete");
  s["complete"] = true;
  s.erase("fingerprint");
  std::ofstream(out / "summary.json") << s.dump();
  EXPECT_EQ(WhyOutdated(out / "summary.json", now, config_), "its summary.json has no fingerprint (an older parmg)");
  std::ofstream(out / "summary.json") << "{ not json";
  EXPECT_EQ(WhyOutdated(out / "summary.json", now, config_), "its summary.json is not valid JSON");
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

// One simulated scene of radar only, into 'out'.
sim::SimulateOptions OneScene(const fs::path& out, std::uint64_t seed, double duration_s) {
  sim::SimulateOptions so;
  so.out = out;
  so.scenes = 1;
  so.seed = seed;
  so.duration_s = duration_s;
  so.lidar = false;
  return so;
}

// A simulated nuScenes scene with its ground truth: one scored frame per sample (key frame).
TEST(SceneRunSimulated, ScoresEveryKeyFrame) {
  const test::TempDir tmp("scene_run");
  const sim::SimulateOptions so = OneScene(tmp / "dataset", 5, 2.0);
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

// metrics.csv's map columns, kept from per-slot records without drawing a view per scan, against
// ComputeMetrics of a view drawn after every scan (docs/map-outputs.md): the same text in every row,
// under the presets and with hit priority and the shield on the Bayes layer (their floors rewrite cells the scan
// already noted, so this run covers them without telling their own note apart).
TEST(SceneRunSimulated, MetricsCsvEqualsAFullRecountOfEveryScansView) {
  const test::TempDir tmp("scene_run_recount");
  const sim::SimulateOptions so = OneScene(tmp / "dataset", 9, 3.0);
  const sim::SimulatedScene scene = sim::SimulateDataset(so).front();
  const NuScenesDataset data(so.out, so.version);
  const SceneInput in = FromNuScenes(data, scene.name);
  const fs::path presets = fs::path(PARMG_FIXTURES_DIR) / "../../config";
  const std::vector<std::pair<std::string, std::vector<std::string>>> runs = {
      {"nuscenes.yaml", {"grid.resolution_m=0.2"}},
      {"thesis.yaml", {"grid.resolution_m=0.25"}},
      {"line_of_sight.yaml", {"grid.resolution_m=0.25"}},
      {"nuscenes.yaml",
       {"grid.resolution_m=0.25", "layers.evidence=bayes", "layers.hit_priority_s=0.2",
        "layers.shield_above_log_odds=2", "layers.shield_max_drop_log_odds=0.5"}}};
  int k = 0;
  for (const auto& [preset, sets] : runs) {
    const ConfigFile config = LoadConfigFile(presets / preset, sets);
    std::vector<GridMetrics> recount;
    SceneExtras extras;
    extras.view_wanted = [](const Cycle&) { return true; };
    extras.on_view = [&](const EgoGrid& view, const Cycle&) { recount.push_back(ComputeMetrics(view.probability)); };
    const fs::path dir = tmp / ("map" + std::to_string(k++));
    const SceneSummary s = RunScene(in, config, MakeSensorModel(config.model), dir, SceneRunOptions{}, extras);
    ASSERT_EQ(recount.size(), in.cycles.size());
    std::istringstream csv(test::Slurp(dir / "metrics.csv"));
    std::string line;
    std::getline(csv, line);  // the header
    for (std::size_t i = 0; i < recount.size(); ++i) {
      ASSERT_TRUE(std::getline(csv, line)) << preset;
      std::vector<std::string> f;
      std::stringstream row(line);
      for (std::string cell; std::getline(row, cell, ',');) f.push_back(cell);
      ASSERT_GE(f.size(), 10U);
      const GridMetrics& m = recount[i];
      const std::string expected =
          fmt::format("{},{},{},{:.6g},{:.6g}", m.occupied, m.empty, m.unknown, m.sparsity, m.entropy);
      EXPECT_EQ(fmt::format("{},{},{},{},{}", f[5], f[6], f[7], f[8], f[9]), expected) << preset << " scan " << i;
    }
    EXPECT_EQ(s.final_metrics.entropy, recount.back().entropy);  // summary.json's: of the drawn last view
    EXPECT_LE(s.timings.metrics_recounted, in.cycles.size() / 50) << preset;
  }
}

}  // namespace
}  // namespace parmg::pipeline
