// The NIR neurons and Delay (docs/nir.md, "Neurons"): forward Euler with step dt, h = dt/tau,
//   LIF     v_t = v + h (v_leak - v + r x_t)
//   CubaLIF i_t = i + h_syn (-i + w_in x_t);  v_t = v + h_mem (v_leak - v + r i_t)
//   IF      v_t = v + dt r x_t;  I, LI, CubaLI: the same without spikes;  Threshold z = x > theta
// all become one cuba_lif (docs/ir.md) whose state is NIR's divided by the input gain g
// (h r for LIF/LI, dt r for IF/I, h_mem r h_syn w_in for CubaLIF/CubaLI, 1 for Threshold):
//   i'_t = (1 - h_syn) i' + u_t,  v'_t = (1 - h_mem) v' + i'_t + h_mem v_leak / g,
// so the membrane integrates its input as given; threshold and reset are divided by g too, and
// a non-spiking neuron's output v = g v' is scaled back.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "compiler/frontend/nir_lowering.h"
#include "ir/error.h"

namespace frontend::nir {
namespace {

struct Kind {
  bool spiking = false;
  bool synaptic = false;  // has the current state i (CubaLIF, CubaLI)
  bool leaky = false;     // has tau (LIF, LI, CubaLIF, CubaLI)
  bool integrates = true; // false for Threshold
};

Kind kind_of(const std::string& type) {
  Kind k;
  k.spiking = type == "LIF" || type == "CubaLIF" || type == "IF" || type == "Threshold";
  k.synaptic = type == "CubaLIF" || type == "CubaLI";
  k.leaky = type == "LIF" || type == "LI" || k.synaptic;
  k.integrates = type != "Threshold";
  return k;
}

// h = dt / tau per neuron, refusing tau <= 0 and dt/tau > 1 (forward Euler is then unstable:
// the decay 1 - h turns negative).
ir::Tensor step_ratio(Lowering& l, const std::string& key, const ir::Shape& shape) {
  ir::Tensor tau = l.per_element(key, shape);
  const double dt = l.dt();
  double smallest = tau.data.at(0);
  for (double t : tau.data) {
    if (t <= 0) l.fail("parameter '" + key + "' holds " + num(t) + "; a time constant must be > 0");
    smallest = std::min(smallest, t);
  }
  if (dt > smallest)
    l.fail("dt/" + key + " = " + num(dt / smallest) + " > 1 (dt = " + num(dt) + " s, smallest " +
           key + " = " + num(smallest) +
           " s): forward Euler is unstable there; the largest dt allowed is " + num(smallest) +
           " s: pass --dt " + num(smallest) + " or smaller");
  for (double& t : tau.data) t = dt / t;
  return tau;
}

ir::Tensor positive_gain(Lowering& l, const std::string& key, const ir::Shape& shape) {
  ir::Tensor g = l.per_element(key, shape);
  for (double x : g.data)
    if (x <= 0)
      l.fail("parameter '" + key + "' holds " + num(x) +
             "; neurotile needs a gain > 0 (it divides the gain out of the state)");
  return g;
}

ir::Tensor map2(const ir::Tensor& a, const ir::Tensor& b, double (*f)(double, double)) {
  ir::Tensor out = a;
  for (size_t i = 0; i < out.data.size(); ++i) out.data[i] = f(a.data[i], b.data[i]);
  return out;
}
double times(double a, double b) { return a * b; }
double over(double a, double b) { return a / b; }

// The names of the membrane time constant and of the threshold, which differ by kind.
const char* tau_key(const Kind& k) { return k.synaptic ? "tau_mem" : "tau"; }
const char* threshold_key(const Kind& k) { return k.integrates ? "v_threshold" : "threshold"; }

// The parameters a neuron of kind `k` reads per neuron, in the order the lowering reads them.
std::vector<std::string> per_neuron_keys(const Lowering& l, const Kind& k) {
  std::vector<std::string> keys;
  if (k.integrates) {
    keys.push_back("r");
    if (k.leaky) {
      keys.push_back(tau_key(k));
      keys.push_back("v_leak");
      if (k.synaptic) keys.insert(keys.end(), {"tau_syn", "w_in"});
    }
  }
  if (k.spiking) {
    keys.push_back(threshold_key(k));
    if (l.has("v_reset")) keys.push_back("v_reset");
  }
  return keys;
}

ir::ValueId neuron(Lowering& l) {
  const Kind k = kind_of(l.node().type);
  ir::ValueId x = l.input();
  const ir::Shape shape = l.shape(x);
  const int64_t n = ir::numel(shape);
  // Every parameter is checked against the neurons before a tensor of every neuron is made: a
  // file of a few KiB can declare 2^27 neurons (the nir fuzz target's [4, 4, 8 355 844] with an
  // `r` of [4, 4, 4] made 5 GB of such tensors before the shape of `r` was refused).
  for (const std::string& key : per_neuron_keys(l, k)) l.check_per_element(key, shape);
  ir::Tensor ones = ir::make_tensor(shape, 1.0, ir::DType::f64);
  ir::Tensor alpha_mem = ones, gain = ones, bias = ir::make_tensor(shape, 0.0, ir::DType::f64);
  std::optional<ir::Tensor> alpha_syn;
  if (!k.integrates) {
    alpha_mem = ir::make_tensor(shape, 0.0, ir::DType::f64);
  } else {
    const ir::Tensor r = positive_gain(l, "r", shape);
    if (k.leaky) {
      const ir::Tensor h = step_ratio(l, tau_key(k), shape);
      const ir::Tensor v_leak = l.per_element("v_leak", shape);
      gain = map2(h, r, times);
      if (k.synaptic) {
        const ir::Tensor hs = step_ratio(l, "tau_syn", shape);
        gain = map2(map2(gain, hs, times), positive_gain(l, "w_in", shape), times);
        alpha_syn = hs;
        for (double& a : alpha_syn->data) a = 1.0 - a;
      }
      for (size_t i = 0; i < bias.data.size(); ++i) {
        alpha_mem.data[i] = 1.0 - h.data[i];
        bias.data[i] = h.data[i] * v_leak.data[i] / gain.data[i];
      }
    } else {
      gain = r;
      for (double& g : gain.data) g *= l.dt();
    }
  }
  ir::Attrs attrs;
  attrs.set("spiking", k.spiking);
  std::map<std::string, std::string> params;
  const std::string& name = l.node().name;
  if (k.spiking) {
    const ir::Tensor theta = l.per_element(threshold_key(k), shape);
    params["v_threshold"] = l.param("v_threshold", map2(theta, gain, over));
    if (l.has("v_reset"))
      params["v_reset"] = l.param("v_reset", map2(l.per_element("v_reset", shape), gain, over));
  }
  if (l.node().recurrent) {
    // The Affine/Linear of the loop: its weight feeds z_{t-1} back, its bias joins the input.
    const FlatNode& loop = l.flat().nodes[*l.node().recurrent];
    const Node& aff = *loop.node;
    auto w = aff.params.find("weight");
    if (w == aff.params.end() || w->second.text || w->second.tensor.shape != ir::Shape{n, n})
      throw ir::Error(node_text(loop.name, loop.type) + "the recurrent weight of '" + name +
                      "' must be numeric [" + std::to_string(n) + ", " + std::to_string(n) +
                      "] (its " + std::to_string(n) + " neurons feed back to themselves)");
    for (double v : w->second.tensor.data)
      if (!std::isfinite(v))
        throw ir::Error(node_text(loop.name, loop.type) + "parameter 'weight' has the "
                        "non-finite value " + num(v));
    params["recurrent_weight"] = l.store(loop.name + ".weight", w->second.tensor);
    if (loop.type == "Affine") {
      auto b = aff.params.find("bias");
      if (b == aff.params.end() || b->second.text || b->second.tensor.numel() != n)
        throw ir::Error(node_text(loop.name, loop.type) + "parameter 'bias' must hold " +
                        std::to_string(n) + " numbers, one per neuron of '" + name + "'");
      for (double v : b->second.tensor.data)
        if (!std::isfinite(v))
          throw ir::Error(node_text(loop.name, loop.type) + "parameter 'bias' has the "
                          "non-finite value " + num(v));
      ir::Tensor lb = b->second.tensor;
      lb.shape = shape;
      if (!k.synaptic) {
        for (size_t i = 0; i < bias.data.size(); ++i) bias.data[i] += lb.data[i];
      } else {
        // Into the current: a constant added to the input.
        ir::Attrs c;
        const ir::ValueId b_value = l.emit(ir::Op::constant, {}, std::move(c),
                                           {{"value", l.store(loop.name + ".bias", lb)}},
                                           loop.name + ".bias");
        x = l.emit(ir::Op::add, {x, b_value}, {}, {}, name + ".with_bias");
      }
    }
  }
  params["alpha_mem"] = l.param("alpha_mem", alpha_mem);
  if (alpha_syn) params["alpha_syn"] = l.param("alpha_syn", *alpha_syn);
  bool any_bias = false;
  for (double b : bias.data) any_bias = any_bias || b != 0.0;
  if (any_bias) params["bias"] = l.param("bias", bias);
  const std::string state_name = k.spiking ? name : name + ".state";
  const ir::ValueId y = l.emit(ir::Op::cuba_lif, {x}, std::move(attrs), std::move(params),
                               state_name);
  if (k.spiking) return y;
  const ir::ValueId v = l.scale_each(y, gain, name);
  return v == y ? l.reshape(y, shape, name) : v;
}

// y_t = x_{t-d}, d = delay / dt steps per element.
ir::ValueId delay(Lowering& l) {
  const ir::ValueId x = l.input();
  const ir::Shape shape = l.shape(x);
  ir::Tensor steps = l.per_element("delay", shape);
  const double dt = l.dt();
  bool any = false, all = true;
  for (double& d : steps.data) {
    const double s = d / dt, whole = std::round(s);
    if (std::abs(s - whole) > 1e-6)
      l.fail("delay " + num(d) + " s is " + num(s) + " steps of dt = " + num(dt) +
             " s, not a whole number (within 1e-6); choose a dt that divides every delay");
    if (whole < 0) l.fail("delay " + num(d) + " s is negative");
    d = whole;
    any = any || whole > 0;
    all = all && whole > 0;
  }
  if (!any) return l.reshape(x, shape, l.node().name);
  if (!all)
    l.fail("some elements have delay 0 and others not; neurotile's delay takes at least one "
           "step per element (split the node, or give every element a delay)");
  return l.emit(ir::Op::delay, {x}, {}, {{"steps", l.param("steps", std::move(steps))}},
                l.node().name);
}

}  // namespace

bool is_neuron_type(const std::string& type) {
  return type == "Threshold" || type == "IF" || type == "I" || type == "LIF" || type == "LI" ||
         type == "CubaLIF" || type == "CubaLI" || type == "Delay";
}

ir::ValueId lower_neuron(Lowering& l) {
  if (l.node().type == "Delay") return delay(l);
  return neuron(l);
}

}  // namespace frontend::nir
