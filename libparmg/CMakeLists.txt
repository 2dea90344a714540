# SPDX-License-Identifier: BSD-3-Clause
# Modules and the dependency rule (docs/architecture.md): core <- model <- mapping <- io <- sim,
# pipeline <- lidar; study on core alone. The heavy libraries are private to the module that uses
# them, so nothing that includes a public header pays for them: PCL, MRPT, OctoMap, OpenCV,
# yaml-cpp and libdeflate to io; MRPT's system and OpenCV's core to pipeline (calibrate's
# simplex); PCL's common to lidar; OpenCV to study. Plugins see only parmg::model_api (headers of
# core types and the model ABI).

add_library(parmg_model_api INTERFACE)
add_library(parmg::model_api ALIAS parmg_model_api)
target_include_directories(parmg_model_api INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(parmg_model_api INTERFACE Eigen3::Eigen Threads::Threads)  # threads: the contract kit
target_compile_features(parmg_model_api INTERFACE cxx_std_17)

add_library(parmg_core
  src/core/accuracy.cpp
  src/core/cell_stats.cpp
  src/core/ego_view.cpp
  src/core/metrics.cpp
  src/core/polar_detect.cpp
  src/core/radar_filter.cpp
  src/core/scrolling_layers.cpp
  src/core/raster/polar_rasterizer.cpp
  src/core/raster/occupied_footprints.cpp
  src/core/raster/free_area.cpp
  src/core/raster/wedges.cpp
  src/core/raster/touched_cells.cpp
  src/core/kernels/dispatch.cpp
  src/core/kernels/scalar.cpp
)
add_library(parmg::core ALIAS parmg_core)
parmg_target_defaults(parmg_core)
target_link_libraries(parmg_core PUBLIC parmg_model_api)
# The kernels: scalar everywhere; AVX2 and AVX-512 twins on x86-64 unless PARMG_SIMD is OFF, each
# file compiled with its own ISA flags and chosen at run time (src/core/kernels/kernels.hpp). The
# twins must round alike: no fused multiply-adds where a target (AVX-512, aarch64) would allow them,
# on all of core (the method recomputes some of the kernels' per-cell tests).
if(PARMG_SIMD)
  target_sources(parmg_core PRIVATE src/core/kernels/avx2.cpp src/core/kernels/avx512.cpp)
  set_source_files_properties(src/core/kernels/avx2.cpp PROPERTIES COMPILE_OPTIONS -mavx2)
  set_source_files_properties(src/core/kernels/avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mavx512dq")
endif()
target_compile_options(parmg_core PRIVATE -ffp-contract=off)
target_compile_definitions(parmg_core PRIVATE PARMG_SIMD=$<BOOL:${PARMG_SIMD}>)

# The plugin SDK: the model and core headers, parmg::model_api and parmg::core (Eigen only).
set_target_properties(parmg_core PROPERTIES EXPORT_NAME core)
set_target_properties(parmg_model_api PROPERTIES EXPORT_NAME model_api)
target_include_directories(parmg_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
install(TARGETS parmg_model_api parmg_core EXPORT parmgTargets
        ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}"
        INCLUDES DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
install(DIRECTORY include/parmg/core include/parmg/model DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/parmg"
        PATTERN plugin_loader.hpp EXCLUDE)  # the loader is the host's, not part of the SDK

if(PARMG_SDK_ONLY)  # the model API, core and the plugins: no io, mapping or simulator dependencies
  return()
endif()

add_library(parmg_model
  src/model/plugin_loader.cpp
)
add_library(parmg::model ALIAS parmg_model)
parmg_target_defaults(parmg_model)
target_link_libraries(parmg_model PUBLIC parmg_core PRIVATE ${CMAKE_DL_LIBS})

add_library(parmg_mapping
  src/mapping/mapper.cpp
)
add_library(parmg::mapping ALIAS parmg_mapping)
parmg_target_defaults(parmg_mapping)
target_link_libraries(parmg_mapping PUBLIC parmg_core parmg_model)

add_library(parmg_io
  src/io/config_file.cpp
  src/io/csv_poses.cpp
  src/io/grey_png.cpp
  src/io/config_keys.cpp
  src/io/ground_truth.cpp
  src/io/lidar_reference.cpp
  src/io/map_exports.cpp
  src/io/derived_root.cpp
  src/io/lidar_bev.cpp
  src/io/lidar_pcd_bin.cpp
  src/io/map_writers.cpp
  src/io/navtech_polar.cpp
  src/io/nuscenes_dataset.cpp
  src/io/radar_pcd.cpp
  src/io/radar_pcd_header.cpp
  src/io/sequence_dir.cpp
)
add_library(parmg::io ALIAS parmg_io)
parmg_target_defaults(parmg_io)
target_link_libraries(parmg_io PUBLIC parmg_mapping PRIVATE fmt::fmt yaml-cpp nlohmann_json::nlohmann_json pcl_common pcl_io mrpt::poses mrpt::maps opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio octomap ${LIBDEFLATE_LIBRARY})
target_include_directories(parmg_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS} ${LIBDEFLATE_INCLUDE_DIR})
# The presets' folder of a build tree (ConfigPresetDir; an installed parmg finds its own).
target_compile_definitions(parmg_io PRIVATE PARMG_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
# OctoMap prints debug lines from its header templates unless told not to.
target_compile_definitions(parmg_io PRIVATE OCTOMAP_NODEBUGOUT)

# The scenario simulator (`parmg simulate`, the demo): writes nuScenes-layout datasets through io.
add_library(parmg_sim
  src/sim/lidar_sim.cpp
  src/sim/radar_sim.cpp
  src/sim/scene_truth.cpp
  src/sim/simulate.cpp
  src/sim/simulate_scene.cpp
  src/sim/street_scene.cpp
  src/sim/world.cpp
)
add_library(parmg::sim ALIAS parmg_sim)
parmg_target_defaults(parmg_sim)
target_link_libraries(parmg_sim PUBLIC parmg_io PRIVATE fmt::fmt nlohmann_json::nlohmann_json)

# Running one scene (`parmg map`, `parmg demo`, `parmg bench --quality`): on top of io and sim
# (sim only for the simulated radar's field of view, which the ground truth is ray-cast with).
add_library(parmg_pipeline
  src/pipeline/calibrate.cpp
  src/pipeline/fingerprint.cpp
  src/pipeline/scene_input.cpp
  src/pipeline/scene_run.cpp
  src/pipeline/scene_sources.cpp
  src/pipeline/parallel.cpp
  src/pipeline/summary_json.cpp
)
add_library(parmg::pipeline ALIAS parmg_pipeline)
parmg_target_defaults(parmg_pipeline)
target_link_libraries(parmg_pipeline PUBLIC parmg_io nlohmann_json::nlohmann_json PRIVATE parmg_sim fmt::fmt mrpt::system opencv_core)
target_include_directories(parmg_pipeline SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# The version a scene's fingerprint records (fingerprint.hpp).
target_compile_definitions(parmg_pipeline PRIVATE PARMG_VERSION="${PROJECT_VERSION}")

# The LiDAR half (`parmg fuse`, `parmg fog`, docs/lidar.md): radar maps fused into LiDAR sweeps, and
# synthetic fog. On top of pipeline (the scenes' radar cycles, the mapper's configuration); PCL for
# the clouds' transforms and concatenation, private.
add_library(parmg_lidar
  src/lidar/fog.cpp
  src/lidar/fog_root.cpp
  src/lidar/fuse_root.cpp
  src/lidar/fusion.cpp
)
add_library(parmg::lidar ALIAS parmg_lidar)
parmg_target_defaults(parmg_lidar)
target_link_libraries(parmg_lidar PUBLIC parmg_pipeline PRIVATE fmt::fmt pcl_common)
target_include_directories(parmg_lidar SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

# Image quality of maps for `parmg study` (docs/image-quality.md): SSIM and PIQE. OpenCV filters,
# private: the header has only core types.
add_library(parmg_study
  src/study/image_quality.cpp
)
add_library(parmg::study ALIAS parmg_study)
parmg_target_defaults(parmg_study)
target_link_libraries(parmg_study PUBLIC parmg_core PRIVATE opencv_core opencv_imgproc)
target_include_directories(parmg_study SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
