#include "compiler/frontend/neuron_events.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "compiler/frontend/routed_product.h"
#include "ir/kernels/attention.h"
#include "ir/kernels/neurons.h"

namespace {

using frontend::NeuronAtGain;
using frontend::RoutedProduct;

ir::ValueId add_value(ir::Graph& g, const std::string& name, ir::Shape shape) {
  ir::Value v;
  v.name = name;
  v.shape = std::move(shape);
  return g.add_value(std::move(v));
}

ir::Node neuron_node(ir::Op op, ir::Attrs attrs) {
  ir::Node n;
  n.op = op;
  n.name = "neuron";
  n.attrs = std::move(attrs);
  return n;
}

ir::Node lif_node(bool decay_input, bool hard_reset) {
  ir::Attrs a;
  a.set("tau", 2.0);
  a.set("decay_input", decay_input);
  a.set("v_threshold", 1.0);
  if (hard_reset) a.set("v_reset", 0.0);
  return neuron_node(ir::Op::lif, std::move(a));
}

ir::Node multispike_node(int64_t D, double norm) {
  ir::Attrs a;
  a.set("D", D);
  a.set("norm", norm);
  return neuron_node(ir::Op::multispike, std::move(a));
}

ir::Trace random_trace(int64_t n, int64_t steps, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 3.0);
  ir::Trace t;
  t.shape = {n};
  t.timing = steps == 1 ? ir::Timing::fixed : ir::Timing::timed;
  for (int64_t s = 0; s < steps; ++s) {
    std::vector<double> x(static_cast<size_t>(n));
    for (double& v : x) v = u(rng);
    t.steps.push_back(std::move(x));
  }
  return t;
}

// The LIF kernel over T steps on gain · input: spikes per step and the total.
double kernel_lif(const ir::Node& node, int64_t T, const ir::Trace& in, double gain,
                  std::vector<std::vector<double>>& spikes) {
  ir::kernels::LifParams<double> p;
  p.tau = node.attrs.get_float("tau");
  p.decay_input = node.attrs.get_bool("decay_input");
  p.v_threshold = node.attrs.get_float("v_threshold");
  p.hard_reset = node.attrs.has("v_reset");
  p.v_reset = p.hard_reset ? node.attrs.get_float("v_reset") : 0.0;
  const auto n = static_cast<int64_t>(in.steps[0].size());
  std::vector<double> v(static_cast<size_t>(n), p.v_reset), x(static_cast<size_t>(n));
  double total = 0;
  spikes.assign(static_cast<size_t>(T), std::vector<double>(static_cast<size_t>(n)));
  for (int64_t t = 0; t < T; ++t) {
    for (int64_t i = 0; i < n; ++i) x[static_cast<size_t>(i)] = gain * in.at(t)[static_cast<size_t>(i)];
    total += static_cast<double>(
        ir::kernels::lif_step(p, x.data(), n, v.data(), spikes[static_cast<size_t>(t)].data()));
  }
  return total;
}

TEST(NeuronAtGain, LifSpikesAreTheKernelsForEveryResetAndChargeRule) {
  ir::Graph g;
  g.timesteps = 4;
  for (bool decay : {true, false})
    for (bool hard : {true, false})
      for (int64_t steps : {1, 4}) {
        const ir::Node node = lif_node(decay, hard);
        const NeuronAtGain neuron(g, node);
        const ir::Trace in = random_trace(1001, steps, 7u + static_cast<uint32_t>(steps));
        for (double gain : {1e-3, 0.37, 1.0, 2.5, 1e3}) {
          std::vector<std::vector<double>> want, got;
          const double expected = kernel_lif(node, g.timesteps, in, gain, want);
          EXPECT_EQ(neuron.events(in, gain), expected);
          EXPECT_EQ(neuron.fire(in, gain, got), expected);
          EXPECT_EQ(got, want) << "decay " << decay << " hard " << hard << " gain " << gain;
          EXPECT_EQ(neuron.capacity(in), 1001.0 * 4);
        }
      }
}

TEST(NeuronAtGain, MultispikeCountsRoundHalfToEvenAsTheKernelAndSkipNaN) {
  ir::Graph g;
  g.timesteps = 4;
  const ir::Node node = multispike_node(4, 4.0);
  const NeuronAtGain neuron(g, node);
  ir::Trace in = random_trace(999, 1, 3u);
  // Ties at every half level, the clamp's ends, a NaN and infinities.
  const std::vector<double> special = {0.5, 1.5, 2.5, 3.5, 4.5, -0.5, 0.0, -0.0, 4.0, 1e300,
                                       std::numeric_limits<double>::quiet_NaN(),
                                       std::numeric_limits<double>::infinity(),
                                       -std::numeric_limits<double>::infinity()};
  in.steps[0].insert(in.steps[0].end(), special.begin(), special.end());
  in.shape = {static_cast<int64_t>(in.steps[0].size())};
  for (double gain : {1e-3, 0.5, 1.0, 3.0, 1e3}) {
    const auto n = static_cast<int64_t>(in.steps[0].size());
    std::vector<double> x(static_cast<size_t>(n)), want(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) x[static_cast<size_t>(i)] = gain * in.steps[0][static_cast<size_t>(i)];
    int64_t nonzero = 0;
    const auto expected =
        static_cast<double>(ir::kernels::multispike(x.data(), n, 4, 4.0, want.data(), nonzero));
    std::vector<std::vector<double>> got;
    EXPECT_EQ(neuron.events(in, gain), expected) << "gain " << gain;
    EXPECT_EQ(neuron.fire(in, gain, got), expected);
    ASSERT_EQ(got.size(), 1u);
    for (int64_t i = 0; i < n; ++i) {
      const double a = got[0][static_cast<size_t>(i)], b = want[static_cast<size_t>(i)];
      EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << "element " << i;
    }
  }
  EXPECT_EQ(neuron.capacity(in), static_cast<double>(in.steps[0].size()) * 4);
}

// A graph with S [h, Nq, Nk], the value neuron's output [c_total, Nk] transposed into V
// [Nk, h c], and sv_matmul(S, V).
struct RoutedGraph {
  ir::Graph g;
  ir::Node transpose, sv;
};

RoutedGraph routed_graph(int64_t heads, int64_t nq, int64_t nk, int64_t c, double factor) {
  RoutedGraph r;
  r.g.timesteps = 4;
  const ir::ValueId s = add_value(r.g, "s", {heads, nq, nk});
  const ir::ValueId v_chw = add_value(r.g, "v_chw", {heads * c, nk});
  const ir::ValueId v = add_value(r.g, "v", {nk, heads * c});
  const ir::ValueId y = add_value(r.g, "y", {nq, heads * c});
  r.transpose.op = ir::Op::transpose;
  r.transpose.inputs = {v_chw};
  r.transpose.outputs = {v};
  r.transpose.attrs.set("perm", std::vector<int64_t>{1, 0});
  r.sv.op = ir::Op::sv_matmul;
  r.sv.inputs = {s, v};
  r.sv.outputs = {y};
  r.sv.attrs.set("heads", heads);
  r.sv.attrs.set("factor", factor);
  return r;
}

ir::Trace count_scores(int64_t heads, int64_t nq, int64_t nk, double unit, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> count(0, 6);
  ir::Trace s;
  s.shape = {heads, nq, nk};
  std::vector<double> data(static_cast<size_t>(heads * nq * nk));
  for (double& x : data) x = count(rng) * unit;
  s.steps.push_back(std::move(data));
  return s;
}

TEST(RoutedProduct, TracksTheWholeProductBitForBitAsTheValueGainMoves) {
  const int64_t heads = 3, nq = 7, nk = 9, c = 5;
  const double factor = 2.0 / std::sqrt(5.0);
  RoutedGraph r = routed_graph(heads, nq, nk, c, factor);
  const ir::Trace scores = count_scores(heads, nq, nk, 1.0 / 16, 11u);
  const ir::Node value_node = multispike_node(4, 4.0);
  const NeuronAtGain value(r.g, value_node);
  ir::Trace value_input = random_trace(heads * c * nk, 1, 5u);
  value_input.shape = {heads * c, nk};
  auto product = RoutedProduct::make(r.g, r.sv, scores, value, value_input, {&r.transpose});
  ASSERT_TRUE(product.has_value());
  for (double gain : {1e3, 1e-3, 1.0, 31.6, 0.18, 5.6, 2.4, 3.7, 3.7, 1e3}) {
    std::vector<std::vector<double>> spikes;
    value.fire(value_input, gain, spikes);
    // V = transpose of the neuron's output; y = S V · factor per head.
    std::vector<double> v(spikes[0].size()), y(static_cast<size_t>(nq * heads * c));
    for (int64_t i = 0; i < heads * c; ++i)
      for (int64_t k = 0; k < nk; ++k)
        v[static_cast<size_t>(k * heads * c + i)] = spikes[0][static_cast<size_t>(i * nk + k)];
    ir::kernels::sv_matmul(scores.steps[0].data(), v.data(), heads, nq, nk, c, factor, y.data());
    const ir::Trace& got = product->at_gain(gain);
    ASSERT_EQ(got.steps.size(), 1u);
    for (int64_t q = 0; q < nq; ++q)
      for (int64_t col = 0; col < heads * c; ++col)
        ASSERT_EQ(got.steps[0][static_cast<size_t>(col * nq + q)],
                  y[static_cast<size_t>(q * heads * c + col)])
            << "gain " << gain << " q " << q << " col " << col;
  }
}

TEST(RoutedProduct, DeclinesSumsADoubleCannotHoldExactly) {
  RoutedGraph r = routed_graph(1, 4, 4, 2, 1.0);
  ir::Trace value_input = random_trace(8, 1, 2u);
  value_input.shape = {2, 4};
  const ir::Trace scores = count_scores(1, 4, 4, 1.0, 3u);
  // Counts n / 3 are not dyadic.
  const ir::Node thirds = multispike_node(4, 3.0);
  const NeuronAtGain by_three(r.g, thirds);
  EXPECT_FALSE(RoutedProduct::make(r.g, r.sv, scores, by_three, value_input, {&r.transpose}));
  // Scores that are not multiples of a power of two.
  const ir::Node quarters = multispike_node(4, 4.0);
  const NeuronAtGain by_four(r.g, quarters);
  ir::Trace real_scores = scores;
  real_scores.steps[0][0] = 0.1;
  EXPECT_FALSE(RoutedProduct::make(r.g, r.sv, real_scores, by_four, value_input, {&r.transpose}));
  EXPECT_TRUE(RoutedProduct::make(r.g, r.sv, scores, by_four, value_input, {&r.transpose}));
}

}  // namespace
