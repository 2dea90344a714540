// SPDX-License-Identifier: BSD-3-Clause
// The fog's speed (docs/fog.md, "Speed"): `parmg fog`'s per-file work on simulated LIDAR_TOP
// sweeps, on one core: read the .pcd.bin, fog it, write it atomically, each stage timed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <ostream>

#include "parmg/lidar/fog.hpp"

namespace parmg::cli {

struct FogBenchOptions {
  double duration_s = 10.0;  ///< simulated scene (20 LiDAR sweeps a second, ~31 k points each)
  std::uint64_t seed = 1;    ///< of the simulator and of the fog
  double beta = 0.05;
  lidar::FogIntensity intensity = lidar::FogIntensity::kRaw;
  int passes = 3;  ///< over all sweeps; each stage's figure is the fastest pass's
};

/// Per frame, in ms, from the fastest pass (the load is the same every pass).
struct FogBenchResult {
  std::size_t frames = 0;  ///< sweeps per pass
  double points_per_frame = 0.0;
  double read_ms = 0.0;   ///< ReadLidarPcdBin (warm page cache)
  double fog_ms = 0.0;    ///< Fogger::Apply
  double write_ms = 0.0;  ///< WriteLidarPcdBin (temporary file, rename)
  double total_ms = 0.0;  ///< the pass's wall time per frame
  double frames_per_s = 0.0;
};

/// Simulates a scene into a temporary folder, then fogs its LIDAR_TOP sweeps 'passes' times on this
/// thread. InputError for bad options.
FogBenchResult RunFogBench(const FogBenchOptions& options);

/// The result as `parmg bench --fog` prints it: frames/s and the stages in ms a frame.
void PrintFogBench(const FogBenchResult& result, const FogBenchOptions& options, std::ostream& out);

}  // namespace parmg::cli
