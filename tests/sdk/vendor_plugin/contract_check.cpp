// SPDX-License-Identifier: BSD-3-Clause
// The vendor runs the SDK's contract test kit on their model: exit 0 if it passes.
#include <iostream>

#include "parmg/model/contract_kit.hpp"
#include "vendor_box_model.hpp"

int main() {
  parmg::ModelParams params("params");
  const vendor::BoxModel model(params);
  const parmg::contract::Report report = parmg::contract::CheckSensorModel(model);
  std::cout << "vendor_box: " << report.Text() << "\n";
  return report.passed ? 0 : 1;
}
