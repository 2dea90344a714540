# SPDX-License-Identifier: BSD-3-Clause

set(PARMG_FIXTURES_DIR "${CMAKE_CURRENT_SOURCE_DIR}/fixtures")

# Plugins that misbehave, for the loader's tests; kept off the default search path.
set(PARMG_TEST_PLUGIN_DIR "${CMAKE_BINARY_DIR}/lib/parmg/test-plugins")
foreach(name bad_abi no_entry throwing nan_evidence segfault_evidence hang_evidence)
  parmg_add_sensor_model(${name} SOURCES plugins/${name}_plugin.cpp OUTPUT_DIRECTORY "${PARMG_TEST_PLUGIN_DIR}")
endforeach()
# One that crashes inside dlopen, in a folder of its own: listing the folder above must not crash.
set(PARMG_CRASH_ON_LOAD_PLUGIN_DIR "${CMAKE_BINARY_DIR}/lib/parmg/test-plugins-crash-on-load")
parmg_add_sensor_model(crash_on_load SOURCES plugins/crash_on_load_plugin.cpp
                       OUTPUT_DIRECTORY "${PARMG_CRASH_ON_LOAD_PLUGIN_DIR}")

# What the tests share: a scratch folder per test, reading files back (tests/support/*.hpp).
add_library(parmg_test_support STATIC support/files.cpp support/temp_dir.cpp)
parmg_target_defaults(parmg_test_support)
target_include_directories(parmg_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/support")
target_link_libraries(parmg_test_support PUBLIC GTest::gtest)

# Unit tests, one file per library module.
add_executable(parmg_unit_tests
  unit/config_file_test.cpp
  unit/config_keys_test.cpp
  unit/config_presets_test.cpp
  unit/config_docs_test.cpp
  unit/map_exports_test.cpp
  unit/map_writers_test.cpp
  unit/fog_test.cpp
  unit/lidar_bev_test.cpp
  unit/mapper_test.cpp
  unit/fusion_test.cpp
  unit/lidar_pcd_bin_test.cpp
  unit/nuscenes_dataset_test.cpp
  unit/plugin_loader_test.cpp
  unit/radar_ism_test.cpp
  unit/radar_pcd_test.cpp
  unit/radar_pcd_fields_test.cpp
  unit/sequence_dir_test.cpp
  unit/navtech_polar_test.cpp
  unit/grey_png_test.cpp
  unit/radar_sim_test.cpp
  unit/sim_dataset_test.cpp
  unit/contract_kit_test.cpp
  unit/umrr_ism_test.cpp
  unit/power_row_test.cpp
  unit/ground_truth_test.cpp
  unit/lidar_reference_test.cpp
  unit/scene_run_test.cpp
  unit/image_quality_test.cpp
  unit/progress_test.cpp
  unit/parallel_test.cpp
  "${PROJECT_SOURCE_DIR}/apps/progress.cpp"  # the app's status line, which nothing else links
)
parmg_target_defaults(parmg_unit_tests)
# Hand-computed expectations mix int and float freely; -Wconversion guards the library, not these.
target_compile_options(parmg_unit_tests PRIVATE -Wno-conversion)
target_link_libraries(parmg_unit_tests PRIVATE parmg_test_support parmg::io parmg::sim parmg::pipeline parmg::lidar parmg::study GTest::gtest_main fmt::fmt nlohmann_json::nlohmann_json pcl_common pcl_io opencv_core opencv_imgcodecs opencv_videoio octomap mrpt::maps ${LIBDEFLATE_LIBRARY})
target_include_directories(parmg_unit_tests SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${LIBDEFLATE_INCLUDE_DIR})
target_include_directories(parmg_unit_tests PRIVATE "${PROJECT_SOURCE_DIR}/libparmg/src/io")  # grey_png.hpp, private to io
target_include_directories(parmg_unit_tests PRIVATE "${PROJECT_SOURCE_DIR}/apps")  # progress.hpp
target_compile_definitions(parmg_unit_tests PRIVATE PARMG_FIXTURES_DIR="${PARMG_FIXTURES_DIR}"
                                                    PARMG_TEST_PLUGIN_DIR="${PARMG_TEST_PLUGIN_DIR}")
add_dependencies(parmg_unit_tests parmg_plugin_radar_ism parmg_plugin_umrr_ism parmg_plugin_power_row parmg_plugin_bad_abi parmg_plugin_no_entry
                 parmg_plugin_throwing)
gtest_discover_tests(parmg_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# SSIM and PIQE of images from files, for the cross-check against scikit-image and pypiqe.
add_executable(parmg_image_quality_tool unit/image_quality_tool.cpp)
parmg_target_defaults(parmg_image_quality_tool)
target_link_libraries(parmg_image_quality_tool PRIVATE parmg::study)
add_test(NAME image_quality_crosscheck
         COMMAND "${PROJECT_SOURCE_DIR}/tools/run-python-test" "${CMAKE_CURRENT_SOURCE_DIR}/python/test_image_quality.py"
                 "$<TARGET_FILE:parmg_image_quality_tool>")
set_tests_properties(image_quality_crosscheck PROPERTIES LABELS crosscheck)

# Every stored fuzz input replayed (tests/fuzz; the fuzz build makes libFuzzer targets of them instead).
if(NOT PARMG_FUZZ)
  add_subdirectory(fuzz)
endif()

# Integration tests: the parmg command line, run as a user would.
if(PARMG_BUILD_APPS)
  add_executable(parmg_cli_tests integration/cli_bench_test.cpp integration/cli_inspect_test.cpp integration/cli_map_test.cpp integration/cli_simulate_test.cpp integration/cli_plugins_test.cpp integration/cli_config_test.cpp
                                 integration/cli_determinism_test.cpp integration/cli_rerun_test.cpp integration/cli_shard_test.cpp integration/cli_fog_test.cpp integration/cli_fuse_test.cpp integration/cli_study_test.cpp integration/cli_spinning_test.cpp integration/cli_support.cpp)
  parmg_target_defaults(parmg_cli_tests)
  # parmg::core: which SIMD levels this build and CPU have (the determinism test runs each).
  target_link_libraries(parmg_cli_tests PRIVATE parmg_test_support parmg::core GTest::gtest_main nlohmann_json::nlohmann_json fmt::fmt)
  target_compile_definitions(parmg_cli_tests PRIVATE
    PARMG_FIXTURES_DIR="${PARMG_FIXTURES_DIR}"
    PARMG_EXE="$<TARGET_FILE:parmg>"
    PARMG_TEST_PLUGIN_DIR="${PARMG_TEST_PLUGIN_DIR}"
    PARMG_CRASH_ON_LOAD_PLUGIN_DIR="${PARMG_CRASH_ON_LOAD_PLUGIN_DIR}"
    PARMG_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
  add_dependencies(parmg_cli_tests parmg parmg_plugin_bad_abi parmg_plugin_no_entry parmg_plugin_throwing parmg_plugin_nan_evidence
                   parmg_plugin_segfault_evidence parmg_plugin_hang_evidence parmg_plugin_crash_on_load)
  gtest_discover_tests(parmg_cli_tests PROPERTIES LABELS integration DISCOVERY_TIMEOUT 60)

  # Cross-check against the official nuScenes devkit (PyPI, in the venv tools/setup.sh --test makes).
  add_test(NAME devkit_crosscheck
           COMMAND "${PROJECT_SOURCE_DIR}/tools/run-python-test" "${CMAKE_CURRENT_SOURCE_DIR}/python/test_devkit_crosscheck.py"
                   "$<TARGET_FILE:parmg>" "${PARMG_FIXTURES_DIR}")
  set_tests_properties(devkit_crosscheck PROPERTIES LABELS crosscheck)
  # The map outputs read by NumPy, Pillow, Open3D and octomap-python.
  add_test(NAME map_outputs_crosscheck
           COMMAND "${PROJECT_SOURCE_DIR}/tools/run-python-test" "${CMAKE_CURRENT_SOURCE_DIR}/python/test_map_outputs.py"
                   "$<TARGET_FILE:parmg>" "${PARMG_FIXTURES_DIR}")
  set_tests_properties(map_outputs_crosscheck PROPERTIES LABELS crosscheck)
  # The simulated dataset read by the official devkit.
  add_test(NAME sim_devkit_crosscheck
           COMMAND "${PROJECT_SOURCE_DIR}/tools/run-python-test" "${CMAKE_CURRENT_SOURCE_DIR}/python/test_sim_devkit.py"
                   "$<TARGET_FILE:parmg>")
  set_tests_properties(sim_devkit_crosscheck PROPERTIES LABELS crosscheck)
  # A fused dataroot read by the devkit; its radar points against the map's cells through the devkit's transforms.
  add_test(NAME fuse_devkit_crosscheck
           COMMAND "${PROJECT_SOURCE_DIR}/tools/run-python-test" "${CMAKE_CURRENT_SOURCE_DIR}/python/test_fuse_devkit.py"
                   "$<TARGET_FILE:parmg>")
  set_tests_properties(fuse_devkit_crosscheck PROPERTIES LABELS crosscheck)
  # The foggy dataroots of parmg fog read by the official devkit.
  add_test(NAME fog_devkit_crosscheck
           COMMAND "${PROJECT_SOURCE_DIR}/tools/run-python-test" "${CMAKE_CURRENT_SOURCE_DIR}/python/test_fog_devkit.py"
                   "$<TARGET_FILE:parmg>")
  set_tests_properties(fog_devkit_crosscheck PROPERTIES LABELS crosscheck)
  # The demo's animation, PNGs and ground truth read by PyAV (FFmpeg) and Pillow.
  add_test(NAME demo_outputs_crosscheck
           COMMAND "${PROJECT_SOURCE_DIR}/tools/run-python-test" "${CMAKE_CURRENT_SOURCE_DIR}/python/test_demo_outputs.py"
                   "$<TARGET_FILE:parmg>")
  set_tests_properties(demo_outputs_crosscheck PROPERTIES LABELS crosscheck)
endif()

# The plugin SDK end to end: install, build a vendor plugin out of tree, map with it.
if(PARMG_BUILD_APPS AND PARMG_BUILD_PLUGINS)
  add_test(NAME sdk_out_of_tree_plugin
           COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/sdk/run_sdk_test.sh" "${CMAKE_BINARY_DIR}" "${PROJECT_SOURCE_DIR}")
  set_tests_properties(sdk_out_of_tree_plugin PROPERTIES LABELS integration TIMEOUT 600)
endif()

# Formatting is part of the test run: a diff from clang-format fails it.
add_test(NAME clang_format COMMAND "${PROJECT_SOURCE_DIR}/tools/check-format")
set_tests_properties(clang_format PROPERTIES LABELS format)
