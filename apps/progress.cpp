// SPDX-License-Identifier: BSD-3-Clause
#include "progress.hpp"

#include <unistd.h>

#include <iostream>

#include <fmt/format.h>

namespace parmg::cli {

Progress::Progress() : tty(::isatty(STDERR_FILENO) != 0) {}

void Progress::Line(const std::string& text) {
  const std::lock_guard<std::mutex> lock(mutex);
  std::cerr << (tty ? "\r\033[K" : "") << text << "\n";
}

void Progress::Status(const std::string& scene, std::size_t scan, std::size_t scans, double scans_per_s) {
  if (!tty) return;
  const std::lock_guard<std::mutex> lock(mutex);
  const double eta = scans_per_s > 0 ? static_cast<double>(scans - scan) / scans_per_s : 0.0;
  std::cerr << fmt::format("\r\033[Kscene {}/{} {}: {}/{} scans, {:.0f} scans/s, ETA {:.0f} s", done.load() + 1, scenes,
                           scene, scan, scans, scans_per_s, eta)
            << std::flush;
}

std::function<void(std::size_t, std::size_t, double)> Progress::For(const std::string& scene) {
  return [this, scene](std::size_t scan, std::size_t scans, double scans_per_s) {
    Status(scene, scan, scans, scans_per_s);
  };
}

}  // namespace parmg::cli
