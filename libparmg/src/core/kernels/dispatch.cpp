// SPDX-License-Identifier: BSD-3-Clause
// Which kernel table runs: the widest the CPU has, capped by LimitSimd. Chosen per call (an atomic
// load and two cached CPU flags), so tests and benchmarks can switch levels at run time.
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <string>

#include "kernels.hpp"
#include "parmg/core/simd.hpp"

namespace parmg {
namespace {

// The cap starts at $PARMG_SIMD_LEVEL (scalar, avx2 or avx512; anything else: no cap, which
// SimdEnvironmentError reports for the application to refuse), so a user can compare the kernels'
// levels on their own data without a rebuild.
SimdLevel LevelFromEnvironment() {
  const char* value = std::getenv("PARMG_SIMD_LEVEL");
  if (value == nullptr) return SimdLevel::kAvx512;
  for (const SimdLevel level : {SimdLevel::kScalar, SimdLevel::kAvx2}) {
    if (std::strcmp(value, SimdName(level)) == 0) return level;
  }
  return SimdLevel::kAvx512;
}

std::atomic<SimdLevel>& Limit() {
  static std::atomic<SimdLevel> limit{LevelFromEnvironment()};
  return limit;
}

}  // namespace

void LimitSimd(SimdLevel level) {
  Limit().store(level, std::memory_order_relaxed);
}

bool CpuHas(SimdLevel level) {
#if PARMG_SIMD
  static const bool avx2 = __builtin_cpu_supports("avx2") != 0;
  static const bool avx512 = __builtin_cpu_supports("avx512f") != 0 && __builtin_cpu_supports("avx512dq") != 0;
  switch (level) {
    case SimdLevel::kAvx512:
      return avx512;
    case SimdLevel::kAvx2:
      return avx2;
    default:
      return true;
  }
#else
  return level == SimdLevel::kScalar;  // built without vector code
#endif
}

SimdLevel ActiveSimd() {
  const SimdLevel limit = Limit().load(std::memory_order_relaxed);
  for (const SimdLevel level : {SimdLevel::kAvx512, SimdLevel::kAvx2}) {
    if (limit >= level && CpuHas(level)) return level;
  }
  return SimdLevel::kScalar;
}

std::string SimdEnvironmentError() {
  const char* value = std::getenv("PARMG_SIMD_LEVEL");
  if (value == nullptr) return "";
  for (const SimdLevel level : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
    if (std::strcmp(value, SimdName(level)) == 0) return "";
  }
  return std::string("PARMG_SIMD_LEVEL=") + value + ": expected scalar, avx2 or avx512 (unset: the widest the CPU has)";
}

const char* SimdName(SimdLevel level) {
  switch (level) {
    case SimdLevel::kAvx512:
      return "avx512";
    case SimdLevel::kAvx2:
      return "avx2";
    default:
      return "scalar";
  }
}

namespace kernels {

const Table& Active() {
#if PARMG_SIMD
  switch (ActiveSimd()) {
    case SimdLevel::kAvx512:
      return kAvx512;
    case SimdLevel::kAvx2:
      return kAvx2;
    default:
      break;
  }
#endif
  return kScalar;
}

}  // namespace kernels
}  // namespace parmg
