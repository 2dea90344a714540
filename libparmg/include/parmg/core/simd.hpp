// SPDX-License-Identifier: BSD-3-Clause
#pragma once

namespace parmg {

/// Lets the hot loops (ego view, free-area rasteriser) use AVX2 where the CPU has it (the
/// default) or not. The vector and scalar code run the same float operations, so results are
/// bit-identical either way; the switch is for tests and benchmarks.
void AllowSimd(bool allowed);

/// Whether the hot loops use AVX2 now: the CPU has it and AllowSimd has not turned it off.
[[nodiscard]] bool UseAvx2();

}  // namespace parmg
