// SPDX-License-Identifier: BSD-3-Clause
// A model that loads and constructs fine but crashes (SIGSEGV, a write through a null pointer) as
// soon as its evidence is asked for: `parmg plugins` lists it, `parmg plugins --check` names it.
#include "parmg/model/sensor_model.hpp"

namespace {

int* volatile nowhere = nullptr;  // volatile: the compiler cannot turn the write into a trap

class SegfaultEvidence final : public parmg::SensorModel {
 public:
  explicit SegfaultEvidence(const parmg::ModelParams& params) { params.CheckAllUsed(); }
  parmg::PolarGrid Grid() const override { return {-0.9F, 0.01F, 180, 0.1F, 500}; }
  void Evaluate(const parmg::RadarScan&, const std::vector<std::uint8_t>&, parmg::PolarEvidence&) const override {
    *nowhere = 1;
  }
};

}  // namespace

PARMG_DEFINE_SENSOR_MODEL_PLUGIN("segfault_evidence", "crashes (SIGSEGV) in Evaluate (tests)", SegfaultEvidence)
