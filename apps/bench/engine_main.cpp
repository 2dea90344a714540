// SPDX-License-Identifier: BSD-3-Clause
// parmg_bench_engine: the PARMG half of `parmg bench`, in a process that loads only what the
// engine needs (no PCL, VTK, OctoMap or MRPT), so its peak RSS is the engine's, as a program
// embedding libparmg would see it. Prints one JSON object; `parmg bench` runs it.
// Usage: parmg_bench_engine CONFIG EDGE_M FRAMES SEED RESOLUTION_M... [--set KEY=VALUE]...
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../exit_codes.hpp"
#include "parmg/core/error.hpp"
#include "parmg/core/simd.hpp"
#include "parmg/io/config_file.hpp"
#include "synthetic_load.hpp"

namespace {

using Clock = std::chrono::steady_clock;

// Peak resident set of this process image (VmHWM): unlike getrusage's ru_maxrss, which Linux
// carries over an execve, it is reset when the program starts.
double PeakRssMb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 6) {
    std::cerr << "usage: parmg_bench_engine CONFIG EDGE_M FRAMES SEED RESOLUTION_M... [--set KEY=VALUE]...\n";
    return 2;
  }
  return parmg::app::RunWithExitCodes([&] {
    // `parmg bench --set`, passed on: the resolutions end at the first --set.
    std::vector<double> resolutions;
    std::vector<std::string> sets;
    for (int k = 5; k < argc; ++k) {
      if (std::string(argv[k]) == "--set" && k + 1 < argc) {
        sets.emplace_back(argv[++k]);
      } else if (sets.empty()) {
        resolutions.push_back(std::stod(argv[k]));
      } else {
        throw parmg::InputError(std::string("parmg_bench_engine: ") + argv[k] + ": a resolution after --set");
      }
    }
    const parmg::ConfigFile config = parmg::LoadConfigFile(argv[1], sets);
    const double edge_m = std::stod(argv[2]);
    parmg::bench::LoadSpec spec;
    spec.frames = std::stoi(argv[3]);
    spec.seed = static_cast<std::uint32_t>(std::stoul(argv[4]));
    spec.max_range_m = config.mapper.filter.max_range_m;
    const auto load = parmg::bench::MakeLoad(config.sensors, spec);
    const auto model = parmg::MakeSensorModel(config.model);
    nlohmann::json out;
    out["baseline_rss_mb"] = PeakRssMb();
    out["simd"] = parmg::SimdName(parmg::ActiveSimd());  // the kernels that ran
    out["runs"] = nlohmann::json::array();
    for (const double resolution_m : resolutions) {
      parmg::MapperConfig mc = config.mapper;
      mc.resolution_m = resolution_m;
      mc.edge_m = edge_m;
      std::vector<double> integrate_s, render_s, metrics_s, touched, reread;
      std::size_t occupied = 0, empty = 0, cells = 0;
      std::int64_t window = 0;
      {
        parmg::Mapper mapper(mc, parmg::SensorsFromMounts(config.sensors, model));
        window = mapper.layers().side_cells();
        parmg::EgoGrid view;
        for (const auto& frame : load) {
          std::size_t n = 0;
          const auto t0 = Clock::now();
          for (const auto& s : frame.scans) {
            const parmg::ScanStats stats = mapper.Integrate(s.scan, s.world_from_ego);
            n += stats.free_cells + stats.occupied_cells;
          }
          const auto t1 = Clock::now();
          mapper.RenderEgoView(view);
          const auto t2 = Clock::now();
          (void)mapper.EgoViewMetrics();  // what parmg map does after every scan instead of drawing the view
          const auto t3 = Clock::now();
          integrate_s.push_back(std::chrono::duration<double>(t1 - t0).count());
          render_s.push_back(std::chrono::duration<double>(t2 - t1).count());
          metrics_s.push_back(std::chrono::duration<double>(t3 - t2).count());
          reread.push_back(static_cast<double>(mapper.view_metrics_slots_read()));
          touched.push_back(static_cast<double>(n));
        }
        for (const float p : view.probability) {
          occupied += p > 0.55F;
          empty += p < 0.45F;
        }
        cells = view.probability.size();
      }
      out["runs"].push_back({{"resolution_m", mc.resolution_m},
                             {"window_cells_per_side", window},
                             {"integrate_s", integrate_s},
                             {"ego_view_s", render_s},
                             {"view_metrics_s", metrics_s},
                             {"view_metrics_slots_read", reread},
                             {"cells_touched", touched},
                             {"peak_rss_mb", PeakRssMb()},
                             {"occupied_fraction", static_cast<double>(occupied) / static_cast<double>(cells)},
                             {"empty_fraction", static_cast<double>(empty) / static_cast<double>(cells)}});
    }
    std::cout << out.dump() << "\n";
    return 0;
  });
}
