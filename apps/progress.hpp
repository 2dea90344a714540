// SPDX-License-Identifier: BSD-3-Clause
// Progress of scene runs on stderr: a status line on a terminal, one line per finished scene.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <mutex>
#include <string>

namespace parmg::cli {

struct Progress {
  std::mutex mutex;
  bool tty = false;
  std::size_t scenes = 0;
  std::atomic<std::size_t> done{0};
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();

  Progress();
  /// A line that stays (erases the status line first on a terminal); safe from any thread.
  void Line(const std::string& text);
  /// The status line of a scene's run; nothing when stderr is not a terminal.
  void Status(const std::string& scene, std::size_t scan, std::size_t scans, double scans_per_s);
  /// Status for 'scene', as pipeline::SceneExtras::on_progress takes it.
  std::function<void(std::size_t, std::size_t, double)> For(const std::string& scene);
};

}  // namespace parmg::cli
