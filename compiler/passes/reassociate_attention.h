// Attention order: (Q Kᵀ) V or Q (Kᵀ V), whichever needs fewer synaptic events (MODEL.md
// "Counting": the order actually executed is counted). Never across a WTA: top-k needs the scores.
//
// The IR has no op for Q (Kᵀ V) yet (docs/ir.md, "Proposed ops": `kv_matmul` and `qkv_apply`),
// so the pass decides and reports but leaves the graph as it is.
#pragma once

#include <string>
#include <vector>

#include "ir/graph.h"
#include "ir/interpreter.h"

namespace passes {

// One reassociable attention: qk_matmul, optionally key_mask, then sv_matmul, with the scores
// read by nothing else and no wta_topk between them.
struct AttentionOrder {
  std::string qk, sv;  // node names
  // Synaptic events (ACs) of one forward pass, summed over the observations' executions:
  // (Q Kᵀ) V = events(q)·Nk + events(v)·Nq;
  // Q (Kᵀ V) = min(events(k)·c_v, events(v)·c_k) + events(q)·c_v, keys masked out not counted.
  double qk_first_ac = 0, kv_first_ac = 0;
  bool kv_first = false;  // Q (Kᵀ V) is cheaper
};

// The reassociable attentions of `graph` and their costs measured by the float64 interpreter on
// `observations` (inputs bound by name).
std::vector<AttentionOrder> choose_attention_order(const ir::Graph& graph,
                                                   const std::vector<ir::Inputs>& observations);

// The attentions choose_attention_order would look at, without costs (qk, sv node indices).
std::vector<std::pair<int32_t, int32_t>> reassociable_attentions(const ir::Graph& graph);

// Leaves the graph unchanged (see above): the decision is choose_attention_order's.
ir::Graph reassociate_attention(ir::Graph graph);

}  // namespace passes
