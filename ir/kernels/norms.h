// Normalisations (docs/ir.md `batchnorm`, `layernorm`, `rmsnorm`), computed in S in the order
// PyTorch's formulas are written, so float32 results stay close to PyTorch float32.
#pragma once

#include <cstdint>

#include "ir/kernels/node_run.h"

namespace ir::kernels {

// Eval-mode batch normalisation of x viewed as [outer, C, inner] along the channel axis:
// y = (x - mean[c]) / sqrt(var[c] + eps) * weight[c] + bias[c].
template <class S>
void batchnorm(const S* x, int64_t outer, int64_t channels, int64_t inner, const S* weight,
               const S* bias, const S* mean, const S* var, S eps, S* y);

// Image normalisation of x viewed as [outer, C, inner]: y = (x - mean[c]) / std[c].
template <class S>
void normalize(const S* x, int64_t outer, int64_t channels, int64_t inner, const S* mean,
               const S* std_dev, S* y);

// Per row of n: y = (x - mu) / sqrt(sigma^2 + eps) * weight + bias, sigma^2 the biased variance.
template <class S>
void layernorm(const S* x, int64_t rows, int64_t n, const S* weight, const S* bias, S eps, S* y);

// Per row of n: y = x / sqrt(mean(x^2) + eps) * weight.
template <class S>
void rmsnorm(const S* x, int64_t rows, int64_t n, const S* weight, S eps, S* y);

// The ops. BN is not counted (it folds into the preceding weights); normalize, layernorm and
// rmsnorm report their input elements as non-synaptic operations.
void run_batchnorm(NodeRun& run);
void run_normalize(NodeRun& run);
void run_layernorm(NodeRun& run);
void run_rmsnorm(NodeRun& run);

}  // namespace ir::kernels
