// SPDX-License-Identifier: BSD-3-Clause
// Compiled with -ffast-math -fopenmp-simd (this file only, see CMakeLists.txt): that is what lets
// GCC call libmvec's vector logf; the inputs are finite probabilities, so nothing else changes.
#include "logit_kernel.hpp"

#include <cmath>

namespace parmg::plugins {

__attribute__((target_clones("avx512f", "avx2", "default"))) void LogitInPlace(float* p, std::size_t n) {
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) p[i] = std::log(p[i] / (1.0F - p[i]));
}

}  // namespace parmg::plugins
