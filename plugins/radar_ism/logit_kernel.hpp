// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstddef>

namespace parmg::plugins {

/// p <- log(p / (1 - p)) for each of the n values, every p in (0, 1). Vectorised through glibc's
/// libmvec (SSE, AVX2 or AVX-512, whichever the CPU has); |error| <= 2.5e-7 over the patches'
/// range (tests/unit/radar_ism_test.cpp checks it against log in double).
void LogitInPlace(float* p, std::size_t n);

}  // namespace parmg::plugins
