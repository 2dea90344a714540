// SPDX-License-Identifier: BSD-3-Clause
// GCC 12's AVX-512 headers pass an "undefined" vector to every unmasked intrinsic, which its own
// -Wmaybe-uninitialized then reports (GCC bug 105593). The warning says nothing about our code;
// these bracket the AVX-512 functions only.
#pragma once

#define PARMG_AVX512_BEGIN _Pragma("GCC diagnostic push") _Pragma("GCC diagnostic ignored \"-Wmaybe-uninitialized\"")
#define PARMG_AVX512_END _Pragma("GCC diagnostic pop")
