// SPDX-License-Identifier: BSD-3-Clause
// The one worker pool: scenes (map, fuse, calibrate, bench --quality) done on a few threads.
#pragma once

#include <cstddef>
#include <functional>

namespace parmg::pipeline {

/// What ParallelFor does when a call throws.
enum class OnError {
  kStop,      ///< no thread takes a new index; the first error is rethrown
  kFinishAll  ///< every index is still done; the first error is rethrown at the end
};

/// Calls work(i) for every i in [0, count) on min(jobs, count) threads, the calling one among
/// them, each taking the next index in order; returns when all threads have stopped. The first
/// exception a call throws is rethrown here, after every thread has joined (with kStop, the
/// indices not yet taken are left undone). jobs < 1 counts as 1.
void ParallelFor(std::size_t count, int jobs, const std::function<void(std::size_t)>& work,
                 OnError on_error = OnError::kStop);

}  // namespace parmg::pipeline
