// The SIE's rotations (docs/ir.md `orthogonal`): x times H or H^T, H dense [n, n] or
// block-diagonal [B, n/B, n/B].
#pragma once

#include <cstdint>

#include "ir/kernels/node_run.h"

namespace ir::kernels {

// y [rows, n] = x [rows, n] * H (or H^T when `transpose`), H given as `blocks` row-major
// [n/blocks, n/blocks] blocks, block j acting on columns [j n/blocks, (j+1) n/blocks).
template <class S>
void orthogonal(const S* x, int64_t rows, int64_t n, const S* h, int64_t blocks, bool transpose,
                S* y);

// The `orthogonal` op; with `msign` it uses H = msign(matrix), computed once per forward pass.
// Dense MACs rows * n * n / B per execution.
void run_orthogonal(NodeRun& run);

}  // namespace ir::kernels
