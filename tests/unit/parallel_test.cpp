// SPDX-License-Identifier: BSD-3-Clause
// The one worker pool (parmg/pipeline/parallel.hpp): every index once, on at most the threads
// asked for, and errors as each OnError says.
#include <algorithm>
#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "parmg/pipeline/parallel.hpp"

namespace parmg::pipeline {
namespace {

TEST(ParallelFor, EveryIndexOnceOnAtMostTheThreadsAsked) {
  for (const int jobs : {0, 1, 2, 3, 8}) {
    for (const std::size_t count : {0U, 1U, 2U, 7U, 100U}) {
      std::vector<std::atomic<int>> calls(count);
      std::mutex mutex;
      std::set<std::thread::id> threads;
      ParallelFor(count, jobs, [&](std::size_t i) {
        ++calls[i];
        const std::lock_guard<std::mutex> lock(mutex);
        threads.insert(std::this_thread::get_id());
      });
      for (std::size_t i = 0; i < count; ++i) EXPECT_EQ(calls[i], 1) << jobs << " jobs, " << count << ": " << i;
      EXPECT_LE(threads.size(), std::min<std::size_t>(static_cast<std::size_t>(std::max(jobs, 1)), count))
          << jobs << " jobs, " << count;
      if (jobs <= 1 && count > 0) {
        EXPECT_TRUE(threads.count(std::this_thread::get_id()));  // the caller's own
      }
    }
  }
}

TEST(ParallelFor, StopTakesNoNewIndexAndRethrowsTheError) {
  // One thread: indices in order, 0-3 done, 3 throws, 4-9 never taken; the error keeps its type.
  std::vector<int> done;
  EXPECT_THROW(ParallelFor(10, 1,
                           [&](std::size_t i) {
                             done.push_back(static_cast<int>(i));
                             if (i == 3) throw std::out_of_range("index 3");
                           }),
               std::out_of_range);
  EXPECT_EQ(done, (std::vector<int>{0, 1, 2, 3}));
}

TEST(ParallelFor, FinishAllDoesEveryIndexAndRethrowsTheFirstError) {
  std::vector<int> done;
  try {
    ParallelFor(
        6, 1,
        [&](std::size_t i) {
          done.push_back(static_cast<int>(i));
          if (i == 1 || i == 4) throw std::runtime_error("index " + std::to_string(i));
        },
        OnError::kFinishAll);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "index 1");
  }
  EXPECT_EQ(done, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  // With threads too: every index, one error out.
  std::atomic<int> calls{0};
  EXPECT_THROW(ParallelFor(
                   50, 4,
                   [&](std::size_t i) {
                     ++calls;
                     if (i % 10 == 0) throw std::runtime_error("tens");
                   },
                   OnError::kFinishAll),
               std::runtime_error);
  EXPECT_EQ(calls, 50);
}

}  // namespace
}  // namespace parmg::pipeline
