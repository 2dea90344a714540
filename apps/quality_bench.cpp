// SPDX-License-Identifier: BSD-3-Clause
// parmg bench --quality: simulated scenes mapped with several configurations and scored against
// what their ground truth lets the radars see; mean ± sd over scenes per configuration.
#include "quality_bench.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/io/lidar_reference.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/pipeline/parallel.hpp"
#include "parmg/pipeline/scene_run.hpp"
#include "parmg/pipeline/scene_sources.hpp"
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
const char* ReferenceName(const std::string& reference) {
  if (reference == "lidar") return "lidar";
  if (reference == "radar") return "radar_scan";
  return "ground_truth";
}

const char* ReferenceText(const std::string& reference, bool simulated) {
  if (reference == "lidar")
    return simulated ? "the LiDAR-visible reference of the scenes' own LIDAR_TOP sweeps"
                     : "the LiDAR-visible reference of the drive's own LiDAR";
  if (reference == "radar") return "the spinning radar's own dense scans (docs/spinning-radar.md)";
  return "the visible ground truth";
}

// A scene of the comparison: a simulated seed, or a scene of a real input.
struct SceneRef {
  std::string label;  // "101" or the scene's name
  std::optional<std::uint64_t> seed;
  std::string not_scored;  // why the scene has no reference (a real input); then no scores
};

int Report(const QualityOptions& opt, const std::vector<SceneRef>& refs, const std::vector<Setup>& setups,
           const std::vector<std::vector<std::optional<pipeline::SceneSummary::Accuracy>>>& results,
           Clock::time_point t0) {
  // 3. Mean ± sd over scenes of each scene's mean over its key frames.
  const bool simulated = opt.dataroot.empty();
  Json doc;
  doc["schema"] = "parmg.bench-quality/1";
  if (simulated) {
    std::vector<std::uint64_t> seeds;
    for (const SceneRef& r : refs) seeds.push_back(*r.seed);
    doc["seeds"] = seeds;
    doc["duration_s"] = opt.duration_s;
  } else {
    doc["input"] = opt.dataroot;
    Json scenes = Json::array();
    for (const SceneRef& r : refs) {
      scenes.push_back({{"scene", r.label}, {"not_scored", r.not_scored.empty() ? Json(nullptr) : Json(r.not_scored)}});
    }
    doc["scenes"] = scenes;
  }
  doc["resolution_m"] = opt.resolution_m;
  doc["sets"] = opt.sets;
  doc["reference"] = ReferenceName(opt.reference);
  doc["per_scene"] = "the mean over the scene's scored key frames (2 Hz)";
  Json configs = Json::array();
  for (std::size_t c = 0; c < setups.size(); ++c) {
    Json entry;
    entry["name"] = setups[c].name;
    entry["path"] = setups[c].path;
    Json scores;
    for (const auto& [score, member] : AccuracyScores()) {
      std::vector<double> values;
      for (const auto& r : results[c]) values.push_back(r ? r->mean_over_frames.*member : std::nan(""));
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
  if (simulated) {
    fmt::print("PARMG map quality: {} simulated scene(s) (seeds {}), {:.0f} s each, at {} m; mean ± sd over scenes\n",
               refs.size(), opt.seeds, opt.duration_s, opt.resolution_m);
  } else {
    std::size_t scored = 0;
    for (const SceneRef& r : refs) scored += r.not_scored.empty() ? 1 : 0;
    fmt::print("PARMG map quality: {} of {} scene(s) of {} scored, at {} m; mean ± sd over scenes\n", scored,
               refs.size(), opt.dataroot, opt.resolution_m);
  }
  fmt::print("of each scene's mean over its key frames, against {} (docs/map-outputs.md)\n\n",
             ReferenceText(opt.reference, simulated));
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

namespace {

// Runs work(0) ... work(count - 1) on 'jobs' threads; the first error stops the rest and is
// rethrown as InputError (one line, exit code 1).
void Parallel(int jobs, std::size_t count, const std::function<void(std::size_t)>& work) {
  try {
    pipeline::ParallelFor(count, jobs, work);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(e.what());
  }
}

// A scene to map with every configuration, and what it is scored against: read once, or once
// per configuration where the reading depends on it (a spinning radar's detection and range gate).
struct Scene {
  SceneRef ref;
  std::unique_ptr<NuScenesDataset> data;  // a simulated seed's own root
  std::vector<pipeline::SceneInput> inputs;
  std::vector<pipeline::SceneExtras> extras;  // the reference (ground truth read, LiDAR or dense scans)
  [[nodiscard]] const pipeline::SceneInput& input(std::size_t config) const {
    return inputs.size() == 1 ? inputs.front() : inputs.at(config);
  }
  [[nodiscard]] const pipeline::SceneExtras& extras_for(std::size_t config) const {
    return extras.size() == 1 ? extras.front() : extras.at(config);
  }
};

// 1a. One scene per seed, simulated (with LiDAR for --reference lidar) into 'tmp', in parallel.
std::vector<Scene> SimulatedScenes(const QualityOptions& opt, const Setup& first, const fs::path& tmp) {
  const std::vector<std::uint64_t> seeds = ParseSeeds(opt.seeds);
  if (!(opt.duration_s >= 1.0 && opt.duration_s <= 3600.0))
    throw InputError(fmt::format("--duration {}: must lie in [1, 3600] s", opt.duration_s));
  if (opt.reference == "radar") throw InputError("--reference radar: needs --dataroot with a spinning radar's folder");
  std::vector<Scene> scenes(seeds.size());
  std::cerr << fmt::format("bench --quality: simulating {} scene(s) of {:.0f} s ...\n", seeds.size(), opt.duration_s);
  const std::vector<sim::SimRadar> radars = RadarsFromConfig(first.config);
  Parallel(opt.jobs, seeds.size(), [&](std::size_t k) {
    Scene& sc = scenes[k];
    sc.ref.label = std::to_string(seeds[k]);
    sc.ref.seed = seeds[k];
    sim::SimulateOptions so;
    so.out = tmp / fmt::format("seed-{}", seeds[k]);
    so.scenes = 1;
    so.seed = seeds[k];
    so.duration_s = opt.duration_s;
    so.lidar = opt.reference == "lidar";
    so.radars = radars;
    const sim::SimulatedScene simulated = sim::SimulateDataset(so).front();
    sc.data = std::make_unique<NuScenesDataset>(so.out, so.version);
    sc.inputs.push_back(pipeline::FromNuScenes(*sc.data, simulated.name));
    pipeline::SceneExtras& x = sc.extras.emplace_back();
    x.ground_truth_path = (so.out / "parmg_ground_truth" / simulated.name).string();
    x.ground_truth = std::make_shared<const GroundTruth>(x.ground_truth_path);
    if (opt.reference == "lidar") x.lidar_reference = LidarReferenceFor(*sc.data, simulated.name);
  });
  return scenes;
}

// 1b. The scenes of a real input, each with the reference `parmg map --reference` would score it
// against; a scene without one is listed with why, and not mapped. A spinning radar's folder is
// read once per configuration (its detection is configured), anything else once. The references
// are read here, before any mapping, so a scene that cannot be read stops the bench before it has
// spent anything.
std::vector<Scene> InputScenes(const QualityOptions& opt, const std::vector<Setup>& setups) {
  const pipeline::ReferenceKind reference = pipeline::ParseReferenceKind(opt.reference);
  std::vector<pipeline::SceneSources> sources;
  sources.emplace_back(opt.dataroot, opt.version, opt.scenes, setups.front().config, reference);
  for (std::size_t c = 1; sources.front().spinning() && c < setups.size(); ++c)
    sources.emplace_back(opt.dataroot, opt.version, opt.scenes, setups[c].config, reference);
  std::vector<Scene> scenes(sources.front().jobs().size());
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    Scene& sc = scenes[k];
    for (const pipeline::SceneSources& from : sources) {
      const pipeline::SceneInput& in = sc.inputs.emplace_back(from.jobs()[k].second());
      pipeline::SceneExtras& x = sc.extras.emplace_back();
      from.AttachReference(in, x);
      if (reference == pipeline::ReferenceKind::kTruth) {
        if (x.ground_truth_path.empty()) {
          x.not_scored = "no parmg_ground_truth/" + in.name +
                         "/ in the input (--reference lidar scores against the "
                         "drive's own LiDAR)";
        } else {
          x.ground_truth = std::make_shared<const GroundTruth>(x.ground_truth_path);
        }
      }
    }
    sc.ref.label = sc.inputs.front().name;
    sc.ref.not_scored = sc.extras.front().not_scored;
    if (!sc.ref.not_scored.empty())
      std::cerr << fmt::format("scene {}: not scored: {}\n", sc.ref.label, sc.ref.not_scored);
  }
  const bool any = std::any_of(scenes.begin(), scenes.end(), [](const Scene& s) { return s.ref.not_scored.empty(); });
  if (!any)
    throw InputError(opt.dataroot + ": no scene has a reference to score against (--reference " + opt.reference + ")");
  return scenes;
}

}  // namespace

int RunQualityBench(const QualityOptions& opt) {
  const auto t0 = Clock::now();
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

  // 1. The scenes: simulated seeds, or the scenes of a real input.
  const ScratchDir tmp("quality");
  std::vector<Scene> scenes =
      opt.dataroot.empty() ? SimulatedScenes(opt, setups.front(), tmp.path) : InputScenes(opt, setups);

  // 2. Map every scored scene with every configuration, scoring its key frames.
  std::cerr << fmt::format("bench --quality: mapping {} scene(s) x {} configuration(s) at {} m ...\n", scenes.size(),
                           setups.size(), opt.resolution_m);
  std::vector<std::vector<std::optional<pipeline::SceneSummary::Accuracy>>> results(
      setups.size(), std::vector<std::optional<pipeline::SceneSummary::Accuracy>>(scenes.size()));
  Progress progress;
  Parallel(opt.jobs, setups.size() * scenes.size(), [&](std::size_t k) {
    const std::size_t c = k / scenes.size(), s = k % scenes.size();
    if (!scenes[s].ref.not_scored.empty()) return;
    pipeline::SceneRunOptions run;
    run.scores_only = true;
    run.input_path = opt.dataroot.empty() ? "simulated" : opt.dataroot;
    run.version = opt.version;
    pipeline::SceneExtras extras = scenes[s].extras_for(c);
    extras.on_progress = progress.For(scenes[s].ref.label);
    const pipeline::SceneSummary summary =
        pipeline::RunScene(scenes[s].input(c), setups[c].config, setups[c].model, tmp.path / "unused", run, extras);
    if (summary.accuracy && summary.accuracy->not_scored.empty()) results[c][s] = *summary.accuracy;
  });

  std::vector<SceneRef> refs;
  for (const Scene& sc : scenes) refs.push_back(sc.ref);
  return Report(opt, refs, setups, results, t0);
}

}  // namespace parmg::cli
