# SPDX-License-Identifier: BSD-3-Clause
cmake_minimum_required(VERSION 3.22)
project(parmg VERSION 0.1.0 LANGUAGES C CXX DESCRIPTION "Pseudo-Analog Azimuth-Range radar Maps Generator")

option(PARMG_BUILD_APPS "Build the parmg command line" ON)
option(PARMG_BUILD_PLUGINS "Build the sensor-model plugins in plugins/" ON)
option(PARMG_BUILD_TESTS "Build the tests" ON)
option(PARMG_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" ON)
# The AVX2/AVX-512 kernels (x86-64 only; chosen at run time). OFF: the scalar kernels alone, no
# intrinsics anywhere, for any CPU (docs/architecture.md).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(parmg_x86_64 ON)
else()
  set(parmg_x86_64 OFF)
endif()
option(PARMG_SIMD "Build the AVX2 and AVX-512 kernels beside the scalar ones (x86-64)" ${parmg_x86_64})
if(PARMG_SIMD AND NOT parmg_x86_64)
  message(FATAL_ERROR "PARMG_SIMD needs an x86-64 target (this is ${CMAKE_SYSTEM_PROCESSOR}); use -DPARMG_SIMD=OFF")
endif()
# Only the plugin SDK (model API, core), the plugins and core's tests: what a vendor's target
# (an in-vehicle ARM computer, say) needs, without PCL, OpenCV, MRPT or OctoMap.
option(PARMG_SDK_ONLY "Build only the plugin SDK, the plugins and core's tests" OFF)
# GoogleTest from Debian's sources (/usr/src/googletest), for a cross build without target packages.
option(PARMG_GTEST_FROM_SOURCE "Build GoogleTest from /usr/src/googletest" OFF)
# The libFuzzer targets of tests/fuzz (clang; the `fuzz` preset builds them and nothing else).
option(PARMG_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
if(PARMG_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "PARMG_FUZZ needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}; use the fuzz preset")
endif()
if(PARMG_FUZZ AND PARMG_SDK_ONLY)
  message(FATAL_ERROR "PARMG_FUZZ fuzzes the readers of parmg_io, which PARMG_SDK_ONLY leaves out")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(ParmgDefaults)

# Everything that runs lands in build/bin, so the README can name one path.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(PARMG_CCACHE ccache)
if(PARMG_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  # ccache caches a precompiled header's users only with these sloppinesses (apps/CMakeLists.txt).
  set(CMAKE_CXX_COMPILER_LAUNCHER env CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
                                  "${PARMG_CCACHE}")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
if(PARMG_SDK_ONLY)
  set(PARMG_BUILD_APPS OFF)
else()
  # PCL's CMake config pulls in VTK, whose config needs MPI's C bindings: find them first.
  find_package(MPI REQUIRED COMPONENTS C)
  find_package(PCL 1.12 REQUIRED COMPONENTS common io)
  find_package(nlohmann_json 3.10 REQUIRED)
  find_package(fmt 9 REQUIRED)
  find_package(yaml-cpp 0.7 REQUIRED)
  find_package(mrpt-poses REQUIRED)  # pose interpolation for sequence directories
  find_package(mrpt-maps REQUIRED)   # the final map as MRPT's occupancy grid (io), the bench's peer
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
  find_package(octomap 1.9 REQUIRED)
  # libdeflate inflates spinning-radar PNGs 1.7x faster than zlib (docs/architecture.md); no CMake config ships.
  find_library(LIBDEFLATE_LIBRARY deflate REQUIRED)
  find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h REQUIRED)
endif()

add_subdirectory(libparmg)  # stops after the SDK targets when PARMG_SDK_ONLY
if(PARMG_BUILD_PLUGINS)
  add_subdirectory(plugins)
endif()
if(PARMG_BUILD_APPS)
  find_package(CLI11 2 REQUIRED)
  find_package(mrpt-obs REQUIRED)
  add_subdirectory(apps)
endif()

# The install tree: bin/parmg, the plugins in lib/parmg/plugins, the presets in share/parmg/config,
# and the plugin SDK (headers, parmg::model_api, parmg::core, the CMake package), also for an
# SDK-only build (a vendor's aarch64 target finds it with find_package(parmg)).
include(CMakePackageConfigHelpers)
set(PARMG_INSTALL_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/parmg")
set(PARMG_INSTALL_PLUGIN_DIR "${CMAKE_INSTALL_LIBDIR}/parmg/plugins")
set(PARMG_INSTALL_BIN_DIR "${CMAKE_INSTALL_BINDIR}")
install(DIRECTORY config/ DESTINATION "${CMAKE_INSTALL_DATADIR}/parmg/config")
install(DIRECTORY DESTINATION "${PARMG_INSTALL_PLUGIN_DIR}")
install(EXPORT parmgTargets NAMESPACE parmg:: DESTINATION "${PARMG_INSTALL_CMAKE_DIR}")
configure_package_config_file(cmake/parmgConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/parmgConfig.cmake"
  INSTALL_DESTINATION "${PARMG_INSTALL_CMAKE_DIR}"
  PATH_VARS PARMG_INSTALL_PLUGIN_DIR PARMG_INSTALL_BIN_DIR)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/parmgConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/parmgConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/parmgConfigVersion.cmake"
              cmake/ParmgSensorModel.cmake
        DESTINATION "${PARMG_INSTALL_CMAKE_DIR}")

if(PARMG_FUZZ)
  add_subdirectory(tests/fuzz "${CMAKE_BINARY_DIR}/tests/fuzz")
endif()
if(PARMG_BUILD_TESTS)
  enable_testing()
  include(ParmgGTest)
  add_subdirectory(tests/core)
  if(NOT PARMG_SDK_ONLY)
    add_subdirectory(tests)
  endif()
endif()
