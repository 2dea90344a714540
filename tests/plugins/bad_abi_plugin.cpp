// SPDX-License-Identifier: BSD-3-Clause
// A plugin built for another ABI version: the host must refuse it.
#include "parmg/model/sensor_model.hpp"

extern "C" __attribute__((visibility("default"))) const parmg::SensorModelPluginV1* parmg_sensor_model_plugin_v1(
    std::uint32_t /*host_abi_version*/) {
  static const parmg::SensorModelPluginV1 plugin{999, "bad_abi", "built against ABI 999", nullptr};
  return &plugin;
}
