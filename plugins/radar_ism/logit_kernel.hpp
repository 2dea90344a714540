// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstddef>

namespace parmg::plugins {

/// The log-odds of p = clamp(0.5 + excess[t]·g[k], p_min, p_max) for every target t and bin k,
/// out[t·m + k], with 0 < p_min < p_max < 1. The probability and its odds in double, the
/// logarithm in float through glibc's libmvec (SSE, AVX2 or AVX-512, whichever the CPU has);
/// |error| <= 2.5e-7 over the patches' range (RadarIsm.EveryPatchValueIsTheFormulasLogOdds
/// checks it against the formula in double).
void PatchLogOdds(const double* g, std::size_t m, const double* excess, std::size_t targets, double p_min, double p_max,
                  float* out);

}  // namespace parmg::plugins
