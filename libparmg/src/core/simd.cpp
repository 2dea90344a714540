// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/core/simd.hpp"

#include <atomic>

namespace parmg {
namespace {

std::atomic<bool>& SimdAllowed() {
  static std::atomic<bool> allowed{true};
  return allowed;
}

}  // namespace

void AllowSimd(bool allowed) {
  SimdAllowed().store(allowed, std::memory_order_relaxed);
}

bool UseAvx2() {
  static const bool has = __builtin_cpu_supports("avx2") != 0;
  return has && SimdAllowed().load(std::memory_order_relaxed);
}

}  // namespace parmg
