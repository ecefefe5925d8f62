#include "compiler/passes/side_by_side.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <thread>

#include "ir/kernels/parallel.h"

namespace passes {

void run_side_by_side(const std::vector<std::function<void()>>& tasks) {
  const size_t threads =
      std::min(tasks.size(), static_cast<size_t>(std::max(1, ir::kernels::parallel_workers())));
  std::vector<std::exception_ptr> errors(tasks.size());
  std::atomic<size_t> next{0};
  // Each thread takes the next task not yet started: tasks of unequal length share the cores.
  const auto work = [&] {
    for (size_t i = next++; i < tasks.size(); i = next++) {
      try {
        tasks[i]();
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> helpers;
  for (size_t t = 1; t < threads; ++t) helpers.emplace_back(work);
  work();
  for (std::thread& t : helpers) t.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace passes
