// Folds constant scales out of the synaptic path, so every synaptic input is a pure spike or an
// integer count event (n, unit 1) and the scale lives in a weight, a threshold or a neuron gain:
//  - a multispike emitting n/D (unit 1/D, SDT-V3) emits n (norm = 1); its readers take the 1/D;
//  - an sv_matmul `factor` (SDT-V3 attention 2/sqrt(C/heads), SIE's 0.125) moves to the neuron
//    after it (factor = 1).
// Scales travel through layout ops (reshape, transpose, slice, equal-scale concat, key_mask) and
// the attention products (qk_matmul, sv_matmul multiply their inputs' scales) to an absorber:
//  - conv2d / linear: weight × scale (pad_value ÷ scale), exact for a power-of-two scale;
//  - wta_topk: a positive power-of-two scale changes no order, tie or sign: nothing to change;
//  - lif: v_threshold and v_reset ÷ scale for a power of two (the charge equation of docs/ir.md
//    is homogeneous in v, x and v_reset, so the spikes are the same bit for bit), else
//    gain = scale;
//  - multispike: gain × scale (n = round_half_even(clamp(gain·x, 0, D))).
// A non-power-of-two scale (an sv_matmul factor 2/sqrt(45)) is exact only as the one product
// the unfolded graph computed, so it may only reach a neuron gain, through layout ops alone.
// Every fold leaves the float64 interpreter's spikes identical; a scale that cannot
// reach an absorber that way (another reader is real arithmetic, a graph output, a non-power-of-
// two multispike norm) is left where it is, with every scale it would have met.
#pragma once

#include <string>
#include <vector>

#include "ir/graph.h"

namespace passes {

ir::Graph fold_scales(ir::Graph graph);

// What fold_scales did: the multispikes and sv_matmuls it folded and those it left, by name.
struct FoldScalesReport {
  std::vector<std::string> folded;
  std::vector<std::string> kept;  // "name: why"
};

// fold_scales, also saying what it folded and what it kept.
ir::Graph fold_scales(ir::Graph graph, FoldScalesReport& report);

}  // namespace passes
