# SPDX-License-Identifier: BSD-3-Clause
# One place for the compile options every PARMG target shares.
function(parmg_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Wnon-virtual-dtor)
  if(PARMG_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# Builds a loadable sensor-model plugin libparmg_<name>.so into <build>/lib/parmg/plugins, where
# the parmg executable looks for models by name. Usage:
#   parmg_add_sensor_model(<name> SOURCES <file>... [OUTPUT_DIRECTORY <dir>])
function(parmg_add_sensor_model name)
  cmake_parse_arguments(ARG "" "OUTPUT_DIRECTORY" "SOURCES" ${ARGN})
  if(NOT ARG_OUTPUT_DIRECTORY)
    set(ARG_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib/parmg/plugins")
  endif()
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "parmg_add_sensor_model(${name}): SOURCES is required")
  endif()
  set(target parmg_plugin_${name})
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE parmg::model_api)
  set_target_properties(${target} PROPERTIES
    PREFIX "lib" OUTPUT_NAME "parmg_${name}"
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY "${ARG_OUTPUT_DIRECTORY}")
  if(COMMAND parmg_target_defaults)
    parmg_target_defaults(${target})
  endif()
endfunction()
