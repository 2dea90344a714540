// SPDX-License-Identifier: BSD-3-Clause
// A model that loads and constructs fine but never returns from Evaluate (it sleeps forever):
// `parmg plugins --check` kills it after its timeout and names it.
#include <chrono>
#include <thread>

#include "parmg/model/sensor_model.hpp"

namespace {

class HangEvidence final : public parmg::SensorModel {
 public:
  explicit HangEvidence(const parmg::ModelParams& params) { params.CheckAllUsed(); }
  parmg::PolarGrid Grid() const override { return {-0.9F, 0.01F, 180, 0.1F, 500}; }
  void Evaluate(const parmg::RadarScan&, const std::vector<std::uint8_t>&, parmg::PolarEvidence&) const override {
    for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
  }
};

}  // namespace

PARMG_DEFINE_SENSOR_MODEL_PLUGIN("hang_evidence", "never returns from Evaluate (tests)", HangEvidence)
