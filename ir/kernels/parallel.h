// Splits a kernel's independent tasks (output panels, image chunks) over the machine's cores.
// Tasks are fixed by the problem, never by the thread count, so every machine computes the same
// numbers; threads only decide who computes which task.
#pragma once

#include <algorithm>
#include <cstdint>
#include <exception>
#include <thread>
#include <vector>

namespace ir::kernels {

// Below this many multiply-adds a product runs on the calling thread: starting threads costs
// more than it saves.
inline constexpr double kParallelMacs = 1 << 20;

// Worker threads used for large products: the hardware's, at most 8.
inline int parallel_workers() {
  const unsigned hw = std::thread::hardware_concurrency();
  return static_cast<int>(std::clamp(hw, 1u, 8u));
}

// Runs task(i, worker) for every i in [0, count), worker in [0, workers) naming the thread (for
// per-thread scratch buffers). Inline on the caller when `macs` is small or count is 1.
template <class Task>
void parallel_tasks(int64_t count, double macs, int workers, const Task& task) {
  if (count <= 1 || workers <= 1 || macs < kParallelMacs) {
    for (int64_t i = 0; i < count; ++i) task(i, 0);
    return;
  }
  const int used = static_cast<int>(std::min<int64_t>(workers, count));
  std::vector<std::exception_ptr> errors(static_cast<size_t>(used));
  auto work = [&](int worker) {
    try {
      for (int64_t i = worker; i < count; i += used) task(i, worker);
    } catch (...) {
      errors[static_cast<size_t>(worker)] = std::current_exception();
    }
  };
  std::vector<std::thread> threads;
  for (int w = 1; w < used; ++w) threads.emplace_back(work, w);
  work(0);
  for (std::thread& t : threads) t.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

// Column panels of a product's output: panel p covers [p * width, min((p+1) * width, n)).
inline constexpr int64_t kPanelColumns = 256;
inline int64_t panel_count(int64_t n) { return (n + kPanelColumns - 1) / kPanelColumns; }

}  // namespace ir::kernels
