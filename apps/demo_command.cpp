// SPDX-License-Identifier: BSD-3-Clause
// parmg demo: the main job on an embedded default. Until the simulator lands it reads the real
// nuScenes radar sweeps shipped with the tests, one by one, and prints what it read.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "parmg/core/error.hpp"
#include "parmg/core/radar_filter.hpp"
#include "parmg/io/radar_pcd.hpp"

namespace parmg::cli {

Action RegisterDemo(CLI::App& app) {
  auto data_dir = std::make_shared<std::string>(PARMG_DEMO_DATA_DIR);
  CLI::App* sub = app.add_subcommand("demo", "Run the main job on the shipped default data and print what it read");
  sub->add_option("--data", *data_dir, "Folder searched recursively for radar .pcd files")->capture_default_str();

  return [data_dir]() {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::is_directory(*data_dir, ec)) throw InputError(*data_dir + ": not a directory");
    std::vector<fs::path> files;
    for (const auto& entry : fs::recursive_directory_iterator(*data_dir)) {
      if (entry.is_regular_file() && entry.path().extension() == ".pcd") files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) throw InputError(*data_dir + ": holds no .pcd file");

    const RadarFilter filter{RadarFilterConfig{}};
    fmt::print("PARMG demo: {} real nuScenes radar sweeps from {}\n", files.size(), *data_dir);
    fmt::print("(nuScenes data, CC BY-NC-SA 4.0, Motional; mapping arrives with the engine issue)\n\n");
    fmt::print("{:<18}{:>8}{:>8}{:>8}{:>14}{:>16}{:>8}\n", "channel", "points", "kept", "<=50m", "range [m]",
               "rcs [dBsm]", "moving");
    std::vector<RadarDetection> kept;
    int failures = 0;
    for (const fs::path& file : files) {
      try {
        const RadarPcd pcd = ReadRadarPcd(file);
        const auto name = ParseNuScenesFileName(file.filename().string());
        std::size_t kept_quality = 0;
        for (const RadarDetection& d : pcd.detections) {
          if (filter.ClassifyQuality(d) == RadarRejectReason::kKept) ++kept_quality;
        }
        const RadarFilterStats stats = filter.Apply(pcd.detections, kept);
        float r_min = INFINITY, r_max = 0.0F, rcs_min = INFINITY, rcs_max = -INFINITY;
        std::size_t moving = 0;
        for (const RadarDetection& d : kept) {
          const float r = std::hypot(d.x_m, d.y_m);
          r_min = std::min(r_min, r);
          r_max = std::max(r_max, r);
          rcs_min = std::min(rcs_min, d.rcs_dbsm);
          rcs_max = std::max(rcs_max, d.rcs_dbsm);
          if (std::hypot(d.vx_comp_mps, d.vy_comp_mps) > 1.0F) ++moving;
        }
        fmt::print("{:<18}{:>8}{:>8}{:>8}{:>14}{:>16}{:>8}\n", name ? name->channel : file.filename().string(),
                   pcd.detections.size(), kept_quality, stats.kept,
                   kept.empty() ? "-" : fmt::format("{:.1f}-{:.1f}", r_min, r_max),
                   kept.empty() ? "-" : fmt::format("{:.1f}..{:.1f}", rcs_min, rcs_max), moving);
      } catch (const InputError& e) {
        std::cerr << "parmg: error: " << e.what() << "\n";
        ++failures;
      }
    }
    fmt::print(
        "\nkept: the nuScenes devkit's default quality filters; <=50m: kept and within the 50 m range gate;\n"
        "moving: of those, ego-compensated speed above 1 m/s.\n");
    return failures == 0 ? 0 : 1;
  };
}

}  // namespace parmg::cli
