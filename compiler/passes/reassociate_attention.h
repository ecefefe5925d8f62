// Attention order (docs/model.md, "Counting"; docs/ir.md, "Attention order"): where no
// top-k sits between the two products, compute (Q Kᵀ) V or Q (Kᵀ V), whichever needs fewer
// synaptic events on the calibration observations; the order actually executed is what is
// counted. Never across a WTA: top-k needs the scores. The key-value-first order is the op pair
// kv_matmul (Kᵀ V per head, the key mask applied to the keys) and q_kv_matmul (Q times it, with
// the sv_matmul `factor`). With spike/count operands both orders sum the same integers, so the
// rewrite changes no number (docs/ir.md, `kv_matmul`).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "compiler/passes/real_ranges.h"
#include "ir/graph.h"
#include "ir/interpreter.h"

namespace passes {

// One reassociable attention: qk_matmul, optionally key_mask, then sv_matmul, with q, k and v
// spikes or counts, the scores read by nothing else and no wta_topk between them.
struct AttentionOrder {
  std::string qk, sv;  // node names
  // Synaptic events (ACs) of one forward pass, summed over the observations' executions, as the
  // interpreter counts the two products of each order:
  // (Q Kᵀ) V = events(q)·Nk + events(v)·Nq;
  // Q (Kᵀ V) = events(k)·c_v + events(q)·c_v, keys masked out not counted (kv_matmul streams
  // the keys' events into the values held in synapse memory, q_kv_matmul the queries' into Kᵀ V).
  double qk_first_ac = 0, kv_first_ac = 0;
  bool kv_first = false;  // Q (Kᵀ V) is cheaper (strictly)
};

// The attentions choose_attention_order looks at, without costs (qk, sv node indices). Chains
// of a fixed-point graph (nodes with `fixed_point`) are not listed: the pass runs on the float
// form, before quantize.
std::vector<std::pair<int32_t, int32_t>> reassociable_attentions(const ir::Graph& graph);

// The reassociable attentions of `graph` and their costs measured by the float64 interpreter on
// `observations` (graph inputs by name; entries the graph has no input for are ignored), one
// whole run per observation, the observations side by side (side_by_side.h). No observations:
// every cost is 0 and every attention keeps (Q Kᵀ) V. Throws ir::Error when an observation lacks
// one of the graph's inputs. When `ranges` is given and there is an attention to measure, the
// runs also fold the largest magnitude of every real value into it (real_ranges.h), so that
// quantize need not run the same observations again.
std::vector<AttentionOrder> choose_attention_order(const ir::Graph& graph,
                                                   const std::vector<ir::Inputs>& observations,
                                                   RealRanges* ranges = nullptr);

// Rewrites each reassociable attention whose entry of `orders` (matched by the sv node's name)
// says kv_first: kv_matmul(k, v[, mask]) is inserted before the sv node, which becomes
// q_kv_matmul(q, kv) with the same name, output value and factor; the qk_matmul and key_mask
// nodes are removed. Other attentions are left as they are. Values keep their names.
ir::Graph apply_attention_orders(ir::Graph graph, const std::vector<AttentionOrder>& orders);

// One line per attention for the pipeline's report: the order chosen and both event counts.
std::vector<std::string> attention_order_notes(const std::vector<AttentionOrder>& orders,
                                               size_t observations);

// The pass: choose_attention_order on `observations` (recording `ranges` when given), then
// apply_attention_orders. Appends attention_order_notes to `notes` when given (or why nothing was
// measured: no observations, or an input the observations do not bind). The rewrite changes no
// real value (docs/ir.md, "Attention order"), so the recorded ranges hold for its result.
ir::Graph reassociate_attention(ir::Graph graph, const std::vector<ir::Inputs>& observations,
                                std::vector<std::string>* notes = nullptr,
                                RealRanges* ranges = nullptr);

}  // namespace passes
