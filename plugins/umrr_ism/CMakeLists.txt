# SPDX-License-Identifier: BSD-3-Clause
# A second radar's model, built as any vendor's model: one MODULE against the public headers.
parmg_add_sensor_model(umrr_ism SOURCES umrr_ism_model.cpp INSTALL)
