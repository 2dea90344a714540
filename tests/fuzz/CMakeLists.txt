# SPDX-License-Identifier: BSD-3-Clause
# Fuzz targets (tests/fuzz/README.md): every targets/<name>.cpp is one. With PARMG_FUZZ (the fuzz
# preset: clang, ASan + UBSan) each becomes the libFuzzer executable bin/fuzz_<name>, all of them
# built by the target `fuzzers`; otherwise they are compiled as plain functions into
# parmg_fuzz_replay, the test that replays every stored input (corpus/ and regressions/).
file(GLOB parmg_fuzz_targets CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/targets/*.cpp")

add_library(parmg_fuzz_harness STATIC harness/fuzz_target.cpp)
parmg_target_defaults(parmg_fuzz_harness)
target_include_directories(parmg_fuzz_harness PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/harness")
target_link_libraries(parmg_fuzz_harness PUBLIC parmg::io)

if(PARMG_FUZZ)
  add_custom_target(fuzzers)
  foreach(source IN LISTS parmg_fuzz_targets)
    get_filename_component(name "${source}" NAME_WE)
    add_executable(fuzz_${name} "${source}")
    parmg_target_defaults(fuzz_${name})
    target_compile_definitions(fuzz_${name} PRIVATE PARMG_FUZZ_LIBFUZZER)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz_${name} PRIVATE parmg_fuzz_harness)
    add_dependencies(fuzzers fuzz_${name})
  endforeach()
else()
  add_executable(parmg_fuzz_replay replay_test.cpp ${parmg_fuzz_targets})
  parmg_target_defaults(parmg_fuzz_replay)
  target_link_libraries(parmg_fuzz_replay PRIVATE parmg_fuzz_harness GTest::gtest)
  target_compile_definitions(parmg_fuzz_replay PRIVATE PARMG_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  gtest_discover_tests(parmg_fuzz_replay PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endif()
