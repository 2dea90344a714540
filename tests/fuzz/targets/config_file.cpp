// SPDX-License-Identifier: BSD-3-Clause
// The YAML config reader and `--set` (libparmg/src/io/config_file.cpp, config_keys.cpp). A chain
// of three valid presets, main.yaml extends thesis.yaml extends nuscenes.yaml; the first byte
// chooses what the rest of the input is: one of the three files, or `--set` items (one a line)
// applied over the valid chain. What is read is then turned into summary.json's effective config.
#include <string>
#include <vector>

#include "fuzz_target.hpp"
#include "parmg/io/config_file.hpp"

namespace {

using parmg::fuzz::Skeleton;

const Skeleton& Presets() {
  static const Skeleton skeleton(parmg::fuzz::ScratchDir("config_file"),
                                 {
                                     {"main.yaml",
                                      "extends: thesis\n"
                                      "grid: {resolution_m: 0.5, edge_m: 60}\n"
                                      "split: {method: dyn_prop}\n"
                                      "sensors:\n"
                                      "  - {name: RADAR_FRONT, translation: [3.41, 0.0, 0.5], rotation: [1, 0, 0, 0]}\n"
                                      "  - name: RADAR_BACK_LEFT\n"
                                      "    translation: [-0.56, 0.63, 0.53]\n"
                                      "    yaw_deg: 174.0\n"
                                      "    sensor_model: {name: umrr_ism, params: {p_hit: 0.7, beams: [1, 2]}}\n"},
                                     {"thesis.yaml",
                                      "extends: nuscenes.yaml\n"
                                      "layers:\n"
                                      "  hit_priority_s: 0.0\n"
                                      "  shield_above_log_odds: 0.0\n"
                                      "sensor_model:\n"
                                      "  params:\n"
                                      "    p_hit: 0.7\n"
                                      "    spread_sigma_azimuth_deg: .inf\n"
                                      "    empty_area: penetrating\n"
                                      "    nested: {a: 1, b: [2, 3], c: text}\n"},
                                     {"nuscenes.yaml",
                                      "grid:\n"
                                      "  resolution_m: 0.25\n"
                                      "  edge_m: 100.0\n"
                                      "  memory_limit_mb: 512\n"
                                      "  window_margin_cells: 2\n"
                                      "  scroll_step_cells: 16\n"
                                      "layers:\n"
                                      "  log_odds_limit: 7.0\n"
                                      "  dynamic_tau_s: 0.1\n"
                                      "  dynamic_forget_below: 0.001\n"
                                      "  hit_priority_s: 0.1\n"
                                      "  shield_above_log_odds: 3.0\n"
                                      "  shield_max_drop_log_odds: 0.5\n"
                                      "  occlusion_above_log_odds: 1.0\n"
                                      "  occlusion_margin_m: 1.5\n"
                                      "split:\n"
                                      "  method: velocity\n"
                                      "  v_dynamic_mps: 1.0\n"
                                      "  moving_dyn_props: [0, 2, 6]\n"
                                      "filter:\n"
                                      "  quality_filters: true\n"
                                      "  invalid_states: [0]\n"
                                      "  dyn_props: [0, 1, 2, 3, 4, 5, 6]\n"
                                      "  ambig_states: [3]\n"
                                      "  max_pdh0: 7\n"
                                      "  max_range_m: 50.0\n"
                                      "vehicle:\n"
                                      "  reference_view: [1.3, 0.0, 1.56]\n"
                                      "sensor_model:\n"
                                      "  name: radar_ism\n"
                                      "  plugin: ''\n"
                                      "  params:\n"
                                      "    sigma_azimuth_near_at_deg: [0.0, 45.0, 60.0]\n"
                                      "    p_hit: 0.6\n"
                                      "    accuracy: datasheet\n"
                                      "    block_rcs_dbsm: .inf\n"
                                      "sensors:\n"
                                      "  - {name: RADAR_FRONT, translation: [3.41, 0.00, 0.50], yaw_deg: 0.0}\n"
                                      "  - {name: RADAR_FRONT_LEFT, translation: [2.42, 0.80, 0.78], yaw_deg: 88.0}\n"},
                                 });
  return skeleton;
}

// The `--set` items of a line each (at most 16).
std::vector<std::string> Lines(std::string_view text) {
  std::vector<std::string> out;
  while (!text.empty() && out.size() < 16) {
    const std::size_t eol = text.find('\n');
    out.emplace_back(text.substr(0, eol));
    if (eol == std::string_view::npos) break;
    text.remove_prefix(eol + 1);
  }
  return out;
}

}  // namespace

PARMG_FUZZ_TARGET(config_file) {
  const Skeleton& presets = Presets();
  const std::filesystem::path main = presets.root() / "main.yaml";
  input.ErrorsStartWith(presets.root().string());
  input.ErrorsStartWith("--set ");
  const std::uint8_t selector = input.TakeByte() % 4;
  parmg::ConfigFile config;
  if (selector < 3) {
    const auto replaced = presets.Replace(selector, input.Rest());
    config = parmg::LoadConfigFile(main);
  } else {
    config = parmg::LoadConfigFile(main, Lines(input.Rest()));
  }
  (void)parmg::EffectiveConfigJson(config).dump();
}
