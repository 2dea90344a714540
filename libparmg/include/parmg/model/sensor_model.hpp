// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdint>
#include <vector>

#include "parmg/core/radar_scan.hpp"
#include "parmg/model/model_params.hpp"
#include "parmg/model/polar_evidence.hpp"

namespace parmg {

/// A radar's inverse sensor model: radar physics, not the map. It turns one scan into evidence
/// on its own azimuth-range raster; the core owns frames, cells, clamping, layers and scrolling.
/// Implementations must be stateless between scans (Evaluate is const) and deterministic.
class SensorModel {
 public:
  virtual ~SensorModel() = default;

  /// The raster every Evaluate fills; fixed for the life of the model (the host precomputes
  /// per-sensor tables from it). Its azimuth range is the field of view and lies in (-90°, 90°).
  [[nodiscard]] virtual PolarGrid Grid() const = 0;

  /// Fills 'out' (already Reset to Grid()) with the evidence of 'scan'. 'scan.detections' are the
  /// filtered detections in the sensor frame; 'dynamic[i]' says whether detection i moves.
  virtual void Evaluate(const RadarScan& scan, const std::vector<std::uint8_t>& dynamic, PolarEvidence& out) const = 0;
};

/// Version of the sensor-model plugin ABI: the layout of every type in this header and those it
/// includes. A plugin built against another version is refused with a clear error.
inline constexpr std::uint32_t kSensorModelAbiVersion = 1;

/// What a plugin library hands the host.
struct SensorModelPluginV1 {
  std::uint32_t abi_version;  ///< kSensorModelAbiVersion of the headers the plugin was built with.
  const char* name;           ///< Model name used in config (`sensor_model: {name: ...}`).
  const char* description;    ///< One line for `parmg plugins`.
  /// Creates a model from its params; throws std::exception (naming the key) on bad params.
  /// The host owns the result and deletes it through the virtual destructor.
  SensorModel* (*create)(const ModelParams& params);
};

}  // namespace parmg

/// The one entry point of a plugin library. The host passes its ABI version; the plugin returns
/// its descriptor (whose abi_version the host checks) or nullptr if it cannot serve that host.
extern "C" {
using ParmgSensorModelPluginFn = const parmg::SensorModelPluginV1* (*)(std::uint32_t host_abi_version);
}
#define PARMG_SENSOR_MODEL_ENTRY_SYMBOL "parmg_sensor_model_plugin_v1"

/// Defines the entry point of a plugin whose model class is CLASS, constructible from ModelParams.
#define PARMG_DEFINE_SENSOR_MODEL_PLUGIN(NAME, DESCRIPTION, CLASS)                                                  \
  extern "C" __attribute__((visibility("default"))) const parmg::SensorModelPluginV1* parmg_sensor_model_plugin_v1( \
      std::uint32_t /*host_abi_version*/) {                                                                         \
    static const parmg::SensorModelPluginV1 plugin{                                                                 \
        parmg::kSensorModelAbiVersion, NAME, DESCRIPTION,                                                           \
        [](const parmg::ModelParams& params) -> parmg::SensorModel* { return new CLASS(params); }};                 \
    return &plugin;                                                                                                 \
  }
