// fold_batchnorm: eval-mode BatchNorm folds into the conv or linear in front of it, so BN costs
// nothing at run time (paper appendix: BN is folded, not counted).
#pragma once

#include <string>
#include <vector>

#include "ir/graph.h"

namespace passes {

// Every batchnorm whose input only it reads and is produced by
//  - a conv2d, the BN on the channel axis (axis 0 of [C, H, W]), or
//  - a linear, the BN on the last axis, directly or through one reshape whose output only the BN
//    reads (the state encoder's Linear -> [N_s, d] -> BatchNorm1d(d)), the linear's outputs a
//    multiple of the BN's channels (output unit o then meets channel o mod C),
// folds into that node: with s_c = weight_c / sqrt(running_var_c + eps),
// W'[o] = W[o] · s_c and b'_o = (b_o - running_mean_c) · s_c + bias_c (a zero bias is created
// when absent), in float64 (fold_edit.h, folded_tensor). The producer then outputs the BN's value.
// Other batchnorms stay (unfolded_batchnorms says which and why).
ir::Graph fold_batchnorm(ir::Graph graph);

// One line per batchnorm of `graph` that fold_batchnorm cannot fold: the node and what its input
// is instead of a conv2d/linear only it reads.
std::vector<std::string> unfolded_batchnorms(const ir::Graph& graph);

}  // namespace passes
