// Ops that move elements without arithmetic (docs/ir.md `constant`, `concat`, `slice`,
// `reshape`, `transpose`). They copy the stored numbers, so they are exact in either precision.
#pragma once

#include "ir/kernels/node_run.h"

namespace ir::kernels {

// The `value` parameter as a fixed value, rounded to the run's precision.
void run_constant(NodeRun& run);
// Inputs joined along `axis`; a fixed input of a timed concat repeats at every timestep.
void run_concat(NodeRun& run);
// [start, start + length) along `axis`.
void run_slice(NodeRun& run);
// The same row-major elements under the `shape` attribute.
void run_reshape(NodeRun& run);
// Output axis i is input axis perm[i] (torch.permute).
void run_transpose(NodeRun& run);

}  // namespace ir::kernels
