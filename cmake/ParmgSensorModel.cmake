# SPDX-License-Identifier: BSD-3-Clause
# parmg_add_sensor_model(<name> SOURCES <file>... [OUTPUT_DIRECTORY <dir>] [INSTALL])
#
# Builds a loadable sensor-model plugin, libparmg_<name>.so, against the public model headers
# (target parmg::model_api) and nothing else. The library exports only the ABI entry point
# (PARMG_DEFINE_SENSOR_MODEL_PLUGIN); PARMG finds it by name on $PARMG_PLUGIN_PATH or in
# <prefix>/lib/parmg/plugins, or by path in the config. OUTPUT_DIRECTORY defaults to
# <build>/lib/parmg/plugins; INSTALL installs it into lib/parmg/plugins of the install prefix.
# Shared by PARMG's own build (plugins/) and the installed SDK (find_package(parmg)).
function(parmg_add_sensor_model name)
  cmake_parse_arguments(ARG "INSTALL" "OUTPUT_DIRECTORY" "SOURCES" ${ARGN})
  if(NOT ARG_OUTPUT_DIRECTORY)
    set(ARG_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib/parmg/plugins")
  endif()
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "parmg_add_sensor_model(${name}): SOURCES is required")
  endif()
  if(NOT name MATCHES "^[a-z][a-z0-9_]*$")
    message(FATAL_ERROR "parmg_add_sensor_model(${name}): the name must be lower_snake_case (it names libparmg_<name>.so)")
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
  if(ARG_INSTALL)
    install(TARGETS ${target} LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}/parmg/plugins")
  endif()
endfunction()
