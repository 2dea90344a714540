// SPDX-License-Identifier: BSD-3-Clause
// A shared library without the plugin entry point.
extern "C" __attribute__((visibility("default"))) int parmg_something_else() {
  return 42;
}
