// SPDX-License-Identifier: BSD-3-Clause
// parmg bench --quality (docs/bench-json.md, "Map quality").
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace parmg::cli {

struct QualityOptions {
  std::string seeds = "101-108";
  double duration_s = 20.0;
  double resolution_m = 0.25;
  std::vector<std::string> configs;  // names of presets or paths; empty: thesis, line_of_sight, nuscenes
  std::vector<std::string> sets;     // --set overrides applied to every configuration
  int jobs = 2;
  bool json = false;
  std::string reference = "truth";  // truth: the ground truth; lidar: the scenes' LIDAR_TOP; radar: dense scans
  /// A real input instead of simulated seeds (a nuScenes dataroot, a sequence directory or a
  /// spinning radar's folder), its scenes (empty: all) and nuScenes version.
  std::string dataroot;
  std::vector<std::string> scenes;
  std::string version = "v1.0-mini";
};

/// "101-108", "5", "1,4,7-9" to the seeds; InputError naming the text for anything else or a
/// range that runs backwards.
std::vector<std::uint64_t> ParseSeeds(const std::string& text);

/// Runs the comparison and prints the table (or JSON); returns the exit code.
int RunQualityBench(const QualityOptions& options);

}  // namespace parmg::cli
