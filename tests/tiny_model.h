// The tiny VLA (models/tiny.json) in fixed-point form on one synthetic checkpoint, and one
// synthetic observation bound as its graph inputs: the model the binary and simulator tests run.
#pragma once

#include "ir/graph.h"
#include "ir/interpreter.h"

namespace tiny_model {

// Synthetic checkpoint seed 3 (training-form SIE), the float pipeline, quantize at the default
// widths calibrated on 2 synthetic observations (seed 11). Made once.
const ir::Graph& tiny_fixed_graph();
// Synthetic observation seed 29, bound and selected for tiny_fixed_graph(). Made once.
const ir::Inputs& tiny_observation();

}  // namespace tiny_model
