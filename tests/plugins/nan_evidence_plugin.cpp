// SPDX-License-Identifier: BSD-3-Clause
// A model that loads and constructs fine but returns non-finite evidence for any detection.
#include <limits>

#include "parmg/model/sensor_model.hpp"

namespace {

class NanEvidence final : public parmg::SensorModel {
 public:
  explicit NanEvidence(const parmg::ModelParams& params) { params.CheckAllUsed(); }
  parmg::PolarGrid Grid() const override { return {-0.9F, 0.01F, 180, 0.1F, 500}; }
  void Evaluate(const parmg::RadarScan& scan, const std::vector<std::uint8_t>&,
                parmg::PolarEvidence& out) const override {
    if (!scan.detections.empty()) out.free_los_log_odds[7] = std::numeric_limits<float>::quiet_NaN();
  }
};

}  // namespace

PARMG_DEFINE_SENSOR_MODEL_PLUGIN("nan_evidence", "returns NaN free evidence (tests)", NanEvidence)
