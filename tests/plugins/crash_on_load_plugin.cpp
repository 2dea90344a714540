// SPDX-License-Identifier: BSD-3-Clause
// A library whose static initialiser crashes (SIGSEGV) inside dlopen, before the host sees its
// entry point. Built apart from the other test plugins (PARMG_CRASH_ON_LOAD_PLUGIN_DIR): plain
// `parmg plugins` loads every library into its own process and goes down with it;
// `parmg plugins --check` loads each library in a child process and names this one.
#include "parmg/model/sensor_model.hpp"

namespace {

volatile int* volatile nowhere = nullptr;  // volatile: neither the read nor the pointer can be dropped

const int kCrash = [] { return *nowhere; }();

class Never final : public parmg::SensorModel {
 public:
  explicit Never(const parmg::ModelParams&) { static_cast<void>(kCrash); }
  parmg::PolarGrid Grid() const override { return {-0.5F, 0.01F, 100, 0.1F, 100}; }
  void Evaluate(const parmg::RadarScan&, const std::vector<std::uint8_t>&, parmg::PolarEvidence&) const override {}
};

}  // namespace

PARMG_DEFINE_SENSOR_MODEL_PLUGIN("crash_on_load", "crashes while it is loaded (tests)", Never)
