// SPDX-License-Identifier: BSD-3-Clause
// parmg simulate: a nuScenes-layout dataset of simulated street scenes with ground truth.
#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "commands.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/sim/simulate.hpp"

namespace parmg::cli {

std::vector<sim::SimRadar> RadarsFromConfig(const ConfigFile& config) {
  std::vector<sim::SimRadar> radars;
  for (const SensorMount& m : config.sensors) radars.push_back(sim::SimRadar{m.name, m.ego_from_sensor});
  return radars;
}

void PrintSimulatedScene(const sim::SimulatedScene& s) {
  std::cerr << fmt::format(
      "{}: {} radar sweeps ({:.0f} clusters each, {:.0f} % kept), {} LiDAR sweeps, {} samples, {} annotations; "
      "kept per fused frame {:.1f} ± {:.1f} ({:.1f} ± {:.1f} within 50 m)\n",
      s.name, s.radar_sweeps, s.sweep_points_mean, 100.0 * s.kept_fraction, s.lidar_sweeps, s.samples, s.annotations,
      s.fused_kept_mean, s.fused_kept_sd, s.fused_kept_50m_mean, s.fused_kept_50m_sd);
}

Action RegisterSimulate(CLI::App& app) {
  auto opt = std::make_shared<sim::SimulateOptions>();
  auto out = std::make_shared<std::string>();
  auto config = std::make_shared<std::string>(DefaultConfig());
  auto sets = std::make_shared<std::vector<std::string>>();
  CLI::App* sub = app.add_subcommand(
      "simulate",
      "Simulate street scenes (five ARS 408-21 radars, a 32-beam LiDAR, ground truth) and write them in "
      "nuScenes layout");
  sub->add_option("--out", *out, "Dataset root to write (v1.0-mini/, samples/, sweeps/, parmg_ground_truth/)")
      ->required();
  sub->add_option("--scenes", opt->scenes, "Number of scenes")->capture_default_str();
  sub->add_option("--seed", opt->seed, "Random seed; the same seed writes the same bytes")->capture_default_str();
  sub->add_option("--duration", opt->duration_s, "Seconds per scene")->capture_default_str();
  sub->add_option("--version", opt->version, "nuScenes version folder for the tables")->capture_default_str();
  // Only the config's sensors: list reaches the simulator (--set sensors[0].yaw_deg=2); the rest
  // of the config is read and checked all the same, so a bad key fails here as in `parmg map`.
  AddConfigOptions(sub, *config, *sets, "its sensors: list places the radars");
  sub->add_flag(
      "--no-lidar", [opt](std::int64_t) { opt->lidar = false; }, "Leave out LIDAR_TOP");
  sub->add_flag("--force", opt->force, "Overwrite a dataset already in --out");
  return [opt, out, config, sets]() {
    opt->out = *out;
    opt->radars = RadarsFromConfig(LoadConfig(*config, *sets));
    const auto scenes = sim::SimulateDataset(*opt, PrintSimulatedScene);
    std::cout << fmt::format("wrote {} scene(s) of {:.1f} s into {} ({}/, ground truth in parmg_ground_truth/)\n",
                             scenes.size(), opt->duration_s, opt->out.string(), opt->version);
    return 0;
  };
}

}  // namespace parmg::cli
