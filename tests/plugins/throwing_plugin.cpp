// SPDX-License-Identifier: BSD-3-Clause
// A model whose constructor rejects its params.
#include <stdexcept>

#include "parmg/model/sensor_model.hpp"

namespace {

class Throwing final : public parmg::SensorModel {
 public:
  explicit Throwing(const parmg::ModelParams& params) {
    if (params.Number("gain", -1.0) <= 0.0) params.Throw("gain", "must be positive");
  }
  parmg::PolarGrid Grid() const override { return {-0.5F, 0.01F, 100, 0.1F, 100}; }
  void Evaluate(const parmg::RadarScan&, const std::vector<std::uint8_t>&, parmg::PolarEvidence&) const override {}
};

}  // namespace

PARMG_DEFINE_SENSOR_MODEL_PLUGIN("throwing", "rejects gain <= 0", Throwing)
