// The fixed-point interpreter's hot kernels on libero-shaped layers (bench/libero_layers.h):
// spike-driven conv2d and linear accumulation, the LIF and multispike neurons, WTA top-k and the
// requantization of accumulators. Counters: events/s (accumulations driven by input events,
// Eq. layer_sops), dense MACs/s, neurons/s, rows/s, values/s, all per CPU second of the process
// (every thread's; MeasureProcessCPUTime), which a loaded machine disturbs less than wall time.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <random>
#include <vector>

#include "bench/libero_layers.h"
#include "bench/node_bench.h"
#include "ir/kernels/attention.h"
#include "ir/kernels/fixed_point.h"
#include "ir/kernels/neurons.h"

namespace {

using benchmark::Counter;

// Runs layer.layer on layer.events once per iteration.
void run_synaptic(benchmark::State& state, const bench::SynapticLayer& layer) {
  ir::Trace out;
  ir::NodeStats stats;
  for (auto _ : state) {
    stats = bench::run_node_once(layer.graph, layer.layer, {&layer.events}, out);
    benchmark::DoNotOptimize(out.steps.data());
  }
  state.counters["events/s"] = Counter(stats.ac, Counter::kIsIterationInvariantRate);
  state.counters["dense_MACs/s"] = Counter(layer.dense_macs * static_cast<double>(stats.executions),
                                           Counter::kIsIterationInvariantRate);
  // Events per dense MAC: the firing rate for spikes, D x the rate per level for counts.
  state.counters["events_per_MAC"] =
      Counter(stats.ac / (layer.dense_macs * static_cast<double>(stats.executions)));
}

void BM_FixedConv2d_Downsample2(benchmark::State& state) {
  static const bench::SynapticLayer layer =
      bench::conv_layer(bench::libero_downsample2(), bench::kSveRate);
  run_synaptic(state, layer);
}
BENCHMARK(BM_FixedConv2d_Downsample2)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

void BM_FixedConv2d_Depthwise7x7(benchmark::State& state) {
  static const bench::SynapticLayer layer =
      bench::conv_layer(bench::libero_dwconv1_2(), bench::kSveRate);
  run_synaptic(state, layer);
}
BENCHMARK(BM_FixedConv2d_Depthwise7x7)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

void BM_FixedLinear_SieIntermediate(benchmark::State& state) {
  static const bench::SynapticLayer layer =
      bench::linear_layer(bench::libero_sie_intermediate(), bench::kSieRate);
  run_synaptic(state, layer);
}
BENCHMARK(BM_FixedLinear_SieIntermediate)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

// The neuron nodes of the same graphs in fixed point: integer membranes against integer
// thresholds (T = 4 steps of the LIF, one multispike).
void run_neuron(benchmark::State& state, const bench::SynapticLayer& layer) {
  ir::Trace out;
  ir::NodeStats stats;
  for (auto _ : state) {
    stats = bench::run_node_once(layer.graph, layer.neuron, {&layer.x}, out);
    benchmark::DoNotOptimize(out.steps.data());
  }
  state.counters["neurons/s"] = Counter(static_cast<double>(stats.neurons * stats.executions),
                                        Counter::kIsIterationInvariantRate);
  state.counters["firing_rate"] = Counter(stats.firing_rate);
}

void BM_FixedLif_SieIntermediateInput(benchmark::State& state) {
  static const bench::SynapticLayer layer =
      bench::linear_layer(bench::libero_sie_intermediate(), bench::kSieRate);
  run_neuron(state, layer);
}
BENCHMARK(BM_FixedLif_SieIntermediateInput)->MeasureProcessCPUTime()->Unit(benchmark::kMicrosecond);

void BM_FixedMultispike_Downsample2Input(benchmark::State& state) {
  static const bench::SynapticLayer layer =
      bench::conv_layer(bench::libero_downsample2(), bench::kSveRate);
  run_neuron(state, layer);
}
BENCHMARK(BM_FixedMultispike_Downsample2Input)
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMicrosecond);

// N(mean, sd) inputs; the benchmarks' means make the neurons fire at about libero's rates (a LIF
// of N(0.45, 1.2) inputs at 0.123 per step, a multispike of N(0.25, 1.2) at 0.150 per level).
std::vector<float> normal_floats(size_t n, float mean, float sd, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> dist(mean, sd);
  std::vector<float> v(n);
  for (float& x : v) x = dist(rng);
  return v;
}

// The float interpreter's LIF: T = 4 steps of lif_step over 21 x 3072 neurons.
void BM_LifStep_Float(benchmark::State& state) {
  constexpr int64_t n = 21 * 3072, steps = 4;
  const std::vector<float> x = normal_floats(static_cast<size_t>(n * steps), 0.45f, 1.2f, 31);
  std::vector<float> v(static_cast<size_t>(n)), s(static_cast<size_t>(n));
  const ir::kernels::LifParams<float> p;
  int64_t spikes = 0;
  for (auto _ : state) {
    std::fill(v.begin(), v.end(), 0.0f);
    spikes = 0;
    for (int64_t t = 0; t < steps; ++t)
      spikes += ir::kernels::lif_step(p, x.data() + t * n, n, v.data(), s.data());
    benchmark::DoNotOptimize(s.data());
  }
  state.counters["neurons/s"] = Counter(static_cast<double>(n * steps),
                                        Counter::kIsIterationInvariantRate);
  state.counters["firing_rate"] = Counter(static_cast<double>(spikes) / (n * steps));
}
BENCHMARK(BM_LifStep_Float)->MeasureProcessCPUTime()->Unit(benchmark::kMicrosecond);

// The float interpreter's multispike (D = 4, norm 4) over 64 x 56 x 56 inputs.
void BM_Multispike_Float(benchmark::State& state) {
  constexpr int64_t n = 64 * 56 * 56, D = 4;
  const std::vector<float> x = normal_floats(static_cast<size_t>(n), 0.25f, 1.2f, 32);
  std::vector<float> y(static_cast<size_t>(n));
  int64_t counts = 0, nonzero = 0;
  for (auto _ : state) {
    nonzero = 0;
    counts = ir::kernels::multispike(x.data(), n, D, 4.0f, y.data(), nonzero);
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["neurons/s"] = Counter(static_cast<double>(n), Counter::kIsIterationInvariantRate);
  state.counters["firing_rate"] = Counter(static_cast<double>(counts) / (n * D));
}
BENCHMARK(BM_Multispike_Float)->MeasureProcessCPUTime()->Unit(benchmark::kMicrosecond);

// MWSF's WTA (Eq. wta_selection) on libero's R = Q_v K_l^T: 392 visual rows over 21 text keys,
// k_v = 4 (wta_v), and R^T: 21 rows over 392 keys, k_l = 32 (wta_l); Q_v and K_l spikes of
// 256 channels at MWSF's rate, so R holds the integer overlaps.
struct WtaInput {
  std::vector<double> r, rt, valid;
};
const WtaInput& wta_input() {
  static const WtaInput in = [] {
    constexpr int64_t nv = 392, nl = 21, d = 256;
    std::mt19937 rng(41);
    std::bernoulli_distribution fire(bench::kMwsfRate);
    std::vector<int> q(nv * d), k(nl * d);
    for (int& v : q) v = fire(rng);
    for (int& v : k) v = fire(rng);
    WtaInput w;
    w.r.assign(nv * nl, 0);
    w.rt.assign(nl * nv, 0);
    for (int64_t a = 0; a < nv; ++a)
      for (int64_t b = 0; b < nl; ++b) {
        int sum = 0;
        for (int64_t c = 0; c < d; ++c) sum += q[a * d + c] * k[b * d + c];
        w.r[a * nl + b] = w.rt[b * nv + a] = sum;
      }
    w.valid.assign(nl, 1.0);
    return w;
  }();
  return in;
}

void run_wta(benchmark::State& state, const std::vector<double>& r, int64_t rows, int64_t nk,
             const double* valid, int64_t k) {
  std::vector<double> y(static_cast<size_t>(rows * nk));
  for (auto _ : state) {
    std::fill(y.begin(), y.end(), 0.0);
    benchmark::DoNotOptimize(ir::kernels::wta_topk(r.data(), rows, nk, valid, k, y.data()));
  }
  state.counters["rows/s"] = Counter(static_cast<double>(rows), Counter::kIsIterationInvariantRate);
  state.counters["scores/s"] = Counter(static_cast<double>(rows * nk),
                                       Counter::kIsIterationInvariantRate);
}

void BM_WtaTopk_VisualRows(benchmark::State& state) {
  run_wta(state, wta_input().r, 392, 21, wta_input().valid.data(), 4);
}
BENCHMARK(BM_WtaTopk_VisualRows)->MeasureProcessCPUTime()->Unit(benchmark::kMicrosecond);

void BM_WtaTopk_TextRows(benchmark::State& state) {
  run_wta(state, wta_input().rt, 21, 392, nullptr, 32);
}
BENCHMARK(BM_WtaTopk_TextRows)->MeasureProcessCPUTime()->Unit(benchmark::kMicrosecond);

// Accumulators of a 24-bit-membrane layer: sums of up to 2^20 8-bit products, per-channel
// multipliers below 2^31, one requant shift for the node, bias with 12 fraction bits.
struct RequantInput {
  std::vector<int64_t> acc, bias, multiplier;
};
const RequantInput& requant_input() {
  static const RequantInput in = [] {
    constexpr size_t n = 1 << 14;
    std::mt19937_64 rng(51);
    std::uniform_int_distribution<int64_t> acc(-(int64_t{1} << 26), int64_t{1} << 26);
    std::uniform_int_distribution<int64_t> bias(-(int64_t{1} << 30), int64_t{1} << 30);
    std::uniform_int_distribution<int64_t> mult(int64_t{1} << 29, (int64_t{1} << 31) - 1);
    RequantInput r;
    for (size_t i = 0; i < n; ++i) {
      r.acc.push_back(acc(rng));
      r.bias.push_back(bias(rng));
      r.multiplier.push_back(mult(rng));
    }
    return r;
  }();
  return in;
}

void BM_Requantize(benchmark::State& state) {
  const RequantInput& in = requant_input();
  for (auto _ : state)
    for (size_t i = 0; i < in.acc.size(); ++i)
      benchmark::DoNotOptimize(ir::kernels::requantize(in.acc[i], in.multiplier[i], 40, 24));
  state.counters["values/s"] = Counter(static_cast<double>(in.acc.size()),
                                       Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Requantize)->MeasureProcessCPUTime()->Unit(benchmark::kMicrosecond);

void BM_RequantizeWithBias(benchmark::State& state) {
  const RequantInput& in = requant_input();
  const ir::kernels::AccumulatorShifts shifts{40, 12};
  for (auto _ : state)
    for (size_t i = 0; i < in.acc.size(); ++i)
      benchmark::DoNotOptimize(ir::kernels::requantize_with_bias(in.acc[i], in.bias[i],
                                                                 in.multiplier[i], shifts, 24));
  state.counters["values/s"] = Counter(static_cast<double>(in.acc.size()),
                                       Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_RequantizeWithBias)->MeasureProcessCPUTime()->Unit(benchmark::kMicrosecond);

}  // namespace
