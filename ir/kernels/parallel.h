// Splits a kernel's independent tasks (output panels, image chunks, rows of output pixels) over
// one process-wide pool of worker threads. Tasks are fixed by the problem, never by the thread
// count, and each task writes only its own outputs, so every machine and every thread count
// computes the same numbers; threads only decide who computes which task.
//
// The worker count is the environment variable NEUROTILE_THREADS when it is set (a positive
// integer, at most kMaxThreads), else the hardware's thread count, at most 8. It is read once,
// when a kernel first asks for it; the pool's threads start then and live until the process ends.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace ir::kernels {

// Below this many multiply-adds a product runs on the calling thread: handing tasks to the pool
// costs more than it saves.
inline constexpr double kParallelMacs = 1 << 20;

// The largest NEUROTILE_THREADS accepted.
inline constexpr int kMaxThreads = 256;

// The worker count a NEUROTILE_THREADS value asks for: nullopt when the value is absent or empty
// (use the default); throws ir::Error naming NEUROTILE_THREADS unless it is an integer in
// [1, kMaxThreads].
std::optional<int> threads_from_environment(const char* value);

// Worker threads used for large products (the calling thread counts as one): NEUROTILE_THREADS,
// else the hardware's, at most 8. Read once per process; throws ir::Error on an invalid value.
int parallel_workers();

// A task as the pool calls it: run(context, i, worker).
using TaskFunction = void (*)(const void* context, int64_t index, int worker);

// Runs run(context, i, worker) for every i in [0, count) on the calling thread and at most
// workers - 1 pool threads; `worker` in [0, workers) names the thread (for per-thread scratch
// buffers). A call from inside a task, or while another thread's tasks occupy the pool, runs its
// tasks on the calling thread. Rethrows the exception of the lowest-numbered task that threw.
void run_on_pool(int64_t count, int workers, TaskFunction run, const void* context);

// Runs task(i, worker) for every i in [0, count) as run_on_pool does; inline on the caller when
// `macs` is small, count is 1 or workers is 1.
template <class Task>
void parallel_tasks(int64_t count, double macs, int workers, const Task& task) {
  if (count <= 1 || workers <= 1 || macs < kParallelMacs) {
    for (int64_t i = 0; i < count; ++i) task(i, 0);
    return;
  }
  run_on_pool(
      count, workers,
      [](const void* context, int64_t index, int worker) {
        (*static_cast<const Task*>(context))(index, worker);
      },
      &task);
}

// Column panels of a product's output: panel p covers [p * width, min((p+1) * width, n)).
inline constexpr int64_t kPanelColumns = 256;
inline int64_t panel_count(int64_t n) { return (n + kPanelColumns - 1) / kPanelColumns; }

}  // namespace ir::kernels
