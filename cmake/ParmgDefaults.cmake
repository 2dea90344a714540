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

# parmg_add_sensor_model(): the same helper the installed SDK gives vendors.
include("${CMAKE_CURRENT_LIST_DIR}/ParmgSensorModel.cmake")
