# SPDX-License-Identifier: BSD-3-Clause
# The reference radar ISM, built as any vendor's model: one MODULE against the public headers.
parmg_add_sensor_model(radar_ism SOURCES radar_ism_model.cpp INSTALL)
# Eigen (header-only): the occupied patches' logarithms in one vectorised pass.
target_link_libraries(parmg_plugin_radar_ism PRIVATE Eigen3::Eigen)
