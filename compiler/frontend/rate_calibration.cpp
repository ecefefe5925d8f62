#include "compiler/frontend/rate_calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "compiler/frontend/neuron_events.h"
#include "compiler/frontend/routed_product.h"
#include "ir/cost.h"
#include "ir/kernels/attention.h"
#include "ir/kernels/neurons.h"
#include "ir/kernels/parallel.h"

namespace frontend {
namespace {

using ir::Graph;
using ir::Node;
using ir::Op;
using ir::Trace;
using ir::ValueId;

constexpr double kDefaultTarget = 0.10;
constexpr double kDenseAttentionTarget = 0.25;
// Runs f(i) for i in [0, count) on every core. The calibration's runs are independent (each has
// its own interpreter and scratch state), and what they return are event and capacity counts,
// whole numbers that sum exactly in any order; kernels inside run on the calling thread.
template <class F>
void for_each_run(size_t count, const F& f) {
  ir::kernels::parallel_tasks(static_cast<int64_t>(count), 1e12, ir::kernels::parallel_workers(),
                              [&](int64_t i, int) { f(static_cast<size_t>(i)); });
}

// A value population driven harder than this to make its attention output fire would be
// saturated itself: its gain stops there.
constexpr double kValueRateCap = 0.35;
// ...and never below this, where a sum over many WTA winners would want it silent.
constexpr double kValueRateFloor = 0.025;

int consumers(const Graph& g, ValueId v) {
  int n = 0;
  for (const Node& node : g.nodes)
    n += static_cast<int>(std::count(node.inputs.begin(), node.inputs.end(), v));
  return n;
}

const Node& producer(const Graph& g, ValueId v) {
  return g.nodes.at(static_cast<size_t>(g.value(v).producer_node));
}

// The weights a gain on `u` can be folded into: the adjustable node and the values from its
// output to u (through orthogonal transforms, which are linear), each used only on that path.
struct Chain {
  int32_t adjustable = -1;
  std::vector<ValueId> values;  // the adjustable node's output first, u last
  // The weights are shared with an earlier node (the other SVE view).
  bool shared = false;
};

bool params_shared_with_earlier_node(const Graph& g, int32_t index) {
  const Node& node = g.nodes[static_cast<size_t>(index)];
  for (int32_t i = 0; i < index; ++i)
    for (const auto& [role, key] : g.nodes[static_cast<size_t>(i)].params)
      for (const auto& [r2, k2] : node.params)
        if (key == k2) return true;
  return false;
}

std::optional<Chain> adjustable_chain(const Graph& g, ValueId u) {
  Chain chain;
  ValueId v = u;
  for (;;) {
    if (g.value(v).producer_node < 0 || consumers(g, v) != 1) return std::nullopt;
    const Node& p = producer(g, v);
    chain.values.insert(chain.values.begin(), v);
    if (p.op == Op::batchnorm || p.op == Op::rmsnorm || p.op == Op::layernorm ||
        p.op == Op::linear) {
      chain.adjustable = g.value(v).producer_node;
      chain.shared = params_shared_with_earlier_node(g, chain.adjustable);
      return chain;
    }
    if (p.op != Op::orthogonal) return std::nullopt;
    v = p.inputs[0];
  }
}

// The neuron `node` run on gain x input (float64), as in docs/ir.md; returns its output and
// adds its events and event capacity (neurons x steps) to the counters.
Trace simulate_neuron(const Graph& g, const Node& node, const Trace& input, double gain,
                      double& events, double& capacity) {
  Trace out;
  out.shape = input.shape;
  const auto n = static_cast<int64_t>(ir::numel(input.shape));
  std::vector<double> x(static_cast<size_t>(n));
  if (node.op == Op::lif) {
    const ir::kernels::LifParams<double> p = ir::kernels::lif_params(node.attrs);
    out.timing = ir::Timing::timed;
    std::vector<double> v(static_cast<size_t>(n), p.v_reset);
    for (int64_t t = 0; t < g.timesteps; ++t) {
      const std::vector<double>& in = input.at(t);
      for (int64_t i = 0; i < n; ++i) x[static_cast<size_t>(i)] = gain * in[static_cast<size_t>(i)];
      std::vector<double> s(static_cast<size_t>(n));
      events += static_cast<double>(ir::kernels::lif_step(p, x.data(), n, v.data(), s.data()));
      out.steps.push_back(std::move(s));
    }
    capacity += static_cast<double>(n * g.timesteps);
  } else {
    const int64_t D = node.attrs.get_int("D");
    const double norm = node.attrs.get_float("norm", static_cast<double>(D));
    out.timing = input.timing;
    for (const std::vector<double>& in : input.steps) {
      for (int64_t i = 0; i < n; ++i) x[static_cast<size_t>(i)] = gain * in[static_cast<size_t>(i)];
      std::vector<double> y(static_cast<size_t>(n));
      int64_t nonzero = 0;
      events += static_cast<double>(ir::kernels::multispike(x.data(), n, D, norm, y.data(), nonzero));
      out.steps.push_back(std::move(y));
      capacity += static_cast<double>(n * D);
    }
  }
  return out;
}

// The gain in [1e-3, 1e3] whose rate is closest to `target`, by bisection on log(gain); `rate`
// must grow with the gain.
template <class RateOf>
double solve_gain(RateOf rate, double target) {
  double lo = std::log(1e-3), hi = std::log(1e3);
  if (rate(std::exp(hi)) < target) return std::exp(hi);
  if (rate(std::exp(lo)) > target) return std::exp(lo);
  for (int i = 0; i < 16; ++i) {
    const double mid = 0.5 * (lo + hi);
    (rate(std::exp(mid)) < target ? lo : hi) = mid;
  }
  return std::exp(0.5 * (lo + hi));
}

void scale_params(Graph& g, const Node& node, double gain) {
  for (const auto& [role, key] : node.params) {
    if (role == "running_mean" || role == "running_var") continue;
    for (double& v : g.params.at(key).data) v = static_cast<double>(static_cast<float>(v * gain));
  }
}

void scale_trace(Trace& t, double gain) {
  for (auto& step : t.steps)
    for (double& v : step) v *= gain;
}



// S V per head for the sv_matmul node, in float64.
Trace recompute_sv(const Graph& g, const Node& sv, const Trace& s, const Trace& v) {
  const ir::Shape& s_shape = g.value(sv.inputs[0]).shape;  // [h, Nq, Nk]
  const ir::Shape& v_shape = g.value(sv.inputs[1]).shape;  // [Nk, h c]
  const int64_t heads = s_shape[0], nq = s_shape[1], nk = s_shape[2];
  const int64_t c = v_shape[1] / heads;
  Trace out;
  out.shape = {nq, v_shape[1]};
  out.timing = (s.timing == ir::Timing::timed || v.timing == ir::Timing::timed)
                   ? ir::Timing::timed : ir::Timing::fixed;
  const int64_t steps = out.timing == ir::Timing::timed ? g.timesteps : 1;
  for (int64_t t = 0; t < steps; ++t) {
    std::vector<double> y(static_cast<size_t>(nq * v_shape[1]));
    ir::kernels::sv_matmul(s.at(t).data(), v.at(t).data(), heads, nq, nk, c,
                           sv.attrs.get_float("factor", 1.0), y.data());
    out.steps.push_back(std::move(y));
  }
  return out;
}

// A reshape or 2-D transpose node applied to a trace.
Trace relayout(const Graph& g, const Node& op, Trace in) {
  Trace out;
  out.shape = g.value(op.outputs[0]).shape;
  out.timing = in.timing;
  if (op.op == Op::reshape) {
    out.steps = std::move(in.steps);
    return out;
  }
  const int64_t rows = in.shape[0], cols = in.shape[1];
  for (const auto& step : in.steps) {
    std::vector<double> t(step.size());
    for (int64_t i = 0; i < rows; ++i)
      for (int64_t j = 0; j < cols; ++j)
        t[static_cast<size_t>(j * rows + i)] = step[static_cast<size_t>(i * cols + j)];
    out.steps.push_back(std::move(t));
  }
  return out;
}

double rate_of(double events, double capacity) { return capacity > 0 ? events / capacity : 0; }

}  // namespace

double target_rate(const Graph& g, int32_t index) {
  // Queries and keys of softmax-free attention without a WTA (SIE): a score matrix of sparse
  // random q and k is nearly empty, so they fire denser.
  const ValueId out = g.nodes[static_cast<size_t>(index)].outputs[0];
  for (const Node& qk : g.nodes) {
    if (qk.op != Op::qk_matmul) continue;
    if (std::find(qk.inputs.begin(), qk.inputs.end(), out) == qk.inputs.end()) continue;
    for (const Node& user : g.nodes)
      if (user.op == Op::key_mask && user.inputs[0] == qk.outputs[0]) return kDenseAttentionTarget;
  }
  return kDefaultTarget;
}

namespace {

// How a gain reaches a neuron's input: straight through the weights before it, or, where the
// input is an attention product S V, through the value neuron's weights.
struct Plan {
  int32_t neuron = -1;
  Chain chain;
  bool routed = false;
  std::vector<const Node*> layout;    // S V's output -> the neuron's input (reshape, transpose)
  std::vector<const Node*> v_layout;  // value neuron's output -> V
  const Node* sv = nullptr;
  const Node* v_neuron = nullptr;
};

// Follows reshape / 2-D transpose nodes back from `v` (each value used once) until `stop`
// accepts a producer; returns that producer's output and the layout nodes in forward order.
template <class Stop>
std::optional<ValueId> through_layout(const Graph& g, ValueId v, std::vector<const Node*>& layout,
                                      Stop stop) {
  for (;;) {
    if (g.value(v).producer_node < 0 || consumers(g, v) != 1) return std::nullopt;
    const Node& p = producer(g, v);
    if (stop(p)) return v;
    const bool transpose_2d = p.op == Op::transpose && p.attrs.get_ints("perm").size() == 2;
    if (p.op != Op::reshape && !transpose_2d) return std::nullopt;
    layout.insert(layout.begin(), &p);
    v = p.inputs[0];
  }
}

std::optional<Plan> plan_for(const Graph& g, int32_t index) {
  Plan plan;
  plan.neuron = index;
  const ValueId u = g.nodes[static_cast<size_t>(index)].inputs[0];
  if (auto chain = adjustable_chain(g, u)) {
    plan.chain = *chain;
    return plan;
  }
  auto routed = through_layout(g, u, plan.layout, [](const Node& p) { return p.op == Op::sv_matmul; });
  if (!routed) return std::nullopt;
  plan.routed = true;
  plan.sv = &producer(g, *routed);
  auto v = through_layout(g, plan.sv->inputs[1], plan.v_layout,
                          [](const Node& p) { return ir::is_neuron(p.op); });
  if (!v) return std::nullopt;
  plan.v_neuron = &producer(g, *v);
  auto chain = adjustable_chain(g, plan.v_neuron->inputs[0]);
  if (!chain) return std::nullopt;
  plan.chain = *chain;
  return plan;
}

// The value neuron's spikes at gain `gn`, laid out as V.
Trace value_spikes(const Graph& g, const Plan& plan, ir::Interpreter* r, double gn,
                   double& events, double& capacity) {
  Trace spikes = simulate_neuron(g, *plan.v_neuron, r->value(plan.v_neuron->inputs[0]), gn,
                                 events, capacity);
  for (const Node* op : plan.v_layout) spikes = relayout(g, *op, std::move(spikes));
  return spikes;
}

// What the bisection evaluates for one plan on one run: the neuron (and, routed, the value
// neuron and the product S V kept up to date as the value gain moves; routed_product.h).
struct PlanRun {
  NeuronAtGain neuron;
  std::optional<NeuronAtGain> value_neuron;
  std::optional<RoutedProduct> product;  // absent when S V is not exact: then recomputed whole
};

std::vector<PlanRun> plan_runs(const Graph& g, const Plan& plan,
                               const std::vector<ir::Interpreter*>& runs) {
  std::vector<PlanRun> out;
  out.reserve(runs.size());  // the products point at these entries' value neurons
  for (ir::Interpreter* r : runs) {
    out.push_back({NeuronAtGain(g, g.nodes[static_cast<size_t>(plan.neuron)]), std::nullopt,
                   std::nullopt});
    if (!plan.routed) continue;
    PlanRun& pr = out.back();
    pr.value_neuron.emplace(g, *plan.v_neuron);
    pr.product = RoutedProduct::make(g, *plan.sv, r->value(plan.sv->inputs[0]),
                                     *pr.value_neuron, r->value(plan.v_neuron->inputs[0]),
                                     plan.v_layout);
  }
  return out;
}

// The neuron's events and capacity at gain `gn` over the runs. Elementwise neurons fire alike
// on a re-laid-out input, so a routed neuron is measured on S V itself.
void plan_rate(const Graph& g, const Plan& plan, double gn, std::vector<ir::Interpreter*>& runs,
               std::vector<PlanRun>& state, double& events, double& capacity) {
  const Node& neuron = g.nodes[static_cast<size_t>(plan.neuron)];
  std::vector<double> run_events(runs.size(), 0.0), run_capacity(runs.size(), 0.0);
  for_each_run(runs.size(), [&](size_t i) {
    ir::Interpreter* r = runs[i];
    PlanRun& pr = state[i];
    if (!plan.routed) {
      const Trace& input = r->value(neuron.inputs[0]);
      run_events[i] = pr.neuron.events(input, gn);
      run_capacity[i] = pr.neuron.capacity(input);
      return;
    }
    if (pr.product) {
      const Trace& routed = pr.product->at_gain(gn);
      run_events[i] = pr.neuron.events(routed, 1.0);
      run_capacity[i] = pr.neuron.capacity(routed);
      return;
    }
    double v_events = 0, v_capacity = 0;
    const Trace spikes = value_spikes(g, plan, r, gn, v_events, v_capacity);
    simulate_neuron(g, neuron, recompute_sv(g, *plan.sv, r->value(plan.sv->inputs[0]), spikes),
                    1.0, run_events[i], run_capacity[i]);
  });
  for (size_t i = 0; i < runs.size(); ++i) {
    events += run_events[i];
    capacity += run_capacity[i];
  }
}

double value_rate_gain(const Plan& plan, double rate,
                       std::vector<ir::Interpreter*>& runs, const std::vector<PlanRun>& state) {
  return solve_gain(
      [&](double gn) {
        std::vector<double> run_events(runs.size(), 0.0);
        for_each_run(runs.size(), [&](size_t i) {
          run_events[i] = state[i].value_neuron->events(runs[i]->value(plan.v_neuron->inputs[0]), gn);
        });
        double events = 0, capacity = 0;
        for (size_t i = 0; i < runs.size(); ++i) {
          events += run_events[i];
          capacity += state[i].value_neuron->capacity(runs[i]->value(plan.v_neuron->inputs[0]));
        }
        return rate_of(events, capacity);
      },
      rate);
}

bool same_weights(const Graph& g, int32_t a, int32_t b) {
  return g.nodes[static_cast<size_t>(a)].params == g.nodes[static_cast<size_t>(b)].params;
}

}  // namespace

std::set<std::string> values_to_keep(const Graph& g) {
  std::set<std::string> keep;
  for (int32_t i = 0; i < static_cast<int32_t>(g.nodes.size()); ++i) {
    if (!ir::is_neuron(g.nodes[static_cast<size_t>(i)].op)) continue;
    keep.insert(g.value(g.nodes[static_cast<size_t>(i)].inputs[0]).name);
    if (auto plan = plan_for(g, i); plan && plan->routed) {
      keep.insert(g.value(plan->sv->inputs[0]).name);
      keep.insert(g.value(plan->v_neuron->inputs[0]).name);
    }
  }
  return keep;
}

double calibrate_neuron(Graph& g, int32_t index, std::vector<ir::Interpreter*>& runs) {
  const std::optional<Plan> plan = plan_for(g, index);
  // Weights shared with an earlier neuron were calibrated with it (below).
  if (!plan || plan->chain.shared) return 1.0;
  // Weights shared with a later neuron (the other SVE view, whose nodes the builder interleaves
  // with this view's, so its inputs are ready now): both are calibrated together.
  std::vector<Plan> plans{*plan};
  for (int32_t j = index + 1; j < static_cast<int32_t>(g.nodes.size()); ++j) {
    if (!ir::is_neuron(g.nodes[static_cast<size_t>(j)].op)) continue;
    auto other = plan_for(g, j);
    if (!other || other->routed != plan->routed ||
        !same_weights(g, other->chain.adjustable, plan->chain.adjustable))
      continue;
    const ValueId needed = other->routed ? other->v_neuron->inputs[0]
                                         : g.nodes[static_cast<size_t>(j)].inputs[0];
    if (std::all_of(runs.begin(), runs.end(), [&](auto* r) { return r->ready(needed); }) &&
        (!other->routed || std::all_of(runs.begin(), runs.end(), [&](auto* r) {
          return r->ready(other->sv->inputs[0]);
        })))
      plans.push_back(*other);
  }
  const double target = target_rate(g, index);
  // Twin views see different images, and an attention product of three spike populations
  // spreads their rates far apart: the geometric mean of the views' rates meets the target.
  std::vector<std::vector<PlanRun>> state;
  for (const Plan& p : plans) state.push_back(plan_runs(g, p, runs));
  double gain = solve_gain(
      [&](double gn) {
        double log_sum = 0;
        for (size_t i = 0; i < plans.size(); ++i) {
          double events = 0, capacity = 0;
          plan_rate(g, plans[i], gn, runs, state[i], events, capacity);
          log_sum += std::log(std::max(rate_of(events, capacity), 1e-9));
        }
        return std::exp(log_sum / static_cast<double>(plans.size()));
      },
      target);
  if (plan->routed) {
    // Every view's value population stays within [floor, cap].
    double lo = 0, hi = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < plans.size(); ++i) {
      lo = std::max(lo, value_rate_gain(plans[i], kValueRateFloor, runs, state[i]));
      hi = std::min(hi, value_rate_gain(plans[i], kValueRateCap, runs, state[i]));
    }
    gain = std::clamp(gain, std::min(lo, hi), hi);
  }
  // The views' values downstream of the weights were computed with the old weights: scale
  // them, and recompute what a routed neuron reads.
  scale_params(g, g.nodes[static_cast<size_t>(plan->chain.adjustable)], gain);
  // Each run's values alone, so the runs go in parallel.
  for (const Plan& p : plans) {
    for_each_run(runs.size(), [&](size_t i) {
      ir::Interpreter* r = runs[i];
      for (ValueId v : p.chain.values)
        if (r->ready(v)) scale_trace(r->mutable_value(v), gain);
      if (!p.routed) return;
      // The value spikes and S V downstream of the scaled weights, recomputed.
      const ValueId u = g.nodes[static_cast<size_t>(p.neuron)].inputs[0];
      double ignored_events = 0, ignored_capacity = 0;
      const Trace spikes = value_spikes(g, p, r, 1.0, ignored_events, ignored_capacity);
      Trace routed = recompute_sv(g, *p.sv, r->value(p.sv->inputs[0]), spikes);
      for (const Node* op : p.layout) routed = relayout(g, *op, std::move(routed));
      r->mutable_value(u) = std::move(routed);
    });
  }
  return gain;
}

}  // namespace frontend
