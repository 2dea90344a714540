// SPDX-License-Identifier: BSD-3-Clause
// Tests that compare a vector kernel table with the scalar one, once per vector level: a level this
// build or CPU lacks is reported as skipped, not as passed.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "parmg/core/simd.hpp"

namespace parmg {

class AtVectorLevel : public ::testing::TestWithParam<SimdLevel> {
 protected:
  void SetUp() override {
    if (!CpuHas(GetParam())) GTEST_SKIP() << "this build or CPU has no " << SimdName(GetParam());
  }
  void TearDown() override { LimitSimd(SimdLevel::kAvx512); }
};

inline std::string LevelName(const ::testing::TestParamInfo<SimdLevel>& info) {
  return SimdName(info.param);
}

}  // namespace parmg

#define PARMG_AT_EACH_VECTOR_LEVEL(suite)                                                                            \
  INSTANTIATE_TEST_SUITE_P(Levels, suite, ::testing::Values(::parmg::SimdLevel::kAvx2, ::parmg::SimdLevel::kAvx512), \
                           ::parmg::LevelName)
