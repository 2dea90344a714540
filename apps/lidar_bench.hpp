// SPDX-License-Identifier: BSD-3-Clause
// parmg bench --lidar (docs/bench-json.md, "LiDAR"): `parmg fuse` and `parmg fog` on a simulated
// scene, in this process on one core, files read and written as the commands do, by stage.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace parmg::cli {

struct LidarBenchOptions {
  double resolution_m = 0.15;  // the fusion's map (the thesis's)
  double duration_s = 20.0;
  std::uint64_t seed = 1;
  int runs = 3;                   // each measured this many times; the best run is reported
  std::string config;             // preset name or path (the default config when empty)
  std::vector<std::string> sets;  // config overrides
  bool json = false;
};

/// Runs the LiDAR bench and prints the table (or JSON); returns the exit code.
int RunLidarBench(const LidarBenchOptions& options);

}  // namespace parmg::cli
