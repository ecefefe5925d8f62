// fold_gamma: MWSF's channel-wise gamma of Eq. (fused_memory) folds into the linear (its BN
// already folded) or the batchnorm in front of it.
#pragma once

#include "ir/graph.h"

namespace passes {

// Every scale node with a per-channel `scale` parameter g (and `factor` f) whose input only it
// reads and is produced by
//  - a linear: W'[o] = W[o] · f · g_o, b'_o = b_o · f · g_o (no bias stays no bias), or
//  - a batchnorm over the last axis: weight' = weight · f · g, bias' = bias · f · g,
// folds into that node, which then outputs the scale's value. Products in float64 (fold_edit.h).
ir::Graph fold_gamma(ir::Graph graph);

}  // namespace passes
