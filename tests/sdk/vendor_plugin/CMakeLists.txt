# SPDX-License-Identifier: BSD-3-Clause
# A radar vendor's project, outside the PARMG tree: the minimal example of docs/plugin-sdk.md.
cmake_minimum_required(VERSION 3.22)
project(vendor_box LANGUAGES CXX)

find_package(parmg 0.1 REQUIRED)

# The model: libparmg_vendor_box.so, loadable by path or by name.
parmg_add_sensor_model(vendor_box SOURCES vendor_box_model.cpp OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/plugins")

# The SDK's contract test kit run on it.
add_executable(vendor_box_contract contract_check.cpp vendor_box_model.cpp)
target_link_libraries(vendor_box_contract PRIVATE parmg::model_api)
target_compile_definitions(vendor_box_contract PRIVATE VENDOR_BOX_NO_ENTRY_POINT)
