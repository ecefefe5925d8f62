#include "compiler/passes/reassociate_attention.h"

#include <cstddef>
#include <functional>
#include <initializer_list>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "compiler/passes/graph_edit.h"
#include "compiler/passes/side_by_side.h"
#include "ir/kernels/node_run.h"
#include "ir/shape_inference.h"

namespace passes {
namespace {

const ir::Node* producer(const ir::Graph& graph, ir::ValueId id) {
  const int32_t p = graph.value(id).producer_node;
  return p < 0 ? nullptr : &graph.nodes.at(static_cast<size_t>(p));
}

// The key_mask node between the two products, or nullptr.
const ir::Node* mask_of(const ir::Graph& graph, const ir::Node& sv) {
  const ir::Node* m = producer(graph, sv.inputs.at(0));
  return m && m->op == ir::Op::key_mask ? m : nullptr;
}

bool carries_events(const ir::Graph& graph, ir::ValueId id) {
  return ir::kernels::carries_events(graph.value(id).domain);
}

// events(x) of one execution as the interpreter counts it (Σ x / unit), over the keys (rows of
// x) whose mask entry is not 0 when a mask array is given.
double events(const ir::Value& value, const std::vector<double>& x,
              const std::vector<double>* mask) {
  if (!mask) return ir::kernels::events(value, x);
  const auto width = static_cast<size_t>(value.shape.back());
  std::vector<double> valid;
  for (size_t b = 0; b < mask->size(); ++b) {
    if ((*mask)[b] == 0.0) continue;
    const auto row = x.begin() + static_cast<std::ptrdiff_t>(b * width);
    valid.insert(valid.end(), row, row + static_cast<std::ptrdiff_t>(width));
  }
  return ir::kernels::events(value, valid);
}

// T when any of `ids` is timed (the product over them executes every step), else 1.
int64_t executions_over(const ir::Graph& graph, std::initializer_list<ir::ValueId> ids) {
  for (ir::ValueId id : ids)
    if (id >= 0 && graph.value(id).timing == ir::Timing::timed) return graph.timesteps;
  return 1;
}

// "sie.layer.0.attention.qk" -> "sie.layer.0.attention.kv", made unique among the values.
std::string kv_name(const ir::Graph& graph, const ir::Node& qk) {
  const std::string suffix = ".qk";
  std::string name = qk.name.size() > suffix.size() &&
                             qk.name.compare(qk.name.size() - suffix.size(), suffix.size(),
                                             suffix) == 0
                         ? qk.name.substr(0, qk.name.size() - suffix.size()) + ".kv"
                         : qk.name + ".kv";
  while (graph.find_value(name) >= 0) name += "_";
  return name;
}

}  // namespace

std::vector<std::pair<int32_t, int32_t>> reassociable_attentions(const ir::Graph& graph) {
  const std::vector<int> uses = use_counts(graph);
  std::vector<std::pair<int32_t, int32_t>> found;
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const ir::Node& sv = graph.nodes[i];
    if (sv.op != ir::Op::sv_matmul || sv.attrs.get_bool("fixed_point", false)) continue;
    ir::ValueId scores = sv.inputs.at(0);
    const ir::Node* p = producer(graph, scores);
    if (p && p->op == ir::Op::key_mask) {
      if (uses.at(static_cast<size_t>(scores)) != 1) continue;
      scores = p->inputs.at(0);
      p = producer(graph, scores);
    }
    // A wta_topk producer (or anything but the product itself) stops the match.
    if (!p || p->op != ir::Op::qk_matmul || uses.at(static_cast<size_t>(scores)) != 1) continue;
    // Real operands would make the orders differ in rounding and cost MACs either way.
    if (!carries_events(graph, p->inputs.at(0)) || !carries_events(graph, p->inputs.at(1)) ||
        !carries_events(graph, sv.inputs.at(1)))
      continue;
    found.emplace_back(graph.value(scores).producer_node, static_cast<int32_t>(i));
  }
  return found;
}

std::vector<AttentionOrder> choose_attention_order(const ir::Graph& graph,
                                                   const std::vector<ir::Inputs>& observations,
                                                   RealRanges* ranges) {
  const auto found = reassociable_attentions(graph);
  std::vector<AttentionOrder> orders;
  if (found.empty()) return orders;
  ir::RunOptions options;
  options.precision = ir::Precision::f64;
  for (const auto& [qk, sv] : found) {
    const ir::Node& a = graph.nodes.at(static_cast<size_t>(qk));
    const ir::Node& b = graph.nodes.at(static_cast<size_t>(sv));
    for (ir::ValueId id : {a.inputs[0], a.inputs[1], b.inputs[1]})
      options.keep.insert(graph.value(id).name);
    if (const ir::Node* mask = mask_of(graph, b))
      options.keep.insert(graph.value(mask->inputs[1]).name);
    AttentionOrder o;
    o.qk = a.name;
    o.sv = b.name;
    orders.push_back(o);
  }
  // One run per observation, side by side; the counts are summed in observation order below.
  std::vector<ir::RunResult> runs(observations.size());
  std::vector<RealRanges> parts(ranges ? observations.size() : 0);
  std::vector<std::function<void()>> tasks;
  for (size_t i = 0; i < observations.size(); ++i)
    tasks.push_back([&, i] {
      runs[i] = run_recording_ranges(graph, observations[i], options, ranges ? &parts[i] : nullptr);
    });
  run_side_by_side(tasks);
  for (const RealRanges& part : parts) merge_ranges(*ranges, part);
  for (const ir::RunResult& r : runs) {
    for (size_t n = 0; n < found.size(); ++n) {
      const ir::Node& a = graph.nodes.at(static_cast<size_t>(found[n].first));
      const ir::Node& b = graph.nodes.at(static_cast<size_t>(found[n].second));
      const ir::Value &q = graph.value(a.inputs[0]), &k = graph.value(a.inputs[1]),
                      &v = graph.value(b.inputs[1]);
      const ir::Node* m = mask_of(graph, b);
      const ir::ValueId mask_id = m ? m->inputs[1] : -1;
      const ir::Trace* mask = m ? &r.values.at(graph.value(mask_id).name) : nullptr;
      const ir::Trace &qt = r.values.at(q.name), &kt = r.values.at(k.name),
                      &vt = r.values.at(v.name);
      const auto heads = a.attrs.get_int("heads");
      const auto nq = static_cast<double>(q.shape[0]), nk = static_cast<double>(k.shape[0]);
      const auto c_v = static_cast<double>(v.shape[1] / heads);
      // Each product executes T times when any operand is timed, else once.
      const int64_t qk_runs = executions_over(graph, {a.inputs[0], a.inputs[1]});
      const int64_t sv_runs =
          executions_over(graph, {a.inputs[0], a.inputs[1], mask_id, b.inputs[1]});
      const int64_t kv_runs = executions_over(graph, {a.inputs[1], b.inputs[1], mask_id});
      const int64_t q_kv_runs =
          executions_over(graph, {a.inputs[0], a.inputs[1], b.inputs[1], mask_id});
      AttentionOrder& o = orders[n];
      for (int64_t t = 0; t < qk_runs; ++t) o.qk_first_ac += events(q, qt.at(t), nullptr) * nk;
      for (int64_t t = 0; t < sv_runs; ++t) o.qk_first_ac += events(v, vt.at(t), nullptr) * nq;
      for (int64_t t = 0; t < kv_runs; ++t)
        o.kv_first_ac += events(k, kt.at(t), mask ? &mask->at(t) : nullptr) * c_v;
      for (int64_t t = 0; t < q_kv_runs; ++t) o.kv_first_ac += events(q, qt.at(t), nullptr) * c_v;
    }
  }
  for (AttentionOrder& o : orders) o.kv_first = o.kv_first_ac < o.qk_first_ac;
  return orders;
}

ir::Graph apply_attention_orders(ir::Graph graph, const std::vector<AttentionOrder>& orders) {
  std::set<std::string> kv_first;
  for (const AttentionOrder& o : orders)
    if (o.kv_first) kv_first.insert(o.sv);
  // What each rewritten chain reads, by its sv node, taken before the node list is rebuilt.
  struct Chain {
    ir::ValueId q = -1, k = -1, mask = -1;
    int64_t heads = 1;
    std::string kv_name;
  };
  std::map<int32_t, Chain> chains;
  std::vector<bool> dropped(graph.nodes.size(), false);  // the rewritten chains' qk and mask
  for (const auto& [qk, sv] : reassociable_attentions(graph)) {
    const ir::Node& b = graph.nodes.at(static_cast<size_t>(sv));
    if (!kv_first.count(b.name)) continue;
    const ir::Node& a = graph.nodes.at(static_cast<size_t>(qk));
    Chain c{a.inputs.at(0), a.inputs.at(1), -1, a.attrs.get_int("heads"), kv_name(graph, a)};
    for (const auto& [other_sv, other] : chains)  // two chains of one qk name stay distinct
      if (other.kv_name == c.kv_name) c.kv_name += "_" + std::to_string(sv);
    dropped.at(static_cast<size_t>(qk)) = true;
    if (const ir::Node* m = mask_of(graph, b)) {
      c.mask = m->inputs.at(1);
      dropped.at(static_cast<size_t>(graph.value(b.inputs.at(0)).producer_node)) = true;
    }
    chains.emplace(sv, std::move(c));
  }
  if (chains.empty()) return graph;

  std::vector<ir::Node> old = std::move(graph.nodes);
  graph.nodes.clear();
  std::vector<bool> keep;
  // infer_output reads only values, so the new nodes are inferred against the graph as it
  // grows; producers are renumbered once the node list is complete.
  for (size_t i = 0; i < old.size(); ++i) {
    auto chain = chains.find(static_cast<int32_t>(i));
    if (chain == chains.end()) {
      graph.nodes.push_back(std::move(old[i]));
      keep.push_back(!dropped[i]);
      continue;
    }
    const Chain& c = chain->second;
    const ir::Node& sv = old[i];

    ir::Node kv;
    kv.op = ir::Op::kv_matmul;
    kv.name = c.kv_name;
    kv.module = sv.module;
    kv.inputs = {c.k, sv.inputs.at(1)};
    if (c.mask >= 0) kv.inputs.push_back(c.mask);
    kv.attrs.set("heads", c.heads);
    const ir::InferredValue kv_type = ir::infer_output(graph, kv);
    ir::Value kv_value;
    kv_value.name = kv.name;
    kv_value.shape = kv_type.shape;
    kv_value.domain = kv_type.domain;
    kv_value.timing = kv_type.timing;
    kv_value.unit = kv_type.unit;
    kv.outputs = {graph.add_value(std::move(kv_value))};

    ir::Node q_kv;
    q_kv.op = ir::Op::q_kv_matmul;
    q_kv.name = sv.name;
    q_kv.module = sv.module;
    q_kv.inputs = {c.q, kv.outputs[0]};
    q_kv.outputs = sv.outputs;
    q_kv.attrs.set("heads", sv.attrs.get_int("heads"));
    if (sv.attrs.has("factor")) q_kv.attrs.set("factor", sv.attrs.get_float("factor"));
    graph.nodes.push_back(std::move(kv));
    keep.push_back(true);
    // Same shape, domain and timing as the sv_matmul's; the unit is the same product of units
    // taken in another order.
    graph.value(q_kv.outputs.at(0)).unit = ir::infer_output(graph, q_kv).unit;
    graph.nodes.push_back(std::move(q_kv));
    keep.push_back(true);
  }
  for (ir::Value& v : graph.values) v.producer_node = -1;
  for (size_t i = 0; i < graph.nodes.size(); ++i)
    for (ir::ValueId o : graph.nodes[i].outputs)
      graph.value(o).producer_node = static_cast<int32_t>(i);
  return without_nodes(std::move(graph), keep);
}

std::vector<std::string> attention_order_notes(const std::vector<AttentionOrder>& orders,
                                               size_t observations) {
  std::vector<std::string> notes;
  for (const AttentionOrder& o : orders)
    notes.push_back(o.kv_first
                        ? fmt::format("{}: rewritten to Q (KᵀV), {:.4g} ACs instead of {:.4g} "
                                      "for (QKᵀ) V over {} observation(s)",
                                      o.sv, o.kv_first_ac, o.qk_first_ac, observations)
                        : fmt::format("{}: kept (QKᵀ) V, {:.4g} ACs (Q (KᵀV) would take {:.4g}) "
                                      "over {} observation(s)",
                                      o.sv, o.qk_first_ac, o.kv_first_ac, observations));
  return notes;
}

ir::Graph reassociate_attention(ir::Graph graph, const std::vector<ir::Inputs>& observations,
                                std::vector<std::string>* notes, RealRanges* ranges) {
  const auto say = [notes](std::string note) {
    if (notes) notes->push_back(std::move(note));
  };
  if (reassociable_attentions(graph).empty()) return graph;
  if (observations.empty()) {
    say("no calibration observations: every attention keeps (QKᵀ) V");
    return graph;
  }
  for (ir::ValueId id : graph.inputs) {
    const std::string& name = graph.value(id).name;
    for (const ir::Inputs& in : observations)
      if (!in.count(name)) {
        say("the calibration observations do not bind input '" + name +
            "': every attention keeps (QKᵀ) V");
        return graph;
      }
  }
  const std::vector<AttentionOrder> orders = choose_attention_order(graph, observations, ranges);
  for (std::string& note : attention_order_notes(orders, observations.size())) say(std::move(note));
  return apply_attention_orders(std::move(graph), orders);
}

}  // namespace passes
