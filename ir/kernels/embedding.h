// Token embedding (docs/ir.md `embedding`): ids -> rows of a table.
#pragma once

#include "ir/kernels/node_run.h"

namespace ir::kernels {

// y[i] = weight[ids[i]] for ids of any shape (output shape ids + [d]); an id that is not an
// integer in [0, V) is an error naming it and its position.
void run_embedding(NodeRun& run);

}  // namespace ir::kernels
