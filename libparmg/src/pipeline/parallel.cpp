// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/pipeline/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace parmg::pipeline {

void ParallelFor(std::size_t count, int jobs, const std::function<void(std::size_t)>& work, OnError on_error) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::exception_ptr first;
  // 1. Each thread takes the next index until none is left (or an error stops them all).
  auto worker = [&] {
    for (std::size_t i = next++; i < count && !stop; i = next++) {
      try {
        work(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!first) first = std::current_exception();
        if (on_error == OnError::kStop) stop = true;
      }
    }
  };
  // 2. min(jobs, count) threads, this one the last of them.
  const std::size_t threads = std::min<std::size_t>(static_cast<std::size_t>(std::max(jobs, 1)), count);
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (first) std::rethrow_exception(first);
}

}  // namespace parmg::pipeline
