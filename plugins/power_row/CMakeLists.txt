# SPDX-License-Identifier: BSD-3-Clause
# The power row as evidence (a spinning radar's pseudo-analog scan), built as any vendor's model.
parmg_add_sensor_model(power_row SOURCES power_row_model.cpp INSTALL)
