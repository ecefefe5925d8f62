// Dead-code elimination: what no graph output depends on is not computed, stored or mapped.
#pragma once

#include "ir/graph.h"

namespace passes {

// Removes every node whose output reaches no graph output, with the values it produced, and
// every parameter no remaining node reads. Input nodes stay even when unread: they are the
// graph's interface (an observation binds all of them).
ir::Graph dce(ir::Graph graph);

}  // namespace passes
