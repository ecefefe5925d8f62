#include "compiler/passes/reassociate_attention.h"

#include <algorithm>
#include <utility>

#include "compiler/passes/graph_edit.h"

namespace passes {
namespace {

const ir::Node* producer(const ir::Graph& graph, ir::ValueId id) {
  const int32_t p = graph.value(id).producer_node;
  return p < 0 ? nullptr : &graph.nodes.at(static_cast<size_t>(p));
}

// Σ x / unit over every execution, counting only keys (rows of x) with mask ≠ 0 when a mask
// trace is given.
double events(const ir::Value& value, const ir::Trace& trace, const ir::Trace* mask) {
  const double unit = value.domain == ir::Domain::count ? value.unit : 1.0;
  const auto width = static_cast<size_t>(value.shape.back());
  double sum = 0;
  for (size_t t = 0; t < trace.steps.size(); ++t) {
    const std::vector<double>& x = trace.steps[t];
    for (size_t i = 0; i < x.size(); ++i) {
      if (mask && mask->at(static_cast<int64_t>(t)).at(i / width) == 0.0) continue;
      sum += x[i] / unit;
    }
  }
  return sum;
}

}  // namespace

std::vector<std::pair<int32_t, int32_t>> reassociable_attentions(const ir::Graph& graph) {
  const std::vector<int> uses = use_counts(graph);
  std::vector<std::pair<int32_t, int32_t>> found;
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const ir::Node& sv = graph.nodes[i];
    if (sv.op != ir::Op::sv_matmul) continue;
    ir::ValueId scores = sv.inputs.at(0);
    const ir::Node* p = producer(graph, scores);
    if (p && p->op == ir::Op::key_mask) {
      if (uses.at(static_cast<size_t>(scores)) != 1) continue;
      scores = p->inputs.at(0);
      p = producer(graph, scores);
    }
    // A wta_topk producer (or anything but the product itself) stops the match.
    if (!p || p->op != ir::Op::qk_matmul || uses.at(static_cast<size_t>(scores)) != 1) continue;
    found.emplace_back(graph.value(scores).producer_node, static_cast<int32_t>(i));
  }
  return found;
}

std::vector<AttentionOrder> choose_attention_order(const ir::Graph& graph,
                                                   const std::vector<ir::Inputs>& observations) {
  const auto found = reassociable_attentions(graph);
  ir::RunOptions options;
  options.precision = ir::Precision::f64;
  for (const auto& [qk, sv] : found) {
    const ir::Node& a = graph.nodes.at(static_cast<size_t>(qk));
    const ir::Node& b = graph.nodes.at(static_cast<size_t>(sv));
    for (ir::ValueId id : {a.inputs[0], a.inputs[1], b.inputs[1]})
      options.keep.insert(graph.value(id).name);
    const ir::Node* mask = producer(graph, b.inputs[0]);
    if (mask && mask->op == ir::Op::key_mask)
      options.keep.insert(graph.value(mask->inputs[1]).name);
  }
  std::vector<AttentionOrder> orders;
  for (const auto& [qk, sv] : found) {
    AttentionOrder o;
    o.qk = graph.nodes.at(static_cast<size_t>(qk)).name;
    o.sv = graph.nodes.at(static_cast<size_t>(sv)).name;
    orders.push_back(o);
  }
  for (const ir::Inputs& in : observations) {
    const ir::RunResult r = ir::run(graph, in, options);
    for (size_t n = 0; n < found.size(); ++n) {
      const ir::Node& a = graph.nodes.at(static_cast<size_t>(found[n].first));
      const ir::Node& b = graph.nodes.at(static_cast<size_t>(found[n].second));
      const ir::Value &q = graph.value(a.inputs[0]), &k = graph.value(a.inputs[1]),
                      &v = graph.value(b.inputs[1]);
      const ir::Node* m = producer(graph, b.inputs[0]);
      const ir::Trace* mask = m && m->op == ir::Op::key_mask
                                  ? &r.values.at(graph.value(m->inputs[1]).name) : nullptr;
      const auto heads = a.attrs.get_int("heads");
      const auto nq = static_cast<double>(q.shape[0]), nk = static_cast<double>(k.shape[0]);
      const auto c_k = static_cast<double>(k.shape[1] / heads);
      const auto c_v = static_cast<double>(v.shape[1] / heads);
      const double eq = events(q, r.values.at(q.name), nullptr);
      const double ek = events(k, r.values.at(k.name), mask);
      const double ev = events(v, r.values.at(v.name), mask);
      orders[n].qk_first_ac += eq * nk + events(v, r.values.at(v.name), nullptr) * nq;
      orders[n].kv_first_ac += std::min(ek * c_v, ev * c_k) + eq * c_v;
    }
  }
  for (AttentionOrder& o : orders) o.kv_first = o.kv_first_ac < o.qk_first_ac;
  return orders;
}

ir::Graph reassociate_attention(ir::Graph graph) { return graph; }

}  // namespace passes
