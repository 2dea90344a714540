// SPDX-License-Identifier: BSD-3-Clause
// `parmg calibrate`: fits the sensor model's parameters to a dataroot's own LiDAR on some scenes,
// reports the scores on the others, and writes the fitted model as a config that extends the base.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/lidar_reference.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/pipeline/calibrate.hpp"

namespace parmg::cli {
namespace {

namespace fs = std::filesystem;

struct CalibrateOptions {
  std::string input;
  std::string out;
  std::string config = DefaultConfig();
  std::vector<std::string> sets;
  std::string version = "v1.0-mini";
  int fit_scenes = 0;  // 0: the first half, rounded up
  std::vector<std::string> params = {"detection_probability:0.05:0.8", "p_hit:0.55:0.95"};
  int max_evaluations = 60;
  int jobs = 2;
};

// "name:lo:hi" to a fitted parameter; InputError naming the text otherwise.
pipeline::FittedParam ParseParam(const std::string& text) {
  const auto a = text.find(':'), b = text.rfind(':');
  if (a == std::string::npos || a == b) throw InputError("--param " + text + ": expected NAME:LO:HI");
  pipeline::FittedParam p;
  p.name = text.substr(0, a);
  try {
    std::size_t used = 0;
    p.lo = std::stod(text.substr(a + 1, b - a - 1), &used);
    p.hi = std::stod(text.substr(b + 1), &used);
  } catch (const std::exception&) {
    throw InputError("--param " + text + ": LO and HI must be numbers");
  }
  if (p.name.empty() || !(p.lo < p.hi)) throw InputError("--param " + text + ": expected NAME:LO:HI with LO < HI");
  return p;
}

void PrintScores(const std::string& what, const pipeline::CalibrationScores& before,
                 const pipeline::CalibrationScores& after) {
  std::cout << fmt::format("{:<34}{:>10}{:>10}\n", what, "base", "fitted");
  const auto row = [&](const char* name, double AccuracyMetrics::*m) {
    std::cout << fmt::format("  {:<32}{:>10.3f}{:>10.3f}\n", name, before.mean.*m, after.mean.*m);
  };
  row("ROC AUC", &AccuracyMetrics::roc_auc);
  row("occupied precision", &AccuracyMetrics::occupied_precision);
  row("occupied recall", &AccuracyMetrics::occupied_recall);
  row("free precision", &AccuracyMetrics::free_precision);
  row("free recall", &AccuracyMetrics::free_recall);
  row("mIoU", &AccuracyMetrics::miou);
  std::cout << fmt::format("  {:<32}{:>10.3f}{:>10.3f}\n", "objective (AUC + mIoU) / 2", before.objective,
                           after.objective);
}

}  // namespace

Action RegisterCalibrate(CLI::App& app) {
  auto opt = std::make_shared<CalibrateOptions>();
  CLI::App* sub = app.add_subcommand(
      "calibrate",
      "Fit the sensor model's parameters to a nuScenes dataroot's own LIDAR_TOP sweeps on some scenes, report "
      "the scores on the others, and write the fitted model as a config (docs/radar-ism.md)");
  sub->add_option("dataroot", opt->input, "nuScenes dataroot whose scenes have LIDAR_TOP sweeps")->required();
  sub->add_option("--out", opt->out, "The fitted model: a config that extends --config")->required();
  AddConfigOptions(sub, opt->config, opt->sets, "the base configuration; its sensor model is fitted");
  sub->add_option("--version", opt->version, "nuScenes version folder")->capture_default_str();
  sub->add_option("--fit-scenes", opt->fit_scenes,
                  "Scenes (in table order) to fit on; the rest are reported on (default: the first half)")
      ->check(CLI::Range(0, 100000));
  sub->add_option("--param", opt->params, "A sensor_model.params number to fit, NAME:LO:HI (repeatable)")
      ->capture_default_str();
  sub->add_option("--max-evaluations", opt->max_evaluations, "Nelder-Mead's budget of configurations to score")
      ->check(CLI::Range(3, 10000))
      ->capture_default_str();
  sub->add_option("--jobs", opt->jobs, "Scenes mapped in parallel")->check(CLI::Range(1, 256))->capture_default_str();

  return [opt]() {
    // 1. Everything checked before anything is mapped: the config, the params, the output's folder.
    const ConfigFile base = LoadConfig(opt->config, opt->sets);
    std::vector<pipeline::FittedParam> params;
    for (const std::string& p : opt->params) params.push_back(ParseParam(p));
    const fs::path out = fs::absolute(opt->out);
    std::error_code ec;
    if (fs::is_directory(out, ec)) throw InputError(out.string() + ": is a folder; --out names the model file");
    if (::access(out.parent_path().c_str(), W_OK) != 0)
      throw InputError(out.string() + ": its folder does not exist or is not writable");
    // 2. The scenes with a LiDAR: fitted on the first ones, reported on the rest.
    const NuScenesDataset data(opt->input, opt->version);
    std::vector<pipeline::CalibrationScene> scenes;
    for (const std::string& name : data.SceneNames()) {
      std::string why;
      std::shared_ptr<const LidarReferenceInput> lidar = LidarReferenceFor(data, name, &why);
      if (!lidar) {
        std::cerr << fmt::format("calibrate: scene {}: {}; left out\n", name, why);
        continue;
      }
      scenes.push_back({pipeline::FromNuScenes(data, name), std::move(lidar)});
    }
    if (scenes.empty())
      throw InputError(opt->input + ": no scene has LIDAR_TOP sweeps: nothing to calibrate against; nothing written");
    if (scenes.size() < 2)
      throw InputError(opt->input +
                       ": one scene with LIDAR_TOP sweeps: calibrate needs one to fit on and another "
                       "to report on; nothing written");
    const std::size_t fit = opt->fit_scenes > 0 ? static_cast<std::size_t>(opt->fit_scenes) : (scenes.size() + 1) / 2;
    if (fit >= scenes.size())
      throw InputError(fmt::format("--fit-scenes {}: leaves no scene to report on (the root has {} with a LiDAR)", fit,
                                   scenes.size()));
    pipeline::CalibrationRequest request;
    request.base = base;
    request.params = params;
    request.fit.assign(scenes.begin(), scenes.begin() + static_cast<std::ptrdiff_t>(fit));
    request.report.assign(scenes.begin() + static_cast<std::ptrdiff_t>(fit), scenes.end());
    request.max_evaluations = opt->max_evaluations;
    request.jobs = opt->jobs;
    request.on_evaluation = [&](int n, const std::vector<double>& values, double objective) {
      std::string text;
      for (std::size_t i = 0; i < values.size(); ++i) text += fmt::format(" {}={:.4g}", params[i].name, values[i]);
      std::cerr << fmt::format("calibrate: evaluation {}:{} -> objective {:.4f}\n", n, text, objective);
    };
    std::cerr << fmt::format("calibrate: fitting {} on {} scene(s), reporting on {}\n", params.size(), fit,
                             scenes.size() - fit);
    const pipeline::CalibrationResult r = pipeline::Calibrate(request);

    // 3. The fitted model, written whole, and the scores before and after.
    std::string fit_names, report_names;
    for (const auto& s : request.fit) fit_names += " " + s.input.name;
    for (const auto& s : request.report) report_names += " " + s.input.name;
    WriteFileAtomically(out, [&](std::ostream& o) {
      o << "# PARMG sensor model fitted by `parmg calibrate` to the LIDAR_TOP sweeps of "
        << fs::absolute(opt->input).string() << "\n# fitted on:" << fit_names << "\n# reported on:" << report_names
        << fmt::format("\n# objective (ROC AUC + mIoU) / 2 on the reported scenes: {:.3f} -> {:.3f} ({} evaluations)\n",
                       r.report_before.objective, r.report_after.objective, r.evaluations)
        << "extends: " << ResolveConfig(opt->config) << "\n";
      if (!opt->sets.empty()) o << "# (the --set overrides of the run are not part of this file)\n";
      o << "sensor_model:\n  params:\n";
      for (std::size_t i = 0; i < params.size(); ++i) o << fmt::format("    {}: {:.6g}\n", params[i].name, r.values[i]);
    });
    std::cout << fmt::format("fitted in {} evaluations:", r.evaluations);
    for (std::size_t i = 0; i < params.size(); ++i)
      std::cout << fmt::format(" {} = {:.4g}", params[i].name, r.values[i]);
    std::cout << "\n";
    PrintScores(fmt::format("fitting scenes ({})", request.fit.size()), r.fit_before, r.fit_after);
    PrintScores(fmt::format("reported scenes ({})", request.report.size()), r.report_before, r.report_after);
    std::cout << "wrote " << out.string() << "\n";
    return 0;
  };
}

}  // namespace parmg::cli
