// SPDX-License-Identifier: BSD-3-Clause
// Progress of scene runs on stderr: a status line on a terminal, one line per finished scene.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <map>
#include <mutex>
#include <string>

namespace parmg::cli {

/// Where a run of many scenes stands: what the status line says.
struct ProgressState {
  std::size_t scenes = 0;       ///< of the run (0: unknown)
  std::size_t done = 0;         ///< finished, mapped or failed or skipped
  std::size_t done_scans = 0;   ///< the scans of the finished scenes that were mapped
  std::size_t mapped_done = 0;  ///< how many of the finished scenes were mapped (their scans counted)
  struct Running {
    std::size_t scan = 0, scans = 0;
    double scans_per_s = 0.0;
  };
  std::map<std::string, Running> running;  ///< by scene, in name order
};

/// The status line: scenes done of all, each running scene's scans, the rate of all of them and
/// an ETA for the whole run (the remaining scans of the running scenes, plus the scenes not
/// started at the mean scans of those seen, at the summed rate); "-" where it cannot be known yet.
std::string StatusLine(const ProgressState& state);

struct Progress {
  std::mutex mutex;
  bool tty = false;
  std::size_t scenes = 0;
  std::atomic<std::size_t> done{0};
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();

  Progress();
  /// A line that stays (erases the status line first on a terminal); safe from any thread.
  void Line(const std::string& text);
  /// A scene's run has reached 'scan' of 'scans'; redraws the status line on a terminal.
  void Status(const std::string& scene, std::size_t scan, std::size_t scans, double scans_per_s);
  /// A scene is finished (mapped, skipped or failed): it leaves the status line, its scans stay in
  /// the ETA's mean when it was mapped.
  void Finished(const std::string& scene, bool mapped);
  /// Status for 'scene', as pipeline::SceneExtras::on_progress takes it.
  std::function<void(std::size_t, std::size_t, double)> For(const std::string& scene);

 private:
  ProgressState state_;
  void Draw();
};

}  // namespace parmg::cli
