// SPDX-License-Identifier: BSD-3-Clause
// $PARMG_REQUIRE_SIMD turns a vector level the CPU lacks from a skip into a failure
// (simd_levels.hpp); CI sets it to the widest level its CPU has.
#include <cstdlib>

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "simd_levels.hpp"

namespace parmg {
namespace {

struct RequireSimd {  // sets $PARMG_REQUIRE_SIMD for a scope, then puts the old value back
  explicit RequireSimd(const char* value) {
    const char* old = std::getenv("PARMG_REQUIRE_SIMD");
    had_ = old != nullptr;
    if (had_) old_ = old;
    ::setenv("PARMG_REQUIRE_SIMD", value, 1);
  }
  ~RequireSimd() {
    had_ ? (void)::setenv("PARMG_REQUIRE_SIMD", old_.c_str(), 1) : (void)::unsetenv("PARMG_REQUIRE_SIMD");
  }
  bool had_ = false;
  std::string old_;
};

TEST(SimdLevels, ARequiredLevelIsThatLevelAndEveryNarrowerOne) {
  {
    const RequireSimd avx512("avx512");
    EXPECT_TRUE(SimdLevelRequired(SimdLevel::kAvx512));
    EXPECT_TRUE(SimdLevelRequired(SimdLevel::kAvx2));
    EXPECT_NONFATAL_FAILURE(ExpectLevelNotRequired(SimdLevel::kAvx512), "PARMG_REQUIRE_SIMD asks for avx512");
  }
  {
    const RequireSimd avx2("avx2");
    EXPECT_TRUE(SimdLevelRequired(SimdLevel::kAvx2));
    EXPECT_FALSE(SimdLevelRequired(SimdLevel::kAvx512));
    ExpectLevelNotRequired(SimdLevel::kAvx512);  // no failure: AVX-512 may be missing
  }
  {
    const RequireSimd none("");
    EXPECT_FALSE(SimdLevelRequired(SimdLevel::kAvx2));
  }
  {
    const RequireSimd typo("avx-512");
    EXPECT_NONFATAL_FAILURE((void)SimdLevelRequired(SimdLevel::kAvx2),
                            "PARMG_REQUIRE_SIMD=avx-512: expected scalar, avx2 or avx512");
  }
}

}  // namespace
}  // namespace parmg
