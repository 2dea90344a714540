# SPDX-License-Identifier: BSD-3-Clause
# GoogleTest: Debian's package, or (PARMG_GTEST_FROM_SOURCE, for a cross build) built from the
# sources the same package installs in /usr/src/googletest.
if(PARMG_GTEST_FROM_SOURCE)
  if(NOT EXISTS /usr/src/googletest/CMakeLists.txt)
    message(FATAL_ERROR "PARMG_GTEST_FROM_SOURCE: /usr/src/googletest is missing (Debian's googletest package; tools/setup.sh installs it)")
  endif()
  set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
  set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
  add_subdirectory(/usr/src/googletest "${CMAKE_BINARY_DIR}/googletest" EXCLUDE_FROM_ALL)
  if(NOT TARGET GTest::gtest_main)  # googletest 1.12 defines it itself
    add_library(GTest::gtest_main ALIAS gtest_main)
  endif()
else()
  find_package(GTest 1.11 REQUIRED)
endif()
include(GoogleTest)
