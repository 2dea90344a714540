// SPDX-License-Identifier: BSD-3-Clause
// parmg bench --quality: simulated scenes mapped with several configurations and scored against
// what their ground truth lets the radars see; mean ± sd over scenes per configuration.
#include "quality_bench.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/io/lidar_reference.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/pipeline/scene_run.hpp"
#include "parmg/sim/simulate.hpp"
#include "progress.hpp"
#include "scratch_dir.hpp"

namespace parmg::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;
using pipeline::AccuracyScores;

struct Stat {
  double mean = std::nan(""), sd = std::nan("");
  std::size_t n = 0;
};

Stat MeanSd(const std::vector<double>& values) {
  Stat s;
  double sum = 0.0;
  for (const double v : values) {
    if (!std::isnan(v)) sum += v, ++s.n;
  }
  if (s.n == 0) return s;
  s.mean = sum / static_cast<double>(s.n);
  double ss = 0.0;
  for (const double v : values) {
    if (!std::isnan(v)) ss += (v - s.mean) * (v - s.mean);
  }
  s.sd = s.n > 1 ? std::sqrt(ss / static_cast<double>(s.n - 1)) : 0.0;
  return s;
}

Json Number(double v) {
  return std::isnan(v) ? Json(nullptr) : Json(v);
}

// A configuration of the comparison.
struct Setup {
  std::string name, path;
  ConfigFile config;
  std::shared_ptr<const SensorModel> model;
};

// Each configuration's scores over the scenes (results[config][scene]), as JSON or a table.
int Report(const QualityOptions& opt, const std::vector<std::uint64_t>& seeds, const std::vector<Setup>& setups,
           const std::vector<std::vector<pipeline::SceneSummary::Accuracy>>& results, Clock::time_point t0) {
  // 3. Mean ± sd over scenes of each scene's mean over its key frames.
  Json doc;
  doc["schema"] = "parmg.bench-quality/1";
  doc["seeds"] = seeds;
  doc["duration_s"] = opt.duration_s;
  doc["resolution_m"] = opt.resolution_m;
  doc["sets"] = opt.sets;
  doc["reference"] = opt.reference == "lidar" ? "lidar" : "ground_truth";
  doc["per_scene"] = "the mean over the scene's scored key frames (2 Hz)";
  Json configs = Json::array();
  for (std::size_t c = 0; c < setups.size(); ++c) {
    Json entry;
    entry["name"] = setups[c].name;
    entry["path"] = setups[c].path;
    Json scores;
    for (const auto& [score, member] : AccuracyScores()) {
      std::vector<double> values;
      for (const pipeline::SceneSummary::Accuracy& r : results[c]) values.push_back(r.mean_over_frames.*member);
      const Stat st = MeanSd(values);
      Json per_scene = Json::array();
      for (const double v : values) per_scene.push_back(Number(v));
      scores[score] = {{"mean", Number(st.mean)}, {"sd", Number(st.sd)}, {"scenes", st.n}, {"per_scene", per_scene}};
    }
    entry["scores"] = scores;
    configs.push_back(entry);
  }
  doc["configs"] = configs;
  doc["seconds"] = std::chrono::duration<double>(Clock::now() - t0).count();
  if (opt.json) {
    std::cout << doc.dump(2) << "\n";
    return 0;
  }
  fmt::print("PARMG map quality: {} simulated scene(s) (seeds {}), {:.0f} s each, at {} m; mean ± sd over scenes\n",
             seeds.size(), opt.seeds, opt.duration_s, opt.resolution_m);
  fmt::print("of each scene's mean over its key frames, against {} (docs/map-outputs.md)\n\n",
             opt.reference == "lidar" ? "the LiDAR-visible reference of the scenes' own LIDAR_TOP sweeps"
                                      : "the visible ground truth");
  fmt::print("{:<20}", "score");
  for (const Setup& s : setups) fmt::print("{:>18}", s.name);
  fmt::print("\n");
  for (const auto& [score, member] : AccuracyScores()) {
    fmt::print("{:<20}", score);
    for (const Json& entry : doc["configs"]) {
      const Json& v = entry["scores"][score];
      fmt::print("{:>18}", v["mean"].is_null()
                               ? "-"
                               : fmt::format("{:.3f} ± {:.3f}", v["mean"].get<double>(), v["sd"].get<double>()));
    }
    fmt::print("\n");
  }
  fmt::print("\n{:.1f} s in all\n", doc["seconds"].get<double>());
  return 0;
}

}  // namespace

std::vector<std::uint64_t> ParseSeeds(const std::string& text) {
  std::vector<std::uint64_t> seeds;
  auto bad = [&](const std::string& why) { return InputError("--seeds " + text + ": " + why); };
  auto number = [&](const std::string& s) {
    if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 18)
      throw bad("expected whole numbers, as in 101-108 or 1,4,7-9");
    return static_cast<std::uint64_t>(std::stoull(s));
  };
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::size_t dash = item.find('-');
    if (dash == std::string::npos) {
      seeds.push_back(number(item));
    } else {
      const std::uint64_t a = number(item.substr(0, dash)), b = number(item.substr(dash + 1));
      if (b < a) throw bad("the range " + item + " runs backwards");
      if (b - a >= 1000) throw bad("more than 1000 seeds");
      for (std::uint64_t s = a; s <= b; ++s) seeds.push_back(s);
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (seeds.size() > 1000) throw bad("more than 1000 seeds");
  std::vector<std::uint64_t> sorted = seeds;
  std::sort(sorted.begin(), sorted.end());
  if (const auto twice = std::adjacent_find(sorted.begin(), sorted.end()); twice != sorted.end())
    throw bad("seed " + std::to_string(*twice) + " appears twice");
  return seeds;
}

int RunQualityBench(const QualityOptions& opt) {
  const auto t0 = Clock::now();
  const std::vector<std::uint64_t> seeds = ParseSeeds(opt.seeds);
  if (!(opt.duration_s >= 1.0 && opt.duration_s <= 3600.0))
    throw InputError(fmt::format("--duration {}: must lie in [1, 3600] s", opt.duration_s));
  if (!(opt.resolution_m > 0.0) || !std::isfinite(opt.resolution_m))
    throw InputError(fmt::format("--resolution {}: must be a positive number of metres", opt.resolution_m));
  const std::vector<std::string> names =
      opt.configs.empty() ? std::vector<std::string>{"thesis", "line_of_sight", "nuscenes"} : opt.configs;

  // The configurations, each at the bench's resolution; their models made here, in one thread.
  std::vector<Setup> setups;
  for (const std::string& name : names) {
    Setup s;
    s.path = ResolveConfig(name);
    s.name = fs::path(name).stem().string();
    std::vector<std::string> sets = opt.sets;
    sets.push_back(fmt::format("grid.resolution_m={:.17g}", opt.resolution_m));
    s.config = LoadConfigFile(s.path, sets);
    s.model = MakeSensorModel(s.config.model);
    setups.push_back(std::move(s));
  }

  // 1. Simulate every seed (no LiDAR), in parallel.
  const ScratchDir tmp("quality");
  struct Scene {
    std::uint64_t seed = 0;
    std::unique_ptr<NuScenesDataset> data;
    pipeline::SceneInput input;
    std::shared_ptr<const GroundTruth> truth;
    std::string truth_path;
    std::shared_ptr<const LidarReferenceInput> lidar;
  };
  std::vector<Scene> scenes(seeds.size());
  const int jobs = std::max(1, opt.jobs);
  std::mutex mutex;
  std::string first_error;
  auto parallel = [&](std::size_t count, const std::function<void(std::size_t)>& work) {
    std::atomic<std::size_t> next{0};
    std::atomic<bool> failed{false};
    auto worker = [&] {
      for (std::size_t k = next++; k < count && !failed; k = next++) {
        try {
          work(k);
        } catch (const std::exception& e) {
          const std::lock_guard<std::mutex> lock(mutex);
          if (first_error.empty()) first_error = e.what();
          failed = true;
        }
      }
    };
    std::vector<std::thread> threads;
    for (int t = 1; t < std::min<int>(jobs, static_cast<int>(count)); ++t) threads.emplace_back(worker);
    worker();
    for (std::thread& t : threads) t.join();
    if (!first_error.empty()) throw InputError(first_error);
  };
  std::cerr << fmt::format("bench --quality: simulating {} scene(s) of {:.0f} s ...\n", seeds.size(), opt.duration_s);
  const std::vector<sim::SimRadar> radars = RadarsFromConfig(setups.front().config);
  parallel(seeds.size(), [&](std::size_t k) {
    Scene& sc = scenes[k];
    sc.seed = seeds[k];
    sim::SimulateOptions so;
    so.out = tmp.path / fmt::format("seed-{}", seeds[k]);
    so.scenes = 1;
    so.seed = seeds[k];
    so.duration_s = opt.duration_s;
    so.lidar = opt.reference == "lidar";
    so.radars = radars;
    const sim::SimulatedScene simulated = sim::SimulateDataset(so).front();
    sc.data = std::make_unique<NuScenesDataset>(so.out, so.version);
    sc.input = pipeline::FromNuScenes(*sc.data, simulated.name);
    sc.truth_path = (so.out / "parmg_ground_truth" / simulated.name).string();
    sc.truth = std::make_shared<const GroundTruth>(sc.truth_path);
    if (opt.reference == "lidar") sc.lidar = LidarReferenceFor(*sc.data, simulated.name);
  });

  // 2. Map every scene with every configuration, scoring its key frames.
  std::cerr << fmt::format("bench --quality: mapping {} scene(s) x {} configuration(s) at {} m ...\n", scenes.size(),
                           setups.size(), opt.resolution_m);
  std::vector<std::vector<pipeline::SceneSummary::Accuracy>> results(
      setups.size(), std::vector<pipeline::SceneSummary::Accuracy>(scenes.size()));
  Progress progress;
  parallel(setups.size() * scenes.size(), [&](std::size_t k) {
    const std::size_t c = k / scenes.size(), s = k % scenes.size();
    pipeline::SceneRunOptions run;
    run.scores_only = true;
    run.input_path = "simulated";
    pipeline::SceneExtras extras;
    extras.ground_truth = scenes[s].truth;
    extras.ground_truth_path = scenes[s].truth_path;
    extras.lidar_reference = scenes[s].lidar;
    extras.on_progress = progress.For(scenes[s].input.name);
    results[c][s] =
        *pipeline::RunScene(scenes[s].input, setups[c].config, setups[c].model, tmp.path / "unused", run, extras)
             .accuracy;
  });

  return Report(opt, seeds, setups, results, t0);
}

}  // namespace parmg::cli
