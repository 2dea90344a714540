# SPDX-License-Identifier: BSD-3-Clause
# Core's unit tests: parmg::core alone (Eigen and GoogleTest), so they build and run wherever core
# does, the scalar and the cross-compiled aarch64 builds included.
add_executable(parmg_core_tests
  accuracy_test.cpp
  cell_stats_test.cpp
  ego_view_test.cpp
  metrics_test.cpp
  polar_detect_test.cpp
  radar_filter_test.cpp
  rasterizer_test.cpp
  raster_rules_test.cpp
  simd_levels_test.cpp
)
parmg_target_defaults(parmg_core_tests)
# The tests recompute the rules (parmg/core/rules.hpp) to check the kernels bit for bit: in core's own
# arithmetic, without fused multiply-adds (aarch64's GCC fuses by default; O + d·F differed in a last bit).
target_compile_options(parmg_core_tests PRIVATE -Wno-conversion -ffp-contract=off)
# The rasteriser's private pieces (the touched-cell table) are tested from their own headers.
target_include_directories(parmg_core_tests PRIVATE "${PROJECT_SOURCE_DIR}/libparmg/src/core")
target_link_libraries(parmg_core_tests PRIVATE parmg::core GTest::gtest_main)
# Under a cross build, CMAKE_CROSSCOMPILING_EMULATOR (qemu-aarch64) runs discovery and the tests.
gtest_discover_tests(parmg_core_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 120)

# The vector kernel files share nothing with the baseline code and run nothing before main (not
# checked under the sanitizers, whose instrumentation adds a constructor to every object).
if(PARMG_SIMD AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  add_test(NAME kernel_isa_isolation
           COMMAND "${PROJECT_SOURCE_DIR}/tools/check-kernel-isolation" $<TARGET_OBJECTS:parmg_core>
           COMMAND_EXPAND_LISTS)
  set_tests_properties(kernel_isa_isolation PROPERTIES LABELS unit)
endif()
