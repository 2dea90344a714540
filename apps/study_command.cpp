// SPDX-License-Identifier: BSD-3-Clause
// parmg study: the thesis's chapter-5 analyses on any dataroot, as CSVs, gnuplot plots and a
// report (docs/study.md).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "commands.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/io/ground_truth.hpp"
#include "parmg/io/lidar_reference.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/pipeline/scene_run.hpp"
#include "parmg/sim/simulate.hpp"
#include "parmg/study/image_quality.hpp"
#include "progress.hpp"

extern char** environ;

namespace parmg::cli {
namespace {

namespace fs = std::filesystem;
using pipeline::Cycle;
using pipeline::SceneExtras;
using pipeline::SceneSummary;

struct StudyOptions {
  std::string input;  // empty: the demo's simulated scene
  std::string out;
  std::string resolutions = "1,0.5,0.25,0.125";
  std::vector<std::string> scenes;
  std::string config = DefaultConfig();
  std::vector<std::string> sets;
  std::string version = "v1.0-mini";
  int jobs = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  double duration_s = 20.0;
  std::uint64_t seed = 1;
  std::string reference = "truth";  // truth: parmg_ground_truth/ where the root has it; lidar: LIDAR_TOP
};

// "1,0.5": numbers > 0, each once, at least one; InputError naming the value otherwise.
std::vector<double> ParseResolutions(const std::string& text) {
  const std::string prefix = "--resolutions " + text + ": ";
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    double v = std::numeric_limits<double>::quiet_NaN();
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size()) throw InputError(prefix + "'" + item + "' is not a number of metres");
    if (!(v > 0.0) || !std::isfinite(v)) throw InputError(prefix + item + " is not a positive cell size");
    if (std::find(out.begin(), out.end(), v) != out.end()) throw InputError(prefix + item + " is given twice");
    out.push_back(v);
  }
  if (!text.empty() && text.back() == ',') throw InputError(prefix + "an empty item after the last comma");
  if (out.empty()) throw InputError(prefix + "an empty list (give cell sizes in metres, e.g. 1,0.5,0.25,0.125)");
  std::sort(out.begin(), out.end(), std::greater<>());  // coarsest first, as the thesis's tables
  return out;
}

// Runs a program found on PATH with 'args'; its exit status (127 when it could not be started).
int Spawn(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return 127;
  int status = 0;
  if (::waitpid(pid, &status, 0) < 0) return 127;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

// gnuplot is on PATH and draws PNG: else one line naming it and how to install it.
void CheckGnuplot() {
  const int rc = Spawn({"gnuplot", "-e", "set terminal pngcairo"}, "/dev/null");
  if (rc == 127) {
    throw InputError(
        "gnuplot: not found on PATH; parmg study draws its plots with it: install it with `sudo apt-get install "
        "gnuplot-nox` (tools/setup.sh does)");
  }
  if (rc != 0) throw InputError("gnuplot: has no pngcairo terminal; install Debian's gnuplot-nox");
}

// One scan's row of a scene's metrics.csv, what the analyses use.
struct ScanRow {
  double t_s = 0.0;
  double occupied = 0, empty = 0, unknown = 0, sparsity = 0, entropy = 0;
  double raw_occupied = 0, raw_sparsity = 0, raw_entropy = 0, points_kept = 0;
};

std::vector<ScanRow> ReadMetrics(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream h(line);
    for (std::string f; std::getline(h, f, ',');) header.push_back(f);
  }
  const auto col = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw InputError(csv.string() + ": no column " + name);
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t c_t = col("timestamp_us"), c_o = col("occupied"), c_e = col("empty"), c_u = col("unknown"),
                    c_s = col("sparsity"), c_h = col("entropy"), c_ro = col("raw_occupied"), c_rs = col("raw_sparsity"),
                    c_rh = col("raw_entropy"), c_k = col("points_kept");
  std::vector<ScanRow> rows;
  double t0 = 0.0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string v; std::getline(ls, v, ',');) f.push_back(v);
    ScanRow r;
    const double t = std::stod(f.at(c_t));
    if (rows.empty()) t0 = t;
    r.t_s = (t - t0) * 1e-6;
    r.occupied = std::stod(f.at(c_o));
    r.empty = std::stod(f.at(c_e));
    r.unknown = std::stod(f.at(c_u));
    r.sparsity = std::stod(f.at(c_s));
    r.entropy = std::stod(f.at(c_h));
    r.raw_occupied = std::stod(f.at(c_ro));
    r.raw_sparsity = std::stod(f.at(c_rs));
    r.raw_entropy = std::stod(f.at(c_rh));
    r.points_kept = std::stod(f.at(c_k));
    rows.push_back(r);
  }
  return rows;
}

// One scene mapped at one resolution.
struct Run {
  double resolution_m = 0.0;
  std::string scene;
  SceneSummary summary;
  std::vector<ScanRow> rows;
  EgoGrid final_view;
  // The map at every key frame of the scene's first key-frame channel (the times the thesis's
  // figures 5.3 and 5.4 score), with its time since the scene's first scan.
  std::vector<std::pair<double, EgoGrid>> key_views;
  std::size_t fused_frames = 0;  // RADAR_FRONT cycles (or the first channel's)
};

double Mean(const std::vector<double>& v) {
  double s = 0.0;
  for (const double x : v) s += x;
  return v.empty() ? std::numeric_limits<double>::quiet_NaN() : s / static_cast<double>(v.size());
}

std::string Num(double v, int digits = 4) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, digits) : "";
}

std::string Res(double r) {
  return fmt::format("{:g}", r);
}

// A gnuplot script that draws 'png' from CSVs; its lines refer to files relative to 'dir'.
void Plot(const fs::path& dir, const std::string& name, const std::string& body) {
  const fs::path script = dir / "plots" / (name + ".gp");
  WriteFileAtomically(script, [&](std::ostream& o) {
    o << "# parmg study: " << name << ".png from the study's CSVs (gnuplot " << name
      << ".gp, run in the study folder)\n"
      << "set terminal pngcairo size 1200,800 font 'Sans,11'\n"
      << "set output '" << name << ".png'\n"
      << "set datafile separator ','\n"
      << "set key outside right top\n"
      << "set grid\n"
      << body;
  });
  const int rc = Spawn({"sh", "-c", "cd \"$0\" && gnuplot \"$1\"", dir.string(), ("plots/" + name + ".gp")},
                       dir / "plots" / (name + ".log"));
  if (rc != 0) {
    // The log goes with the staging folder: its last line goes into the message.
    std::ifstream log(dir / "plots" / (name + ".log"));
    std::string last;
    for (std::string line; std::getline(log, line);) {
      if (line.find_first_not_of(" \t") != std::string::npos) last = line;
    }
    throw InputError((dir / "plots" / (name + ".gp")).string() + ": gnuplot failed (exit " + std::to_string(rc) + ")" +
                     (last.empty() ? "" : ": " + last));
  }
  std::error_code ec;
  fs::remove(dir / "plots" / (name + ".log"), ec);
}

}  // namespace

Action RegisterStudy(CLI::App& app) {
  auto opt = std::make_shared<StudyOptions>();
  CLI::App* sub = app.add_subcommand(
      "study",
      "The thesis's chapter-5 analyses (cell states, sparsity, entropy, agreement across resolutions, runtime, "
      "accuracy) on a dataroot, as CSVs, plots and report.md");
  sub->add_option("dataroot", opt->input, "nuScenes dataroot (default: the demo's simulated scene)");
  sub->add_option("--out", opt->out, "Folder to write (CSVs, PNG plots, report.md, the maps)")->required();
  sub->add_option("--resolutions", opt->resolutions, "Cell sizes in metres, comma-separated")->capture_default_str();
  sub->add_option("--scene", opt->scenes, "Scene to study (repeatable; default: all)");
  sub->add_option("--version", opt->version, "nuScenes version folder")->capture_default_str();
  AddConfigOptions(sub, opt->config, opt->sets, "the maps' settings (grid.resolution_m is each --resolutions')");
  sub->add_option("--jobs", opt->jobs, "Runtime scaling measured with 1 … N maps at once")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  sub->add_option("--duration", opt->duration_s, "Without a dataroot: seconds of the simulated scene")
      ->capture_default_str();
  sub->add_option("--seed", opt->seed, "Without a dataroot: the simulator's seed")->capture_default_str();
  sub->add_option("--reference", opt->reference,
                  "Accuracy against the ground truth (truth) or the scenes' own LIDAR_TOP sweeps (lidar; "
                  "docs/map-outputs.md)")
      ->check(CLI::IsMember({"truth", "lidar"}))
      ->capture_default_str();
  return [opt]() {
    const auto t0 = std::chrono::steady_clock::now();
    // Everything that can be refused is refused before anything is written.
    const std::vector<double> resolutions = ParseResolutions(opt->resolutions);
    std::vector<ConfigFile> configs;
    for (const double r : resolutions) {
      std::vector<std::string> sets = {fmt::format("grid.resolution_m={:.17g}", r)};
      sets.insert(sets.end(), opt->sets.begin(), opt->sets.end());
      configs.push_back(LoadConfig(opt->config, sets));
      ValidateMapperConfig(configs.back().mapper);
      const double cells = std::round(configs.back().mapper.edge_m / r) + 1.0;
      if (cells < 11.0) {
        throw InputError(
            fmt::format("--resolutions {}: a {:g} m view would be {:g} cells wide; SSIM's window needs "
                        "at least 11",
                        Res(r), configs.back().mapper.edge_m, cells));
      }
    }
    fs::path out = fs::path(opt->out).lexically_normal();
    if (out.filename().empty()) out = out.parent_path();  // a trailing separator
    {
      std::error_code ec;
      const fs::path parent = fs::absolute(out, ec).parent_path();
      if (!fs::is_directory(parent, ec)) throw InputError("--out " + opt->out + ": its folder does not exist");
      CheckGnuplot();
    }
    if (!opt->input.empty()) (void)NuScenesDataset(opt->input, opt->version);  // a bad root fails here
    if (opt->input.empty() && !(opt->duration_s >= 1.0 && opt->duration_s <= 600.0)) {
      throw InputError(fmt::format("--duration {}: must lie in [1, 600] s", opt->duration_s));
    }

    StagedFolder staged(out);
    const fs::path dir = staged.staging();
    std::error_code ec;
    fs::create_directories(dir / "plots", ec);
    // What goes wrong from here names the files at their final place, not the staging folder's.
    try {
      Progress progress;
      // 1. The input: the dataroot, or the demo's scene simulated into <out>/dataset.
      fs::path root = opt->input;
      std::string truth_base;
      if (root.empty()) {
        sim::SimulateOptions so;
        so.out = dir / "dataset";
        so.seed = opt->seed;
        so.duration_s = opt->duration_s;
        so.lidar = opt->reference == "lidar";
        so.radars = RadarsFromConfig(configs.front());
        progress.Line(
            fmt::format("study: simulating the demo's scene ({:.0f} s, seed {})", opt->duration_s, opt->seed));
        (void)sim::SimulateDataset(so);
        root = so.out;
      }
      const NuScenesDataset data(root, opt->version);
      const std::vector<std::string> names = opt->scenes.empty() ? data.SceneNames() : opt->scenes;
      if (names.empty()) throw InputError(root.string() + ": its scene table lists no scene: nothing to study");
      std::vector<pipeline::SceneInput> inputs;
      for (const std::string& n : names) inputs.push_back(pipeline::FromNuScenes(data, n));

      // 2. Every scene at every resolution, as parmg map maps it (with the ground truth where the
      // root has it), into maps/<resolution>/<scene>/.
      std::vector<Run> runs;
      for (std::size_t k = 0; k < resolutions.size(); ++k) {
        const ConfigFile& config = configs[k];
        const std::shared_ptr<const SensorModel> model = MakeSensorModel(config.model);
        for (const pipeline::SceneInput& in : inputs) {
          Run run;
          run.resolution_m = resolutions[k];
          run.scene = in.name;
          SceneExtras extras;
          const fs::path truth = root / "parmg_ground_truth" / in.name;
          if (opt->reference == "lidar") {
            extras.lidar_reference = LidarReferenceFor(data, in.name, &extras.not_scored);
          } else if (fs::is_directory(truth, ec)) {
            extras.ground_truth_path = truth.string();
            extras.ground_truth = std::make_shared<const GroundTruth>(truth);
          }
          std::string key_channel;
          for (const Cycle& c : in.cycles) {
            if (c.key_frame) {
              key_channel = c.sensor;
              break;
            }
          }
          const auto is_key = [&in, key_channel](const Cycle& c) { return c.key_frame && c.sensor == key_channel; };
          extras.view_wanted = [&in, is_key](const Cycle& c) { return &c == &in.cycles.back() || is_key(c); };
          extras.on_view = [&in, &run, is_key](const EgoGrid& view, const Cycle& c) {
            if (&c == &in.cycles.back()) run.final_view = view;
            if (is_key(c)) {
              run.key_views.emplace_back(static_cast<double>(c.stamp_us - in.cycles.front().stamp_us) * 1e-6, view);
            }
          };
          extras.on_progress = progress.For(fmt::format("{} at {} m", in.name, Res(resolutions[k])));
          const fs::path maps = dir / "maps" / Res(resolutions[k]) / in.name;
          fs::create_directories(maps, ec);
          pipeline::SceneRunOptions options;
          options.input_path = root.string();
          options.version = opt->version;
          run.summary = pipeline::RunScene(in, config, model, maps, options, extras);
          run.rows = ReadMetrics(maps / "metrics.csv");
          const std::string clock = in.cycles.front().sensor;
          for (const Cycle& c : in.cycles) run.fused_frames += c.sensor == "RADAR_FRONT" ? 1 : 0;
          if (run.fused_frames == 0) {
            for (const Cycle& c : in.cycles) run.fused_frames += c.sensor == clock ? 1 : 0;
          }
          progress.Line(fmt::format("study: {} at {} m: {} scans in {:.2f} s", in.name, Res(resolutions[k]),
                                    run.summary.counts.scans, run.summary.timings.total_s));
          runs.push_back(std::move(run));
        }
      }
      const auto of = [&](double r) {
        std::vector<const Run*> v;
        for (const Run& run : runs) {
          if (run.resolution_m == r) v.push_back(&run);
        }
        return v;
      };

      // 3. The analyses, one CSV each (every figure of the report is a column of one).
      // 3.1 Cell states over time.
      std::ostringstream states, states_summary;
      states << "resolution_m,scene,t_s,occupied,empty,unknown,raw_occupied\n";
      states_summary << "resolution_m,empty_overtakes_unknown_s,mean_occupied,mean_raw_occupied,information_gain\n";
      std::map<double, std::vector<double>> crossing, gain;
      for (const double r : resolutions) {
        std::vector<double> occ, raw, cross;
        for (const Run* run : of(r)) {
          double when = std::numeric_limits<double>::quiet_NaN();
          for (const ScanRow& s : run->rows) {
            states << fmt::format("{},{},{:.6f},{:.0f},{:.0f},{:.0f},{:.0f}\n", Res(r), run->scene, s.t_s, s.occupied,
                                  s.empty, s.unknown, s.raw_occupied);
            occ.push_back(s.occupied);
            raw.push_back(s.raw_occupied);
            if (std::isnan(when) && s.empty > s.unknown) when = s.t_s;
          }
          cross.push_back(when);
        }
        // Over the scenes: the mean of the crossing times of those where empty overtakes unknown.
        std::vector<double> seen;
        for (const double c : cross) {
          if (std::isfinite(c)) seen.push_back(c);
        }
        const double mo = Mean(occ), mr = Mean(raw);
        crossing[r] = {Mean(seen)};
        gain[r] = {mo / mr};
        states_summary << fmt::format("{},{},{:.3f},{:.3f},{:.4f}\n", Res(r), Num(Mean(seen), 3), mo, mr, mo / mr);
      }
      WriteFileAtomically(dir / "cell_states.csv", [&](std::ostream& o) { o << states.str(); });
      WriteFileAtomically(dir / "cell_states_summary.csv", [&](std::ostream& o) { o << states_summary.str(); });

      // 3.2 Sparsity and 3.3 entropy over time, raw against mapped.
      std::ostringstream series, sparsity_summary, entropy_summary;
      series << "resolution_m,scene,t_s,sparsity,raw_sparsity,entropy,raw_entropy\n";
      sparsity_summary << "resolution_m,raw_sparsity_min,raw_sparsity_mean,mapped_sparsity_t0,mapped_sparsity_2s,"
                          "reduction_2s\n";
      entropy_summary << "resolution_m,raw_entropy_mean,mapped_entropy_mean,reduction\n";
      std::map<double, std::array<double, 5>> sp;
      std::map<double, std::array<double, 3>> en;
      for (const double r : resolutions) {
        std::vector<double> raw_s, raw_h, map_h, t0s, at2s, raw2s;
        double raw_min = 1.0;
        for (const Run* run : of(r)) {
          const ScanRow* at2 = nullptr;
          for (const ScanRow& s : run->rows) {
            series << fmt::format("{},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}\n", Res(r), run->scene, s.t_s, s.sparsity,
                                  s.raw_sparsity, s.entropy, s.raw_entropy);
            raw_s.push_back(s.raw_sparsity);
            raw_h.push_back(s.raw_entropy);
            map_h.push_back(s.entropy);
            raw_min = std::min(raw_min, s.raw_sparsity);
            if (s.t_s <= 2.0) at2 = &s;
          }
          if (!run->rows.empty()) t0s.push_back(run->rows.front().sparsity);
          if (at2 != nullptr) {
            at2s.push_back(at2->sparsity);
            raw2s.push_back(at2->raw_sparsity);
          }
        }
        const double reduction = 1.0 - Mean(at2s) / Mean(raw2s);
        sp[r] = {raw_min, Mean(raw_s), Mean(t0s), Mean(at2s), reduction};
        sparsity_summary << fmt::format("{},{:.6f},{:.6f},{:.6f},{:.6f},{:.4f}\n", Res(r), raw_min, Mean(raw_s),
                                        Mean(t0s), Mean(at2s), reduction);
        const double h_red = 1.0 - Mean(map_h) / Mean(raw_h);
        en[r] = {Mean(raw_h), Mean(map_h), h_red};
        entropy_summary << fmt::format("{},{:.6f},{:.6f},{:.4f}\n", Res(r), Mean(raw_h), Mean(map_h), h_red);
      }
      WriteFileAtomically(dir / "sparsity_entropy.csv", [&](std::ostream& o) { o << series.str(); });
      WriteFileAtomically(dir / "sparsity_summary.csv", [&](std::ostream& o) { o << sparsity_summary.str(); });
      WriteFileAtomically(dir / "entropy_summary.csv", [&](std::ostream& o) { o << entropy_summary.str(); });

      // 3.4 Agreement across resolutions, at every key frame as the thesis's figures 5.3 and 5.4:
      // each map against the finest one's at the same time, on the finest grid (study::NearestOnFinerGrid), and
      // PIQE of each map as an image.
      const double finest = resolutions.back();
      std::ostringstream agreement, agreement_summary;
      agreement << "resolution_m,scene,t_s,ssim_vs_finest,piqe\n";
      agreement_summary << "resolution_m,frames,ssim_mean,ssim_min,ssim_share_above_0.85,piqe_mean,piqe_last\n";
      std::map<double, std::array<double, 5>> ag;
      for (const double r : resolutions) {
        std::vector<double> ssims, piqes;
        double ssim_min = 1.0, last_piqe = std::numeric_limits<double>::quiet_NaN();
        std::size_t above = 0;
        for (const Run* run : of(r)) {
          const Run* fine = nullptr;
          for (const Run* f : of(finest)) {
            if (f->scene == run->scene) fine = f;
          }
          for (std::size_t i = 0; i < run->key_views.size() && i < fine->key_views.size(); ++i) {
            const study::GrayImage image = study::MapImage(run->key_views[i].second);
            const study::GrayImage reference = study::MapImage(fine->key_views[i].second);
            const double s =
                study::Ssim(study::NearestOnFinerGrid(image, reference.rows, reference.cols, r / finest), reference);
            const double q = study::Piqe(image);
            ssims.push_back(s);
            piqes.push_back(q);
            ssim_min = std::min(ssim_min, s);
            above += s > 0.85 ? 1 : 0;
            last_piqe = q;
            agreement << fmt::format("{},{},{:.6f},{:.6f},{:.4f}\n", Res(r), run->scene, run->key_views[i].first, s, q);
          }
        }
        const double share = ssims.empty() ? 0.0 : static_cast<double>(above) / static_cast<double>(ssims.size());
        ag[r] = {Mean(ssims), ssim_min, share, Mean(piqes), last_piqe};
        agreement_summary << fmt::format("{},{},{:.6f},{:.6f},{:.4f},{:.4f},{:.4f}\n", Res(r), ssims.size(),
                                         Mean(ssims), ssim_min, share, Mean(piqes), last_piqe);
      }
      WriteFileAtomically(dir / "agreement.csv", [&](std::ostream& o) { o << agreement.str(); });
      WriteFileAtomically(dir / "agreement_summary.csv", [&](std::ostream& o) { o << agreement_summary.str(); });

      // 3.5 Runtime: per map and per fused frame, and maps at once with 1 … jobs workers.
      std::ostringstream runtime, scaling;
      runtime << "resolution_m,view_cells,map_s,ms_per_scan_median,ms_per_fused_frame\n";
      scaling << "resolution_m,workers,maps,wall_s,maps_per_s,speedup\n";
      std::map<double, std::array<double, 3>> rt;
      std::map<double, std::vector<std::pair<int, double>>> speedups;
      for (std::size_t k = 0; k < resolutions.size(); ++k) {
        const double r = resolutions[k];
        std::vector<double> map_s, per_scan, per_frame;
        for (const Run* run : of(r)) {
          map_s.push_back(run->summary.timings.total_s);
          per_scan.push_back(run->summary.timings.update_ms_median);
          per_frame.push_back(run->summary.timings.update_ms_total /
                              static_cast<double>(std::max<std::size_t>(1, run->fused_frames)));
        }
        rt[r] = {Mean(map_s), Mean(per_scan), Mean(per_frame)};
        runtime << fmt::format("{},{},{:.4f},{:.4f},{:.4f}\n", Res(r), of(r).front()->summary.size_cells, Mean(map_s),
                               Mean(per_scan), Mean(per_frame));
        // The first scene mapped by 1 … jobs workers at once (scores only, nothing written).
        const std::shared_ptr<const SensorModel> model = MakeSensorModel(configs[k].model);
        double one = 0.0;
        for (int w = 1; w <= opt->jobs; ++w) {
          pipeline::SceneRunOptions options;
          options.scores_only = true;
          const auto t_w = std::chrono::steady_clock::now();
          std::vector<std::thread> threads;
          std::vector<std::exception_ptr> errors(static_cast<std::size_t>(w));
          for (int i = 0; i < w; ++i) {
            threads.emplace_back([&, i] {
              try {
                (void)pipeline::RunScene(inputs.front(), configs[k], model, dir, options, SceneExtras{});
              } catch (...) {
                errors[static_cast<std::size_t>(i)] = std::current_exception();
              }
            });
          }
          for (std::thread& t : threads) t.join();
          for (const std::exception_ptr& e : errors) {
            if (e) std::rethrow_exception(e);
          }
          const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_w).count();
          const double rate = static_cast<double>(w) / wall;
          if (w == 1) one = rate;
          speedups[r].push_back({w, rate / one});
          scaling << fmt::format("{},{},{},{:.4f},{:.4f},{:.3f}\n", Res(r), w, w, wall, rate, rate / one);
        }
        progress.Line(fmt::format("study: scaling at {} m measured with 1 to {} worker(s)", Res(r), opt->jobs));
      }
      WriteFileAtomically(dir / "runtime.csv", [&](std::ostream& o) { o << runtime.str(); });
      WriteFileAtomically(dir / "scaling.csv", [&](std::ostream& o) { o << scaling.str(); });

      // 3.6 Accuracy where the root has ground truth (or, with --reference lidar, a LiDAR).
      // Only the scenes with a reference have scores.
      const auto has_scores = [](const Run& run) {
        return run.summary.accuracy.has_value() && run.summary.accuracy->not_scored.empty();
      };
      const bool scored = std::any_of(runs.begin(), runs.end(), has_scores);
      const std::string reference_name =
          opt->reference == "lidar" ? "the LiDAR-visible reference" : "the visible ground truth";
      // accuracy.csv's column (from 1) of mean_<score>: resolution, scene, frames_scored, then the
      // mean and the final value of each score in AccuracyScores' order.
      const auto MeanColumn = [](const std::string& score) {
        const auto& scores = pipeline::AccuracyScores();
        for (std::size_t i = 0; i < scores.size(); ++i) {
          if (scores[i].first == score) return 4 + 2 * static_cast<int>(i);
        }
        throw std::logic_error("no score " + score);
      };
      if (scored) {
        std::ostringstream acc;
        acc << "resolution_m,scene,frames_scored";
        for (const auto& [name, field] : pipeline::AccuracyScores()) acc << ",mean_" << name << ",final_" << name;
        acc << "\n";
        for (const Run& run : runs) {
          if (!has_scores(run)) continue;
          acc << fmt::format("{},{},{}", Res(run.resolution_m), run.scene, run.summary.accuracy->frames_scored);
          for (const auto& [name, field] : pipeline::AccuracyScores()) {
            acc << "," << Num(run.summary.accuracy->mean_over_frames.*field, 6) << ","
                << Num(run.summary.accuracy->final.*field, 6);
          }
          acc << "\n";
        }
        WriteFileAtomically(dir / "accuracy.csv", [&](std::ostream& o) { o << acc.str(); });
      }

      // 4. The plots, by gnuplot from the CSVs (plots/*.gp say how).
      std::string per_res_states, per_res_sparsity, per_res_entropy;
      for (std::size_t k = 0; k < resolutions.size(); ++k) {
        const std::string sel =
            fmt::format("(strcol(1) eq '{}' && strcol(2) eq '{}' ? ", Res(resolutions[k]), names.front());
        const std::string sep = k + 1 < resolutions.size() ? ", \\\n     " : "\n";
        per_res_states += fmt::format(
            "'cell_states.csv' every ::1 using 3:{}$4 : 1/0) with lines lw 2 lc {} dt 1 title '{} m occupied', \\\n"
            "     '' every ::1 using 3:{}$5 : 1/0) with lines lw 2 lc {} dt 2 title '{} m empty', \\\n"
            "     '' every ::1 using 3:{}$6 : 1/0) with lines lw 2 lc {} dt 3 title '{} m unknown'{}",
            sel, k + 1, Res(resolutions[k]), sel, k + 1, Res(resolutions[k]), sel, k + 1, Res(resolutions[k]), sep);
        per_res_sparsity += fmt::format(
            "'sparsity_entropy.csv' every ::1 using 3:{}100*$4 : 1/0) with lines lw 2 lc {} title '{} m mapped', \\\n"
            "     '' every ::1 using 3:{}100*$5 : 1/0) with lines lw 1 lc {} dt 2 title '{} m raw'{}",
            sel, k + 1, Res(resolutions[k]), sel, k + 1, Res(resolutions[k]), sep);
        per_res_entropy += fmt::format(
            "'sparsity_entropy.csv' every ::1 using 3:{}$6 : 1/0) with lines lw 2 lc {} title '{} m mapped', \\\n"
            "     '' every ::1 using 3:{}$7 : 1/0) with lines lw 1 lc {} dt 2 title '{} m raw'{}",
            sel, k + 1, Res(resolutions[k]), sel, k + 1, Res(resolutions[k]), sep);
      }
      Plot(dir, "cell_states",
           fmt::format("set title 'Cell states over time ({})'\nset xlabel 'time [s]'\nset ylabel 'cells in the ego "
                       "view'\nset logscale y\nplot {}",
                       names.front(), per_res_states));
      Plot(dir, "sparsity",
           fmt::format("set title 'Sparsity over time, raw detections against the map ({})'\nset xlabel 'time [s]'\n"
                       "set ylabel 'sparsity (share of unknown cells) [%]'\nplot {}",
                       names.front(), per_res_sparsity));
      Plot(dir, "entropy",
           fmt::format("set title 'Entropy over time, raw detections against the map ({})'\nset xlabel 'time [s]'\n"
                       "set ylabel 'mean binary entropy [bit per cell]'\nplot {}",
                       names.front(), per_res_entropy));
      std::string per_res_ssim, per_res_piqe;
      for (std::size_t k = 0; k < resolutions.size(); ++k) {
        const std::string sel =
            fmt::format("(strcol(1) eq '{}' && strcol(2) eq '{}' ? ", Res(resolutions[k]), names.front());
        const std::string sep = k + 1 < resolutions.size() ? ", \\\n     " : "";
        per_res_ssim +=
            fmt::format("'agreement.csv' every ::1 using 3:{}$4 : 1/0) with linespoints lw 2 lc {} title '{} m'{}", sel,
                        k + 1, Res(resolutions[k]), sep);
        per_res_piqe +=
            fmt::format("'agreement.csv' every ::1 using 3:{}$5 : 1/0) with linespoints lw 2 lc {} title '{} m'{}", sel,
                        k + 1, Res(resolutions[k]), sep);
      }
      Plot(
          dir, "agreement",
          fmt::format("set key inside right top\nset multiplot layout 1,2 title 'Agreement across resolutions at every "
                      "key frame ({})'\n"
                      "set xlabel 'time [s]'\nset ylabel 'SSIM against the {} m map'\nset yrange [0:1.05]\n"
                      "plot {}, 0.85 with lines dt 2 lc rgb 'gray' title 'thesis: > 0.85'\n"
                      "set ylabel 'PIQE (lower is better)'\nset yrange [0:100]\nplot {}\nunset multiplot\n",
                      names.front(), Res(finest), per_res_ssim, per_res_piqe));
      Plot(dir, "runtime",
           "set key inside left top\nset title 'Runtime: one map and its scaling with workers'\nset multiplot layout "
           "1,2\n"
           "set xlabel 'cell size [m]'\nset logscale x 2\nset logscale y\nset ylabel 'seconds per map (scene)'\n"
           "plot 'runtime.csv' every ::1 using 1:3 with linespoints lw 2 pt 7 title 'per map', \\\n"
           "     '' every ::1 using 1:($5/1000) with linespoints lw 2 pt 5 title 'per fused frame'\n"
           "unset logscale\nset xlabel 'workers (maps at once)'\nset ylabel 'speed-up over one worker'\n"
           "plot 'scaling.csv' every ::1 using 2:6 with linespoints lw 2 pt 7 title 'all resolutions', "
           "x with lines dt 2 lc rgb 'gray' title 'linear'\nunset multiplot\n");
      if (scored) {
        Plot(dir, "accuracy",
             fmt::format(
                 "set title 'Accuracy against {} (mean over scored key frames)'\n"
                 "set xlabel 'cell size [m]'\nset logscale x 2\nset ylabel 'score'\nset yrange [0:1]\n"
                 "plot 'accuracy.csv' every ::1 using 1:{} with linespoints lw 2 title 'occupied precision', \\\n"
                 "     '' every ::1 using 1:{} with linespoints lw 2 title 'occupied recall', \\\n"
                 "     '' every ::1 using 1:{} with linespoints lw 2 title 'free precision', \\\n"
                 "     '' every ::1 using 1:{} with linespoints lw 2 title 'free recall', \\\n"
                 "     '' every ::1 using 1:{} with linespoints lw 2 title 'mIoU', \\\n"
                 "     '' every ::1 using 1:{} with linespoints lw 2 title 'ROC AUC'\n",
                 reference_name, MeanColumn("occupied_precision"), MeanColumn("occupied_recall"),
                 MeanColumn("free_precision"), MeanColumn("free_recall"), MeanColumn("miou"), MeanColumn("roc_auc")));
      }

      // 5. The report: our figure beside the thesis's, with where it comes from.
      const std::map<double, std::array<const char*, 4>> thesis = {
          // empty overtakes unknown, information gain, raw entropy, -
          {1.0, {"0.38 s", "1.8", "0.9812", ""}},
          {0.5, {"0.41 s", "15.3", "0.9952", ""}},
          {0.25, {"0.61 s", "70.1", "0.9988", ""}},
          {0.125, {"1 s", "306.5", "0.9997", ""}}};
      const auto thesis_of = [&](double r, int i) -> std::string {
        const auto it = thesis.find(r);
        return it == thesis.end() ? "–" : it->second[static_cast<std::size_t>(i)];
      };
      std::ostringstream md;
      md << "# PARMG study of " << (opt->input.empty() ? "the demo's simulated scene" : opt->input) << "\n\n"
         << fmt::format(
                "Scenes: {}. Resolutions: {} m. Config: {} (docs/study.md says how each figure is measured "
                "and where it departs from the thesis's procedure).\n\n",
                fmt::join(names, ", "), fmt::join(resolutions, ", "), opt->config);
      md << "## 1. Cell states over time\n\n![cell states](cell_states.png)\n\n"
         << "| figure | resolution | thesis | PARMG on this data | how measured |\n|---|---|---|---|---|\n";
      for (const double r : resolutions) {
        md << fmt::format(
            "| empty cells overtake unknown ones | {} m | {} | {} | first scan with empty > unknown, "
            "`cell_states_summary.csv` empty_overtakes_unknown_s |\n",
            Res(r), thesis_of(r, 0),
            std::isfinite(crossing[r][0]) ? Num(crossing[r][0], 2) + " s" : "not within the scene");
        md << fmt::format(
            "| information gain | {} m | {} | {} | mean occupied ÷ mean raw-detection cells over all "
            "scans, `cell_states_summary.csv` information_gain |\n",
            Res(r), thesis_of(r, 1), Num(gain[r][0], 1));
      }
      md << "\n## 2. Sparsity over time\n\n![sparsity](sparsity.png)\n\n"
         << "| figure | resolution | thesis | PARMG on this data | how measured |\n|---|---|---|---|---|\n";
      for (const double r : resolutions) {
        md << fmt::format(
            "| raw sparsity | {} m | > 98.7 % | {} % (lowest {} %) | mean over scans, "
            "`sparsity_summary.csv` raw_sparsity_mean (raw_sparsity_min) |\n",
            Res(r), Num(100 * sp[r][1], 2), Num(100 * sp[r][0], 2));
        md << fmt::format(
            "| mapped sparsity at t = 0 | {} m | < 75 % | {} % | first scan, `sparsity_summary.csv` "
            "mapped_sparsity_t0 |\n",
            Res(r), Num(100 * sp[r][2], 2));
        md << fmt::format(
            "| reduction by t = 2 s | {} m | > 60 % | {} % | 1 − mapped ÷ raw at the last scan by 2 s, "
            "`sparsity_summary.csv` reduction_2s |\n",
            Res(r), Num(100 * sp[r][4], 1));
      }
      md << "\n## 3. Entropy over time\n\n![entropy](entropy.png)\n\n"
         << "| figure | resolution | thesis | PARMG on this data | how measured |\n|---|---|---|---|---|\n";
      for (const double r : resolutions) {
        md << fmt::format(
            "| raw entropy | {} m | {} | {} | mean over scans, `entropy_summary.csv` raw_entropy_mean |\n", Res(r),
            thesis_of(r, 2), Num(en[r][0], 4));
        md << fmt::format(
            "| mapped entropy against raw | {} m | −22 % | {} % | mapped ÷ raw means − 1, "
            "−`entropy_summary.csv` reduction |\n",
            Res(r), Num(-100 * en[r][2], 1));
      }
      md << "\n## 4. Agreement across resolutions\n\n![agreement](agreement.png)\n\n"
         << "| figure | resolution | thesis | PARMG on this data | how measured |\n|---|---|---|---|---|\n";
      for (const double r : resolutions) {
        md << fmt::format(
            "| SSIM against the finest ({} m) | {} m | > 0.85 (the 0.25 m maps, mostly) | mean {}, "
            "lowest {}, {} % of key frames above 0.85 | every key frame, on the finest grid (the nearest coarse cell); "
            "Gaussian window σ 1.5, `agreement_summary.csv` ssim_mean, ssim_min, ssim_share_above_0.85 |\n",
            Res(finest), Res(r), Num(ag[r][0], 4), Num(ag[r][1], 4), Num(100 * ag[r][2], 0));
        md << fmt::format(
            "| PIQE | {} m | lower (better) the smaller the cell, lowest at 0.125 m | mean {}, "
            "last {} | every key frame's map as an 8-bit image, `agreement_summary.csv` piqe_mean, "
            "piqe_last |\n",
            Res(r), Num(ag[r][3], 2), Num(ag[r][4], 2));
      }
      md << "\n## 5. Runtime\n\n![runtime](runtime.png)\n\n"
         << "| figure | resolution | thesis | PARMG on this data | how measured |\n|---|---|---|---|---|\n";
      for (const double r : resolutions) {
        md << fmt::format(
            "| time per map | {} m | {} | {} s | the scene mapped with every output written, "
            "`runtime.csv` map_s |\n",
            Res(r), r == 0.125 ? "166.54 s (801 × 801, one process, i9-10900X)" : "–", Num(rt[r][0], 2));
        md << fmt::format(
            "| time per fused frame | {} m | – | {} ms | integration per RADAR_FRONT cycle, "
            "`runtime.csv` ms_per_fused_frame |\n",
            Res(r), Num(rt[r][2], 3));
        const auto& s = speedups[r];
        md << fmt::format(
            "| speed-up with {} workers | {} m | – | {}× | maps at once over one, `scaling.csv` "
            "speedup |\n",
            s.back().first, Res(r), Num(s.back().second, 2));
      }
      if (scored) {
        md << "\n## 6. Accuracy against " << reference_name << "\n\n![accuracy](accuracy.png)\n\n"
           << "The thesis reports none (its data has no ground truth). Mean over the scored key frames, `accuracy.csv` "
              "mean_<score>.\n\n| resolution | occupied precision | occupied recall | free precision | free recall | "
              "mIoU | ROC AUC |\n|---|---|---|---|---|---|---|\n";
        for (const Run& run : runs) {
          if (!has_scores(run)) continue;
          const AccuracyMetrics& a = run.summary.accuracy->mean_over_frames;
          md << fmt::format("| {} m ({}) | {} | {} | {} | {} | {} | {} |\n", Res(run.resolution_m), run.scene,
                            Num(a.occupied_precision, 3), Num(a.occupied_recall, 3), Num(a.free_precision, 3),
                            Num(a.free_recall, 3), Num(a.miou, 3), Num(a.roc_auc, 3));
        }
      }
      WriteFileAtomically(dir / "report.md", [&](std::ostream& o) { o << md.str(); });
      staged.Commit();
      const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::cout << fmt::format(
          "studied {} scene(s) at {} resolution(s) into {} in {:.1f} s: report.md, {} CSVs, {} plots\n", names.size(),
          resolutions.size(), opt->out, total, scored ? 10 : 9, scored ? 6 : 5);
    } catch (const InputError& e) {
      throw InputError(staged.AtFinalPlace(e.what()));
    }
    return 0;
  };
}

}  // namespace parmg::cli
