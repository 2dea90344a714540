// SPDX-License-Identifier: BSD-3-Clause
// parmg bench --pipeline (docs/bench-json.md, "End to end"): `parmg map` on a simulated scene, where
// its time goes, and OctoMap and MRPT fed the same sweeps from the same files.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace parmg::cli {

struct PipelineOptions {
  double resolution_m = 0.125;
  double duration_s = 20.0;
  int scenes = 1;  // simulated scenes, mapped by one parmg map run
  int jobs = 1;    // its --jobs
  std::uint64_t seed = 1;
  std::string config;             // preset name or path (the default config when empty)
  std::vector<std::string> sets;  // passed on to parmg map
  bool json = false;
  bool no_peers = false;
};

/// Runs the end-to-end bench and prints the table (or JSON); returns the exit code.
int RunPipelineBench(const PipelineOptions& options);

}  // namespace parmg::cli
