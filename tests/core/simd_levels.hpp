// SPDX-License-Identifier: BSD-3-Clause
// Tests that compare a vector kernel table with the scalar one, once per vector level: a level this
// build or CPU lacks is reported as skipped, not as passed, unless $PARMG_REQUIRE_SIMD names it (or
// a wider one): then it fails. CI sets it to the widest level its CPU has (.ci/run), so a machine
// that should run the AVX-512 kernels cannot go green without running them.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <string>

#include "parmg/core/simd.hpp"

namespace parmg {

/// Whether $PARMG_REQUIRE_SIMD asks for 'level' (scalar < avx2 < avx512); a value that names no
/// level fails the calling test.
inline bool SimdLevelRequired(SimdLevel level) {
  const char* value = std::getenv("PARMG_REQUIRE_SIMD");
  if (value == nullptr || *value == '\0') return false;
  for (const SimdLevel l : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
    if (std::strcmp(value, SimdName(l)) == 0) return level <= l;
  }
  ADD_FAILURE() << "PARMG_REQUIRE_SIMD=" << value << ": expected scalar, avx2 or avx512";
  return true;
}

/// For a loop over levels that leaves out the ones the CPU lacks: a failure when that level is
/// required (SimdLevelRequired).
inline void ExpectLevelNotRequired(SimdLevel level) {
  if (SimdLevelRequired(level))
    ADD_FAILURE() << "PARMG_REQUIRE_SIMD asks for " << SimdName(level) << ", which this build or CPU has not";
}

class AtVectorLevel : public ::testing::TestWithParam<SimdLevel> {
 protected:
  void SetUp() override {
    if (CpuHas(GetParam())) return;
    if (SimdLevelRequired(GetParam()))
      FAIL() << "PARMG_REQUIRE_SIMD asks for " << SimdName(GetParam()) << ", which this build or CPU has not";
    GTEST_SKIP() << "this build or CPU has no " << SimdName(GetParam());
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
