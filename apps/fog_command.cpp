// SPDX-License-Identifier: BSD-3-Clause
// parmg fog: synthetic fog on a dataroot's LIDAR_TOP sweeps, one foggy dataroot per density
// (docs/fog.md).
#include <chrono>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "parmg/lidar/fog_root.hpp"
#include "progress.hpp"

namespace parmg::cli {
namespace {

struct FogCommandOptions {
  std::string input;
  std::string out;
  std::string betas = "0.05,0.067,0.084,0.1";
  std::uint64_t seed = 1;
  std::vector<std::string> scenes;
  std::string version = "v1.0-mini";
  std::string intensity = "raw";
  std::string bev = "middle";
  int jobs = 1;
  bool fixed_beta = false;
};

}  // namespace

Action RegisterFog(CLI::App& app) {
  auto opt = std::make_shared<FogCommandOptions>();
  CLI::App* sub = app.add_subcommand(
      "fog",
      "Synthetic fog on a nuScenes dataroot's LIDAR_TOP sweeps (Bijelic et al.'s model, as the thesis): one "
      "dataroot per fog density, radar and tables shared untouched");
  sub->add_option("input", opt->input, "A nuScenes dataroot (holds <version>/scene.json)")->required();
  sub->add_option("--out", opt->out, "Output folder: beta_<b>/ per density, parmg_fog/ pictures, parmg_fog.json")
      ->required();
  sub->add_option("--beta", opt->betas,
                  "Fog densities [1/m], comma separated (thesis: visibility 50, 37.3, 29.7, 25 m)")
      ->capture_default_str();
  sub->add_option("--seed", opt->seed, "Random seed; the same seed writes the same bytes")->capture_default_str();
  sub->add_option("--scene", opt->scenes, "Scene name(s) to fog; default: all (the others' LiDAR is left out)");
  sub->add_option("--version", opt->version, "nuScenes version folder")->capture_default_str();
  sub->add_option("--intensity", opt->intensity,
                  "How intensities enter the formula: raw (0..255 as nuScenes stores them; reproduces the thesis's "
                  "visibilities) or unit (divided by 255, as the reference code)")
      ->capture_default_str();
  sub->add_flag("--fixed-beta", opt->fixed_beta,
                "The nominal density everywhere (no random field over azimuth and height)");
  sub->add_option("--jobs", opt->jobs, "Files fogged in parallel (the output does not depend on it)")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  sub->add_option("--bev", opt->bev,
                  "Bird's-eye pictures in parmg_fog/: none, middle (each scene's middle key frame, clear and every "
                  "density side by side) or all key frames")
      ->capture_default_str();

  return [opt]() {
    lidar::FogRootOptions o;
    o.input = opt->input;
    o.out = opt->out;
    o.version = opt->version;
    o.betas = lidar::ParseBetaList(opt->betas, "--beta");
    o.scenes = opt->scenes;
    o.model.seed = opt->seed;
    o.model.intensity = lidar::ParseFogIntensity(opt->intensity, "--intensity");
    o.model.randomize_beta = !opt->fixed_beta;
    o.pictures = lidar::ParseKeyFramePictures(opt->bev, "--bev");
    o.jobs = opt->jobs;

    Progress progress;
    const auto start = std::chrono::steady_clock::now();
    lidar::FogRootProgress callbacks;
    callbacks.file = [&](std::size_t done, std::size_t files) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (!progress.tty) return;
      const double rate = s > 0 ? static_cast<double>(done) / s : 0.0;
      const std::lock_guard<std::mutex> lock(progress.mutex);
      std::cerr << fmt::format("\r\033[Kfog: {}/{} LiDAR sweeps, {:.0f} sweeps/s, ETA {:.0f} s", done, files, rate,
                               rate > 0 ? static_cast<double>(files - done) / rate : 0.0)
                << std::flush;
    };
    callbacks.scene = [&](const std::string& scene, std::size_t files) {
      progress.Line(fmt::format("{}: {} LiDAR sweeps fogged at {} densities", scene, files, o.betas.size()));
    };
    callbacks.failed = [&](const std::string& scene, const std::string& error) {
      progress.Line(fmt::format("parmg: error: scene {}: {}", scene, error));
    };
    const lidar::FogRootReport r = lidar::FogDataroot(o, callbacks);
    if (progress.tty) std::cerr << "\r\033[K" << std::flush;  // the status line goes
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    std::cout << fmt::format("{:>8} {:>10} {:>9} {:>10} {:>9} {:>9} {:>9} {:>9} {:>8}\n", "beta", "visibility",
                             "mean beta", "points in", "near", "kept", "lost", "scatter", "mean I");
    for (const lidar::FogRootBeta& b : r.betas) {
      const lidar::FogStats& s = b.stats;
      const std::uint64_t lidar_in = s.points_in - s.passed_radar;
      const std::uint64_t beyond = lidar_in - s.dropped_near;
      const std::uint64_t lidar_out = s.kept + s.cloud_scatter + s.random_scatter;
      const auto pct = [lidar_in](std::uint64_t v) {
        return lidar_in == 0 ? 0.0 : 100.0 * static_cast<double>(v) / static_cast<double>(lidar_in);
      };
      std::cout << fmt::format("{:>8} {:>8.1f} m {:>9.4f} {:>10} {:>8.1f}% {:>8.1f}% {:>8.1f}% {:>8.1f}% {:>8.2f}\n",
                               b.beta, lidar::ThesisVisibility(b.beta),
                               beyond == 0 ? b.beta : s.beta_sum / static_cast<double>(beyond), s.points_in,
                               pct(s.dropped_near), pct(s.kept), pct(s.lost), pct(s.cloud_scatter + s.random_scatter),
                               lidar_out == 0 ? 0.0 : s.intensity_out_sum / static_cast<double>(lidar_out));
    }
    std::cout << fmt::format(
        "fogged {} LiDAR sweeps of {} scene(s) at {} densities ({} intensities, seed {}) into {} in {:.1f} s; "
        "{} picture(s) in parmg_fog/{}\n",
        r.files, r.scenes.size(), r.betas.size(), lidar::FogIntensityName(o.model.intensity), o.model.seed, opt->out,
        seconds, r.pictures.size(),
        r.failed.empty() ? ""
                         : fmt::format("; {} of {} scene(s) failed: their LIDAR_TOP files are left out",
                                       r.failed.size(), r.failed.size() + r.scenes.size()));
    return r.failed.empty() ? 0 : 1;
  };
}

}  // namespace parmg::cli
