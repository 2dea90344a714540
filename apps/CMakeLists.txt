# SPDX-License-Identifier: BSD-3-Clause
# The commands: parse, call the library, print. They are a third of a cold build's compile time
# and none of the run time, so they are built at -O1 on one precompiled header of what they all
# include (CLI11, nlohmann/json, fmt, Eigen): 25 -> 13 s a file (docs/architecture.md, "Build
# time"). The bench's own loops (bench/) keep the release flags: they are timed.
set(PARMG_APP_COMMANDS
  main.cpp
  inspect_command.cpp
  bench_command.cpp
  calibrate_command.cpp
  demo_command.cpp
  fog_bench.cpp
  fog_command.cpp
  fuse_command.cpp
  map_batch.cpp
  map_command.cpp
  progress.cpp
  simulate_command.cpp
  study_command.cpp
  plugins_command.cpp
  lidar_bench.cpp
  pipeline_bench.cpp
  quality_bench.cpp
  report.cpp
)
add_executable(parmg ${PARMG_APP_COMMANDS} bench/peers.cpp bench/synthetic_load.cpp)
# -O1 on the target, so the precompiled header is built at it too (GCC keeps a header's
# optimisation level in it, and a -O1 file on an -O3 header compiles at -O3); the bench's two
# files get the release level back after it.
target_compile_options(parmg PRIVATE "$<$<NOT:$<CONFIG:Debug>>:-O1>")
target_precompile_headers(parmg PRIVATE
  <CLI/CLI.hpp> <nlohmann/json.hpp> <fmt/format.h> <Eigen/Geometry>
  <filesystem> <functional> <iostream> <map> <memory> <optional> <string> <vector>)
set_source_files_properties(bench/peers.cpp bench/synthetic_load.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON
                            COMPILE_OPTIONS "$<$<NOT:$<CONFIG:Debug>>:-O3>")
parmg_target_defaults(parmg)
target_link_libraries(parmg PRIVATE parmg::pipeline parmg::lidar parmg::study parmg::sim CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
                                    octomap mrpt::maps mrpt::obs mrpt::poses)
target_include_directories(parmg PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The bench loads the reference model as the application does.
add_dependencies(parmg parmg_plugin_radar_ism parmg_plugin_umrr_ism parmg_plugin_power_row)

target_compile_definitions(parmg PRIVATE PARMG_VERSION="${PROJECT_VERSION}")

# The engine half of `parmg bench` in a lean process: --as-needed drops the heavy libraries the
# io target could drag in, so the RSS it reports is the engine's.
add_executable(parmg_bench_engine bench/engine_main.cpp bench/synthetic_load.cpp)
parmg_target_defaults(parmg_bench_engine)
target_link_libraries(parmg_bench_engine PRIVATE parmg::io nlohmann_json::nlohmann_json)
target_include_directories(parmg_bench_engine PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bench)
target_link_options(parmg_bench_engine PRIVATE -Wl,--as-needed)
add_dependencies(parmg parmg_bench_engine)

install(TARGETS parmg parmg_bench_engine RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
