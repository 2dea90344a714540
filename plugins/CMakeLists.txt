# SPDX-License-Identifier: BSD-3-Clause
# Sensor-model plugins, each built exactly as an outside vendor would build one (see README.md).
add_subdirectory(radar_ism)
add_subdirectory(umrr_ism)
add_subdirectory(power_row)
