// The fully connected layer (docs/ir.md `linear`): y = x W^T + b over the last axis, as a GEMM.
#pragma once

#include <cstdint>

#include "ir/kernels/node_run.h"

namespace ir::kernels {

// y [rows, out] = x [rows, in] * weight[out, in]^T, plus bias [out] when not null.
template <class S>
void linear(const S* x, int64_t rows, int64_t in, const S* weight, int64_t out, const S* bias,
            S* y);

// The `linear` op: dense MACs rows * in * out per execution.
void run_linear(NodeRun& run);

}  // namespace ir::kernels
