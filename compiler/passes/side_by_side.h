// Independent interpreter runs side by side on the machine's cores: the calibration
// observations' float64 runs (real_ranges.h, reassociate_attention.h) and the quantization
// report's float and fixed-point runs (quantization_report.h). Each run computes alone what it
// computes on one thread, and callers combine the results in a fixed order afterwards, so the
// numbers are the same for any thread count. The kernels inside a run may take the worker pool
// too (ir/kernels/parallel.h); a run that finds it busy computes its products itself.
#pragma once

#include <functional>
#include <vector>

namespace passes {

// Runs every task, on at most `ir::kernels::parallel_workers()` threads (the calling thread is
// one), each task on one thread from start to end. Returns when all have run; rethrows the
// exception of the lowest-numbered task that threw.
void run_side_by_side(const std::vector<std::function<void()>>& tasks);

}  // namespace passes
