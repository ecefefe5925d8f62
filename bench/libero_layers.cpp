#include "bench/libero_layers.h"

#include <random>
#include <utility>
#include <vector>

#include "compiler/passes/quantize.h"

namespace bench {
namespace {

constexpr int64_t kD = 4;         // libero's SVE multispike levels (models/libero.json sve.D)
constexpr int64_t kSteps = 4;     // libero's T

ir::ValueId add(ir::Graph& g, ir::Op op, const std::string& name, std::vector<ir::ValueId> in,
                ir::Shape shape, ir::Domain domain, ir::Timing timing, double unit,
                ir::Attrs attrs = {}, std::map<std::string, std::string> params = {}) {
  ir::Value v;
  v.name = name;
  v.shape = std::move(shape);
  v.domain = domain;
  v.timing = timing;
  v.unit = unit;
  const ir::ValueId id = g.add_value(std::move(v));
  ir::Node n;
  n.op = op;
  n.name = name;
  n.inputs = std::move(in);
  n.outputs = {id};
  n.attrs = std::move(attrs);
  n.params = std::move(params);
  n.module = "bench";
  g.add_node(std::move(n));
  return id;
}

ir::Tensor uniform(ir::Shape shape, double lo, double hi, uint32_t seed) {
  ir::Tensor t;
  t.shape = std::move(shape);
  t.data.resize(static_cast<size_t>(ir::numel(t.shape)));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> dist(lo, hi);
  for (double& v : t.data) v = dist(rng);
  return t;
}

// Normal inputs of the neurons: N(mean, 1.2), the mean chosen so the neuron fires at about the
// layer's rate (a multispike of N(0.25, 1.2) at 0.150 per level, a LIF integrating N(0.15, 1.2)
// for T = 4 steps at 0.128 per step).
ir::Tensor normal(ir::Shape shape, double mean, uint32_t seed) {
  ir::Tensor t;
  t.shape = std::move(shape);
  t.data.resize(static_cast<size_t>(ir::numel(t.shape)));
  std::mt19937 rng(seed);
  std::normal_distribution<double> dist(mean, 1.2);
  for (double& v : t.data) v = dist(rng);
  return t;
}

ir::Trace fixed_trace(const ir::Tensor& t) {
  ir::Trace trace;
  trace.shape = t.shape;
  trace.timing = ir::Timing::fixed;
  trace.steps = {t.data};
  return trace;
}

// The graph quantized with the tianjic widths, calibrated on its one input `x`.
SynapticLayer quantized(ir::Graph graph, const ir::Tensor& x) {
  SynapticLayer layer;
  layer.graph = passes::quantize(graph, passes::QuantizeOptions{}, {ir::Inputs{{"x", x}}});
  layer.x = fixed_trace(x);
  return layer;
}

}  // namespace

SynapticLayer conv_layer(const ConvShape& s, double rate) {
  const int64_t out_size = (s.size + 2 * s.padding - s.kernel) / s.stride + 1;
  ir::Graph g;
  g.model = "bench-" + s.name;
  g.timesteps = kSteps;
  const ir::Shape in_shape{s.in, s.size, s.size};
  const ir::ValueId x = add(g, ir::Op::input, "x", {}, in_shape, ir::Domain::real,
                            ir::Timing::fixed, 1.0);
  g.inputs = {x};
  ir::Attrs ms;
  ms.set("D", kD);
  ms.set("norm", static_cast<double>(kD));
  const ir::ValueId counts = add(g, ir::Op::multispike, "ms", {x}, in_shape, ir::Domain::count,
                                 ir::Timing::fixed, 1.0 / static_cast<double>(kD), ms);
  const int64_t fan_in = s.in / s.groups * s.kernel * s.kernel;
  g.params["conv.weight"] = uniform({s.out, s.in / s.groups, s.kernel, s.kernel}, -1, 1, 12);
  g.params["conv.bias"] = uniform({s.out}, -0.5, 0.5, 13);
  ir::Attrs conv;
  conv.set("stride", s.stride);
  conv.set("padding", s.padding);
  conv.set("groups", s.groups);
  g.outputs = {add(g, ir::Op::conv2d, "conv", {counts}, {s.out, out_size, out_size},
                   ir::Domain::real, ir::Timing::fixed, 1.0, conv,
                   {{"weight", "conv.weight"}, {"bias", "conv.bias"}})};
  SynapticLayer layer = quantized(std::move(g), normal(in_shape, 0.25, 11));
  layer.dense_macs = static_cast<double>(s.out * out_size * out_size * fan_in);
  std::mt19937 rng(14);
  std::binomial_distribution<int64_t> n(kD, rate);
  layer.events.shape = in_shape;
  layer.events.timing = ir::Timing::fixed;
  layer.events.steps.assign(1, std::vector<double>(static_cast<size_t>(ir::numel(in_shape))));
  for (double& v : layer.events.steps[0])
    v = static_cast<double>(n(rng)) / static_cast<double>(kD);
  return layer;
}

SynapticLayer linear_layer(const LinearShape& s, double rate) {
  ir::Graph g;
  g.model = "bench-" + s.name;
  g.timesteps = kSteps;
  const ir::Shape in_shape{s.tokens, s.in};
  const ir::ValueId x = add(g, ir::Op::input, "x", {}, in_shape, ir::Domain::real,
                            ir::Timing::fixed, 1.0);
  g.inputs = {x};
  ir::Attrs lif;  // libero's neuron (models/libero.json neuron)
  lif.set("tau", 2.0);
  lif.set("decay_input", true);
  lif.set("v_threshold", 1.0);
  lif.set("v_reset", 0.0);
  const ir::ValueId spikes = add(g, ir::Op::lif, "sn", {x}, in_shape, ir::Domain::spike,
                                 ir::Timing::timed, 1.0, lif);
  g.params["fc.weight"] = uniform({s.out, s.in}, -1, 1, 22);
  g.params["fc.bias"] = uniform({s.out}, -0.5, 0.5, 23);
  g.outputs = {add(g, ir::Op::linear, "fc", {spikes}, {s.tokens, s.out}, ir::Domain::real,
                   ir::Timing::timed, 1.0, {}, {{"weight", "fc.weight"}, {"bias", "fc.bias"}})};
  SynapticLayer layer = quantized(std::move(g), normal(in_shape, 0.15, 21));
  layer.dense_macs = static_cast<double>(s.tokens * s.in * s.out);
  std::mt19937 rng(24);
  std::bernoulli_distribution fire(rate);
  layer.events.shape = in_shape;
  layer.events.timing = ir::Timing::timed;
  layer.events.steps.assign(static_cast<size_t>(kSteps),
                            std::vector<double>(static_cast<size_t>(ir::numel(in_shape))));
  for (std::vector<double>& step : layer.events.steps)
    for (double& v : step) v = fire(rng) ? 1.0 : 0.0;
  return layer;
}

ConvShape libero_downsample2() { return {"downsample2", 64, 128, 56, 3, 2, 1, 1}; }
ConvShape libero_dwconv1_2() { return {"ConvBlock1_2.dwconv", 128, 128, 56, 7, 1, 3, 128}; }
LinearShape libero_sie_intermediate() { return {"sie.intermediate", 21, 768, 3072}; }

}  // namespace bench
