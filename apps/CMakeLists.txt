# SPDX-License-Identifier: BSD-3-Clause
add_executable(parmg
  main.cpp
  inspect_command.cpp
  demo_command.cpp
  report.cpp
)
parmg_target_defaults(parmg)
target_link_libraries(parmg PRIVATE parmg::io CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
# Until the simulator lands, the demo maps the real sweeps shipped with the tests.
target_compile_definitions(parmg PRIVATE
  PARMG_VERSION="${PROJECT_VERSION}"
  PARMG_DEMO_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/fixtures/nuscenes_radar")
