// SPDX-License-Identifier: BSD-3-Clause
#include "progress.hpp"

#include <unistd.h>

#include <iostream>

#include <fmt/format.h>

namespace parmg::cli {

std::string StatusLine(const ProgressState& state) {
  // 1. How far the scenes are.
  std::string line = state.scenes > 0 ? fmt::format("scenes {}/{} done", state.done, state.scenes)
                                      : fmt::format("scenes {} done", state.done);
  if (state.running.empty()) return line;
  // 2. Each running scene, and their summed rate.
  double rate = 0.0;
  std::size_t scanned = state.done_scans, left = 0, seen_scans = state.done_scans, seen = state.mapped_done;
  line += ", running:";
  for (const auto& [scene, r] : state.running) {
    line += fmt::format(" {} {}/{}", scene, r.scan, r.scans);
    rate += r.scans_per_s;
    scanned += r.scan;
    left += r.scans > r.scan ? r.scans - r.scan : 0;
    seen_scans += r.scans, ++seen;
  }
  // 3. The whole run: the scenes not started take the mean scans of those seen.
  const std::size_t started = state.done + state.running.size();
  if (state.scenes >= started) left += (state.scenes - started) * (seen_scans / seen);
  line += fmt::format(", scans {}/~{}, {:.0f} scans/s", scanned, scanned + left, rate);
  line += rate > 0.0 && state.scenes > 0 ? fmt::format(", ETA {:.0f} s", static_cast<double>(left) / rate)
                                         : std::string(", ETA -");
  return line;
}

Progress::Progress() : tty(::isatty(STDERR_FILENO) != 0) {}

void Progress::Draw() {
  if (!tty) return;
  state_.scenes = scenes;
  state_.done = done.load();
  std::cerr << "\r\033[K" << StatusLine(state_) << std::flush;
}

void Progress::Line(const std::string& text) {
  const std::lock_guard<std::mutex> lock(mutex);
  std::cerr << (tty ? "\r\033[K" : "") << text << "\n";
  if (!state_.running.empty()) Draw();
}

void Progress::Status(const std::string& scene, std::size_t scan, std::size_t scans, double scans_per_s) {
  const std::lock_guard<std::mutex> lock(mutex);
  state_.running[scene] = {scan, scans, scans_per_s};
  Draw();
}

void Progress::Finished(const std::string& scene, bool mapped) {
  const std::lock_guard<std::mutex> lock(mutex);
  const auto it = state_.running.find(scene);
  if (it != state_.running.end()) {
    if (mapped) state_.done_scans += it->second.scans, ++state_.mapped_done;
    state_.running.erase(it);
  }
  ++done;
  Draw();
}

std::function<void(std::size_t, std::size_t, double)> Progress::For(const std::string& scene) {
  return [this, scene](std::size_t scan, std::size_t scans, double scans_per_s) {
    Status(scene, scan, scans, scans_per_s);
  };
}

}  // namespace parmg::cli
