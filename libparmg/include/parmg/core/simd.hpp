// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <string>

namespace parmg {

/// The widest vector code the hot loops (ego view, rasteriser) may use. A build with
/// -DPARMG_SIMD=OFF (automatic off x86-64) has the scalar kernels only.
enum class SimdLevel { kScalar, kAvx2, kAvx512 };

/// Caps the vector code at 'level' (default: $PARMG_SIMD_LEVEL if it names a level, else the widest,
/// kAvx512); each loop still picks only what
/// the CPU has. The vector and scalar kernels run the same float operations in the same order,
/// so results are bit-identical at every level; the switch is for tests and benchmarks.
void LimitSimd(SimdLevel level);

/// Whether this build and this CPU can run 'level' (kScalar: always; AVX-512 means F and DQ).
[[nodiscard]] bool CpuHas(SimdLevel level);

/// The level the hot loops use now: the widest the CPU has that LimitSimd allows.
[[nodiscard]] SimdLevel ActiveSimd();

/// "scalar", "avx2" or "avx512".
[[nodiscard]] const char* SimdName(SimdLevel level);

/// "" when $PARMG_SIMD_LEVEL is unset or names a level; otherwise the one-line error an
/// application reports before it runs (a misspelt level would otherwise mean "no cap").
[[nodiscard]] std::string SimdEnvironmentError();

}  // namespace parmg
