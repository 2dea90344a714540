// SPDX-License-Identifier: BSD-3-Clause
// parmg inspect: what a radar PCD holds, for a person or (with --json) for a tool.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "parmg/core/error.hpp"
#include "report.hpp"

namespace parmg::cli {

Action RegisterInspect(CLI::App& app) {
  struct Options {
    std::vector<std::string> files;
    bool json = false;
    bool no_quality_filters = false;
    RadarFilterConfig filter;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub =
      app.add_subcommand("inspect",
                         "Show a nuScenes radar PCD's header, point count, points kept by the quality filters and the "
                         "range gate, per-field min/max and the first point");
  sub->add_option("files", opt->files, "Radar .pcd files (ascii, binary or binary_compressed)")->required();
  sub->add_flag("--json", opt->json,
                "Print one JSON object per file (one per line) instead of text; schema in docs/inspect-json.md");
  sub->add_flag("--no-quality-filters", opt->no_quality_filters,
                "Disable the invalid_state / dyn_prop / ambig_state / pdh0 filters");
  sub->add_option("--invalid-states", opt->filter.invalid_states, "Kept invalid_state values")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--dyn-props", opt->filter.dyn_props, "Kept dyn_prop values")->delimiter(',')->capture_default_str();
  sub->add_option("--ambig-states", opt->filter.ambig_states, "Kept ambig_state values")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--max-pdh0", opt->filter.max_pdh0, "Keep pdh0 <= this false-alarm class")->capture_default_str();
  sub->add_option("--max-range", opt->filter.max_range_m, "Range gate in metres on hypot(x, y)")->capture_default_str();

  return [opt]() {
    opt->filter.quality_filters_enabled = !opt->no_quality_filters;
    RadarFilter filter = [&] {
      try {
        return RadarFilter(opt->filter);
      } catch (const std::invalid_argument& e) {
        throw InputError(e.what());
      }
    }();
    int failures = 0;
    for (const std::string& file : opt->files) {
      try {
        const RadarPcd pcd = ReadRadarPcd(file);
        const auto report = InspectJson(file, pcd, filter);
        if (opt->json) {
          std::cout << report.dump() << "\n";
        } else {
          std::cout << InspectText(report) << (opt->files.size() > 1 ? "\n" : "");
        }
      } catch (const InputError& e) {
        std::cerr << "parmg: error: " << e.what() << "\n";
        ++failures;
      }
    }
    return failures == 0 ? 0 : 1;
  };
}

}  // namespace parmg::cli
