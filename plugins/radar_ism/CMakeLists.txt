# SPDX-License-Identifier: BSD-3-Clause
# The reference radar ISM, built as any vendor's model: one MODULE against the public headers.
parmg_add_sensor_model(radar_ism SOURCES radar_ism_model.cpp logit_kernel.cpp INSTALL)
# The occupied patches' log-odds in one vectorised pass: GCC calls glibc's libmvec logf only
# under -ffast-math, so that one small file gets it (its inputs are finite probabilities). libmvec
# is x86-64's (Debian 12's glibc has none for aarch64): elsewhere the loop is plain scalar logf.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set_source_files_properties(logit_kernel.cpp PROPERTIES COMPILE_OPTIONS "-ffast-math;-fopenmp-simd")
  target_link_libraries(parmg_plugin_radar_ism PRIVATE mvec)
else()
  set_source_files_properties(logit_kernel.cpp PROPERTIES COMPILE_OPTIONS -fopenmp-simd)
endif()
