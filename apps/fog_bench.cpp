// SPDX-License-Identifier: BSD-3-Clause
#include "fog_bench.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "parmg/core/error.hpp"
#include "parmg/io/lidar_pcd_bin.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/sim/simulate.hpp"
#include "scratch_dir.hpp"

namespace parmg::cli {

FogBenchResult RunFogBench(const FogBenchOptions& options) {
  if (options.passes < 1) throw InputError("fog bench: passes " + std::to_string(options.passes) + ": must be >= 1");
  lidar::FogOptions model;
  model.beta = options.beta;
  model.seed = options.seed;
  model.intensity = options.intensity;
  lidar::Fogger fogger(model);  // checks beta

  const ScratchDir scratch("fog-bench");
  sim::SimulateOptions so;
  so.out = scratch.path / "clear";
  so.duration_s = options.duration_s;
  so.seed = options.seed;
  (void)sim::SimulateDataset(so);
  const NuScenesDataset dataset(so.out, so.version);
  const NuScenesScene scene = dataset.Scene(dataset.SceneNames().front(), "LIDAR_TOP");
  std::vector<std::filesystem::path> files;
  for (const NuScenesSweep& s : scene.sweeps) files.push_back(s.file);
  if (files.empty()) throw InputError("fog bench: the simulated scene has no LIDAR_TOP sweeps");
  const std::filesystem::path out = scratch.path / "foggy";
  std::filesystem::create_directories(out);
  std::vector<std::filesystem::path> targets;
  for (const auto& f : files) targets.push_back(out / f.filename());
  std::vector<std::string> names;
  for (const auto& f : files) names.push_back(f.filename().string());

  using Clock = std::chrono::steady_clock;
  const auto ms = [](Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
  FogBenchResult r;
  r.frames = files.size();
  r.read_ms = r.fog_ms = r.write_ms = r.total_ms = std::numeric_limits<double>::infinity();
  std::vector<LidarPoint> in, fog;
  std::uint64_t points = 0;
  for (int pass = 0; pass < options.passes; ++pass) {
    Clock::duration read{}, fogging{}, write{};
    points = 0;
    lidar::FogStats stats;
    const Clock::time_point start = Clock::now();
    for (std::size_t i = 0; i < files.size(); ++i) {
      const Clock::time_point t0 = Clock::now();
      ReadLidarPcdBin(files[i], in);
      const Clock::time_point t1 = Clock::now();
      fogger.Apply(in, names[i], fog, stats);
      const Clock::time_point t2 = Clock::now();
      WriteLidarPcdBin(targets[i], fog);
      const Clock::time_point t3 = Clock::now();
      read += t1 - t0;
      fogging += t2 - t1;
      write += t3 - t2;
      points += in.size();
    }
    const double n = static_cast<double>(files.size());
    r.total_ms = std::min(r.total_ms, ms(Clock::now() - start) / n);
    r.read_ms = std::min(r.read_ms, ms(read) / n);
    r.fog_ms = std::min(r.fog_ms, ms(fogging) / n);
    r.write_ms = std::min(r.write_ms, ms(write) / n);
  }
  r.points_per_frame = static_cast<double>(points) / static_cast<double>(files.size());
  r.frames_per_s = 1000.0 / r.total_ms;
  return r;
}

void PrintFogBench(const FogBenchResult& r, const FogBenchOptions& o, std::ostream& out) {
  out << fmt::format(
      "fog: {} simulated LIDAR_TOP sweeps of {:.0f} points, beta {} ({} intensities, random field), "
      "one core, fastest of {} passes\n",
      r.frames, r.points_per_frame, o.beta, lidar::FogIntensityName(o.intensity), o.passes);
  out << fmt::format("{:>10} {:>10} {:>10} {:>10} {:>10}\n", "frames/s", "read ms", "fog ms", "write ms", "total ms");
  out << fmt::format("{:>10.0f} {:>10.3f} {:>10.3f} {:>10.3f} {:>10.3f}\n", r.frames_per_s, r.read_ms, r.fog_ms,
                     r.write_ms, r.total_ms);
}

}  // namespace parmg::cli
