// The worker pool behind parallel_tasks: every task runs once whatever the worker count, worker
// names stay below the count asked for, errors and nested or concurrent calls behave, and
// NEUROTILE_THREADS is read as a positive thread count.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "ir/error.h"
#include "ir/kernels/parallel.h"
#include "tests/testing.h"

namespace {

using ir::kernels::parallel_tasks;
using ir::kernels::threads_from_environment;
using testing_helpers::message_of;

constexpr double kLarge = 1e9;  // multiply-adds enough to use the pool

// A result per task that depends on the task alone: a few thousand steps of an LCG.
uint64_t task_result(int64_t i) {
  uint64_t x = static_cast<uint64_t>(i) + 1;
  for (int k = 0; k < 5000; ++k) x = x * 6364136223846793005u + 1442695040888963407u;
  return x;
}

std::vector<uint64_t> results(int64_t count, int workers) {
  std::vector<uint64_t> out(static_cast<size_t>(count), 0);
  parallel_tasks(count, kLarge, workers,
                 [&](int64_t i, int) { out[static_cast<size_t>(i)] = task_result(i); });
  return out;
}

TEST(ParallelTasks, EveryTaskRunsOnceOnAWorkerBelowTheCountAskedFor) {
  for (int workers : {1, 2, 3, 8}) {
    std::vector<int> runs(500, 0), names(500, -1);
    parallel_tasks(500, kLarge, workers, [&](int64_t i, int worker) {
      ++runs[static_cast<size_t>(i)];
      names[static_cast<size_t>(i)] = worker;
      task_result(i);
    });
    for (size_t i = 0; i < runs.size(); ++i) {
      EXPECT_EQ(runs[i], 1) << "task " << i << " with " << workers << " workers";
      EXPECT_GE(names[i], 0);
      EXPECT_LT(names[i], workers);
    }
  }
}

TEST(ParallelTasks, ResultsDoNotDependOnTheWorkerCount) {
  const std::vector<uint64_t> one = results(300, 1);
  EXPECT_EQ(results(300, 2), one);
  EXPECT_EQ(results(300, 8), one);
  EXPECT_EQ(results(300, ir::kernels::parallel_workers()), one);
}

TEST(ParallelTasks, RethrowsTheLowestNumberedFailingTask) {
  for (int workers : {1, 4}) {
    const std::string message = message_of([&] {
      parallel_tasks(64, kLarge, workers, [&](int64_t i, int) {
        task_result(i);
        if (i == 41 || i == 17 || i == 63) throw ir::Error("task " + std::to_string(i) + " failed");
      });
    });
    EXPECT_EQ(message, "task 17 failed") << workers << " workers";
  }
}

TEST(ParallelTasks, NestedCallsRunOnTheCallingTask) {
  std::vector<uint64_t> sums(16, 0);
  parallel_tasks(16, kLarge, 4, [&](int64_t i, int) {
    std::vector<uint64_t> inner(8, 0);
    parallel_tasks(8, kLarge, 4, [&](int64_t j, int worker) {
      EXPECT_EQ(worker, 0);  // inline: the pool is the outer call's
      inner[static_cast<size_t>(j)] = task_result(i * 8 + j);
    });
    for (uint64_t v : inner) sums[static_cast<size_t>(i)] += v;
  });
  for (int64_t i = 0; i < 16; ++i) {
    uint64_t want = 0;
    for (int64_t j = 0; j < 8; ++j) want += task_result(i * 8 + j);
    EXPECT_EQ(sums[static_cast<size_t>(i)], want) << i;
  }
}

TEST(ParallelTasks, CallersOnTwoThreadsAtOnceBothGetEveryResult) {
  const std::vector<uint64_t> want = results(400, 1);
  std::vector<uint64_t> a, b;
  std::thread other([&] {
    for (int k = 0; k < 5; ++k) a = results(400, 4);
  });
  for (int k = 0; k < 5; ++k) b = results(400, 4);
  other.join();
  EXPECT_EQ(a, want);
  EXPECT_EQ(b, want);
}

TEST(ThreadsFromEnvironment, APositiveIntegerSetsTheCountAndAbsenceKeepsTheDefault) {
  EXPECT_FALSE(threads_from_environment(nullptr).has_value());
  EXPECT_FALSE(threads_from_environment("").has_value());
  EXPECT_EQ(threads_from_environment("1"), 1);
  EXPECT_EQ(threads_from_environment("2"), 2);
  EXPECT_EQ(threads_from_environment("016"), 16);
  EXPECT_EQ(threads_from_environment("256"), ir::kernels::kMaxThreads);
}

TEST(ThreadsFromEnvironment, AnythingElseIsAnErrorNamingTheVariableAndTheRange) {
  for (const char* bad : {"0", "-1", "+2", "abc", "2x", " 2", "1.5", "257", "99999999999"}) {
    const std::string message = message_of([&] { threads_from_environment(bad); });
    EXPECT_CONTAINS(message, "NEUROTILE_THREADS is '" + std::string(bad) + "'");
    EXPECT_CONTAINS(message, "from 1 to 256");
  }
}

}  // namespace
