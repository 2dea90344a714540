// SPDX-License-Identifier: BSD-3-Clause
#pragma once

namespace parmg {

/// The widest vector code the hot loops (ego view, free-area rasteriser) may use.
enum class SimdLevel { kScalar, kAvx2, kAvx512 };

/// Caps the vector code at 'level' (default: the widest, kAvx512); each loop still picks only what
/// the CPU has. The vector and scalar versions run the same float operations in the same order,
/// so results are bit-identical at every level; the switch is for tests and benchmarks.
void LimitSimd(SimdLevel level);

/// Whether the hot loops use AVX2 / AVX-512 (F and DQ) now: the CPU has it and LimitSimd allows it.
[[nodiscard]] bool UseAvx2();
[[nodiscard]] bool UseAvx512();

}  // namespace parmg
