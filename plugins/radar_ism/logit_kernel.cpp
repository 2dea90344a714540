// SPDX-License-Identifier: BSD-3-Clause
// Compiled with -ffast-math -fopenmp-simd (this file only, see CMakeLists.txt): that is what lets
// GCC call libmvec's vector logf; the inputs are finite and the odds positive and finite (p in
// [p_min, p_max] inside (0, 1), in double), so nothing else changes.
#include "logit_kernel.hpp"

#include <algorithm>
#include <cmath>

// One clone per x86-64 vector width, chosen by the loader (libmvec has a logf for each); other
// CPUs get the one plain loop.
#if defined(__x86_64__)
#define PARMG_LOGIT_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define PARMG_LOGIT_CLONES
#endif

namespace parmg::plugins {

PARMG_LOGIT_CLONES void PatchLogOdds(const double* g, std::size_t m, const double* excess, std::size_t targets,
                                     double p_min, double p_max, float* out) {
  for (std::size_t t = 0; t < targets; ++t) {
    float* o = out + t * m;
    const double e = excess[t];
#pragma omp simd
    for (std::size_t k = 0; k < m; ++k) {
      const double p = std::min(std::max(0.5 + e * g[k], p_min), p_max);
      o[k] = std::log(static_cast<float>(p / (1.0 - p)));  // Logit (parmg/core/rules.hpp), the log in float
    }
  }
}

}  // namespace parmg::plugins
