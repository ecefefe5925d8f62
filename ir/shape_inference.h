// The op contract of docs/ir.md as code: what each op's output must be (shape, domain, timing,
// unit) given its inputs, attributes and parameter shapes. The verifier compares stored values
// against it; model builders and passes create values through add_op so they agree by design.
#pragma once

#include <string>

#include "ir/graph.h"
#include "ir/tensor.h"

namespace ir {

// What a node's output is. `unit` is 1 outside the count domain.
struct InferredValue {
  Shape shape;
  Domain domain = Domain::real;
  Timing timing = Timing::fixed;
  double unit = 1.0;
};

// The output `node` must produce, from the stored values of its inputs, its attributes and the
// shapes of its parameters in `graph`. Validates everything the op contract asks of the node:
// input count, input ranks/shapes/domains, required attributes and their ranges (tau > 0,
// v_threshold > 0, D >= 1, k >= 1, stride >= 1, eps > 0, ...), parameter roles and shapes.
// Throws ir::Error naming the node ("node 12 'sve.block3.0.attn.q_lif' (lif): ...") and what to fix.
// `node` may be one of graph.nodes or a node about to be added (then it is named by the index it
// will get). An `input` node declares its value: the answer is its stored output value, checked.
// A `constant` is fixed, shaped like its `value` parameter, in the domain of its optional `domain`
// attribute ("spike", "count", "real" (default), "token") with optional `unit` (count only).
InferredValue infer_output(const Graph& graph, const Node& node);

// Infers the output of `node` (whose `outputs` must be empty), adds it as a value named
// `output_name`, sets node.outputs and appends the node. Returns the new value's id.
// Throws ir::Error (graph unchanged) when the node breaks the op contract or the name is taken.
ValueId add_op(Graph& graph, Node node, const std::string& output_name);

// Adds a graph input: an `input` node named `name` producing a value `name` of the given
// per-timestep shape, domain, timing and unit (count domain only). Returns the value id.
ValueId add_input(Graph& graph, const std::string& name, Shape shape, Domain domain,
                  Timing timing, double unit = 1.0);

// "node 12 'sve.block3.0.attn.q_lif' (lif)": how messages name a node of `graph`, or a node about
// to be appended (named by the index it will get).
std::string node_label(const Graph& graph, const Node& node);

const char* domain_name(Domain domain);
const char* timing_name(Timing timing);

}  // namespace ir
