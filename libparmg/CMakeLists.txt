# SPDX-License-Identifier: BSD-3-Clause
# Modules and the dependency rule (docs/architecture.md): core <- io. Heavy libraries (PCL and
# friends) are private to io, so nothing that includes a public header pays for them.

add_library(parmg_core
  src/core/radar_filter.cpp
)
add_library(parmg::core ALIAS parmg_core)
parmg_target_defaults(parmg_core)
target_include_directories(parmg_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(parmg_core PUBLIC Eigen3::Eigen)

add_library(parmg_io
  src/io/radar_pcd.cpp
)
add_library(parmg::io ALIAS parmg_io)
parmg_target_defaults(parmg_io)
target_link_libraries(parmg_io PUBLIC parmg_core PRIVATE fmt::fmt pcl_common pcl_io)
target_include_directories(parmg_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
