// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/core/simd.hpp"

#include <atomic>

namespace parmg {
namespace {

std::atomic<SimdLevel>& Limit() {
  static std::atomic<SimdLevel> limit{SimdLevel::kAvx512};
  return limit;
}

}  // namespace

void LimitSimd(SimdLevel level) {
  Limit().store(level, std::memory_order_relaxed);
}

bool UseAvx2() {
  static const bool has = __builtin_cpu_supports("avx2") != 0;
  return has && Limit().load(std::memory_order_relaxed) >= SimdLevel::kAvx2;
}

bool UseAvx512() {
  static const bool has = __builtin_cpu_supports("avx512f") != 0 && __builtin_cpu_supports("avx512dq") != 0;
  return has && Limit().load(std::memory_order_relaxed) >= SimdLevel::kAvx512;
}

}  // namespace parmg
