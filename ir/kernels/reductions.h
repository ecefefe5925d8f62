// Means (docs/ir.md `mean_t`, `mean_axis`): the sum in S, then one division, as PyTorch's mean.
#pragma once

#include "ir/kernels/node_run.h"

namespace ir::kernels {

// The mean over the T timesteps of a timed input; the output is fixed (one execution). Counts
// the T * numel(x) input elements as non-synaptic operations.
void run_mean_t(NodeRun& run);
// The mean over `axis`, which is removed; counts numel(x) per execution.
void run_mean_axis(NodeRun& run);

}  // namespace ir::kernels
