// Common-subexpression elimination: two nodes that compute the same thing become one, e.g. the
// identical neuron populations SN(Z_v) before Q_v and V_v of Eq. (fusion_projection), or
// SN(M~) before K and V of SpikeACT.
#pragma once

#include "ir/graph.h"

namespace passes {

// Merges every node into the first earlier node with the same op, attributes, parameter keys
// (role -> key) and inputs (after earlier merges, so chains of duplicates merge too): readers
// of the later output read the earlier one, and the later node and its value are removed.
// Never merges input nodes (each is its own graph input) nor a node whose output is a graph
// output (its name is the graph's interface).
ir::Graph cse(ir::Graph graph);

}  // namespace passes
