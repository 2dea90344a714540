// SPDX-License-Identifier: BSD-3-Clause
// parmg map: nuScenes scenes or plain sequence directories to maps, metrics, images and 3D exports.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "map_batch.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/io/lidar_reference.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/io/navtech_polar.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/pipeline/fingerprint.hpp"
#include "parmg/pipeline/parallel.hpp"
#include "parmg/pipeline/scene_run.hpp"
#include "progress.hpp"

namespace parmg::cli {
namespace {

namespace fs = std::filesystem;
using pipeline::SceneExtras;
using pipeline::SceneFingerprint;
using pipeline::SceneInput;
using pipeline::WhyOutdated;

struct MapOptions {
  std::string input;
  std::string out = "out/map";
  std::string config = DefaultConfig();
  std::vector<std::string> sets;
  std::vector<std::string> scenes;
  std::string version = "v1.0-mini";
  int jobs = 1;
  bool force = false;
  double cadence_hz = 0.0;  // 0: every key frame (nuScenes), 2 Hz (sequences)
  bool frames_3d = false;
  std::string shard;  // K/N; "": every scene
  bool status = false;
  bool json = false;
  std::string reference = "truth";  // truth: the ground truth where the root has one; lidar: LIDAR_TOP
};

// Runs 'map' into a staging folder beside 'dir' and moves it into place when it returns. An error
// names the file where it would have been (in 'dir'), and leaves 'dir' as it was. While it runs,
// the staging folder's marker says which host and process map it (--status reads it).
pipeline::SceneSummary RunStaged(const fs::path& dir, const Shard& shard,
                                 const std::function<pipeline::SceneSummary(const fs::path&)>& map) {
  StagedFolder staged(dir);
  try {
    WriteRunMarker(staged.staging(), shard);
    pipeline::SceneSummary s = map(staged.staging());
    std::error_code ec;
    fs::remove(RunMarkerPath(staged.staging()), ec);
    staged.Commit();
    return s;
  } catch (const InputError& e) {
    throw InputError(staged.AtFinalPlace(e.what()));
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
                  "A nuScenes dataroot (holds <version>/scene.json), a sequence directory (holds sequence.yaml) or a "
                  "spinning-radar folder as it ships (Oxford format: radar.timestamps and radar/; RADIATE: "
                  "Navtech_Polar.txt and Navtech_Polar/)")
      ->required();
  sub->add_option("--out", opt->out, "Output folder; one sub-folder per scene")->capture_default_str();
  AddConfigOptions(sub, opt->config, opt->sets, "grid, filter, sensor model and radar mounts");
  sub->add_option("--scene", opt->scenes, "nuScenes scene name(s) to map; default: all");
  sub->add_option("--version", opt->version, "nuScenes version folder")->capture_default_str();
  sub->add_option("--jobs", opt->jobs, "Scenes mapped in parallel")->capture_default_str()->check(CLI::Range(1, 256));
  sub->add_flag("--force", opt->force,
                "Redo scenes whose summary.json has this run's fingerprint (config, input files, options, "
                "plugins, parmg version); without it they are skipped");
  sub->add_option("--cadence", opt->cadence_hz,
                  "Ego-view maps per second for sequence directories (nuScenes: every "
                  "key frame)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_flag("--frames-3d", opt->frames_3d,
                "Also write PCD and .bt for every emitted frame (always for the final one)");
  CLI::Option* shard_option =
      sub->add_option("--shard", opt->shard,
                      "K/N: map only shard K (from 0) of N, the scenes whose index in the list of scene names "
                      "sorted is K modulo N (e.g. --shard $SLURM_ARRAY_TASK_ID/32)");
  sub->add_flag("--status", opt->status,
                "Map nothing: list every scene (of --scene, of --shard) with its state in --out: done, outdated, "
                "failed, running or missing; exit code 0 when all are done, 4 otherwise");
  sub->add_option(
         "--reference", opt->reference,
         "What the maps are scored against: truth (parmg_ground_truth/, where the root has it), radar (a spinning "
         "radar's own dense scans: docs/spinning-radar.md) or lidar (the "
         "scene's own LIDAR_TOP sweeps over what the radars could see; docs/map-outputs.md)")
      ->check(CLI::IsMember({"truth", "lidar", "radar"}))
      ->capture_default_str();
  sub->add_flag("--json", opt->json, "With --status: one JSON object (schema in docs/map-outputs.md)");

  return [opt, shard_option]() {
    // Checked before anything is read or written ("--shard ''" too: an unset $SLURM_ARRAY_TASK_ID).
    const Shard shard = shard_option->count() > 0 ? ParseShard(opt->shard) : Shard{};
    if (opt->json && !opt->status) throw InputError("--json: only with --status (a run's own output is text)");
    // A bare name picks a preset from config/.
    std::error_code ec;
    const ConfigFile config = LoadConfig(opt->config, opt->sets);
    const fs::path input = opt->input;
    // What to map: every scene of a dataroot, or the one sequence; what each is scored against.
    const pipeline::SceneSources sources(input, opt->version, opt->scenes, config,
                                         pipeline::ParseReferenceKind(opt->reference));
    if (!opt->status) {
      fs::create_directories(opt->out, ec);
      if (ec || !fs::is_directory(opt->out)) throw InputError(opt->out + ": cannot create the output folder");
      if (::access(opt->out.c_str(), W_OK) != 0) throw InputError(opt->out + ": the output folder is not writable");
    }
    std::vector<SceneJob> jobs = sources.jobs();
    // Each scene once; with --shard, this shard's share of them (map_batch.hpp).
    const std::size_t all_scenes = ShardOf(jobs, Shard{}).size();
    jobs = ShardOf(jobs, shard);
    pipeline::SceneRunOptions run;
    run.cadence_hz = opt->cadence_hz;
    run.frames_3d = opt->frames_3d;
    run.input_path = input.string();
    run.version = opt->version;
    if (!shard.all()) {
      std::cerr << (jobs.empty()
                        ? fmt::format("shard {}: no scene (the input has {}, fewer than {} shards): nothing to do\n",
                                      shard.Text(), all_scenes, shard.count)
                        : fmt::format("shard {}: {} of {} scene(s)\n", shard.Text(), jobs.size(), all_scenes));
    }
    if (opt->status) {
      StatusRequest request;
      request.input = input;
      request.out = opt->out;
      request.config = &config;
      request.run = run;
      request.shard = shard;
      request.json = opt->json;
      request.sources = &sources;
      return PrintStatus(request, jobs);
    }
    if (jobs.empty()) return 0;

    // Made here, in one thread: reading ModelParams is not thread-safe (it records used keys).
    const std::shared_ptr<const SensorModel> config_model = MakeSensorModel(config.model);
    std::map<std::string, SceneExtras::OwnModel> sensor_models;
    for (const SensorMount& m : config.sensors) {
      if (m.has_model) sensor_models[m.name] = {MakeSensorModel(m.model), m.model.name, SensorModelLabel(m.model)};
    }
    Progress progress;
    progress.scenes = jobs.size();
    std::atomic<int> failed{0}, skipped{0};
    // Each scene on its own: a failure is recorded beside its folder and the others go on.
    pipeline::ParallelFor(jobs.size(), opt->jobs, [&](std::size_t k) {
      std::string name = jobs[k].first;  // a sequence's folder name until its sequence.yaml is read
      std::string digest;
      bool mapped = false;
      try {
        const SceneInput in = jobs[k].second();
        name = in.name;
        SceneExtras extras;
        extras.sensor_models = sensor_models;
        sources.AttachReference(in, extras);
        if (!extras.not_scored.empty()) progress.Line(fmt::format("scene {}: {}", in.name, extras.not_scored));
        // Skipped only when its outputs were made by what this run would make them from.
        const fs::path dir = fs::path(opt->out) / in.name;
        const pipeline::Fingerprint fingerprint = SceneFingerprint(in, config, run, extras);
        digest = fingerprint.digest;
        const std::string why = opt->force ? "--force" : WhyOutdated(dir / "summary.json", fingerprint, config);
        extras.fingerprint = pipeline::FingerprintJson(fingerprint);
        if (why.empty()) {
          ++skipped;
          RemoveFailureRecord(opt->out, in.name);
          progress.Line(
              fmt::format("scene {}: done already with this fingerprint, skipped (--force redoes it)", in.name));
        } else {
          if (fs::exists(dir)) progress.Line(fmt::format("scene {}: recomputing: {}", in.name, why));
          extras.on_progress = progress.For(in.name);
          if (!extras.ground_truth_path.empty())
            extras.ground_truth = std::make_shared<const GroundTruth>(extras.ground_truth_path);
          // Written beside its final folder and moved into place whole: a kill, a full disk or a
          // bad scene leaves the previous outputs (or none), never a mix.
          const pipeline::SceneSummary s = RunStaged(dir, shard, [&](const fs::path& staging) {
            return pipeline::RunScene(in, config, config_model, staging, run, extras);
          });
          RemoveFailureRecord(opt->out, in.name);
          mapped = true;
          progress.Line(fmt::format(
              "scene {}: {} scans, {} frames, sparsity {:.3f} (raw {:.3f}), entropy {:.4f} (raw "
              "{:.4f}), {:.1f} s, in {}",
              in.name, s.counts.scans, s.counts.frames, s.final_metrics.sparsity, s.final_raw_metrics.sparsity,
              s.final_metrics.entropy, s.final_raw_metrics.entropy, s.timings.total_s, dir.string()));
        }
      } catch (const std::exception& e) {
        ++failed;
        progress.Line(fmt::format("parmg: error: scene {}: {}", name, e.what()));
        // For every machine that shares the output folder to see (--status); the outputs in
        // place, if any, stay as they were.
        try {
          WriteFailureRecord(opt->out, name, e.what(), shard, input.string(), digest);
        } catch (const std::exception& record) {
          progress.Line(fmt::format("parmg: error: scene {}: cannot record the failure: {}", name, record.what()));
        }
      }
      progress.Finished(name, mapped);
    });
    std::cout << fmt::format("mapped {} of {} scene(s) into {} ({} skipped, {} failed)\n",
                             jobs.size() - static_cast<std::size_t>(failed) - static_cast<std::size_t>(skipped),
                             jobs.size(), opt->out, skipped.load(), failed.load());
    return failed == 0 ? 0 : 1;
  };
}

}  // namespace parmg::cli
