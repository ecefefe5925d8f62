#include "ir/kernels/neurons.h"

#include <cmath>
#include <vector>

namespace ir::kernels {

template <class S>
int64_t lif_step(const LifParams<S>& p, const S* x, int64_t n, S* v, S* spikes) {
  int64_t fired = 0;
  for (int64_t i = 0; i < n; ++i) {
    // Charge exactly as SpikingJelly writes it, so float32 spike trains agree bit for bit.
    S u = v[i];
    if (p.decay_input)
      u = u + (x[i] - (u - p.v_reset)) / p.tau;
    else
      u = u - (u - p.v_reset) / p.tau + x[i];
    const bool fire = u >= p.v_threshold;
    spikes[i] = fire ? S(1) : S(0);
    if (fire) {
      ++fired;
      u = p.hard_reset ? p.v_reset : u - p.v_threshold;
    }
    v[i] = u;
  }
  return fired;
}

template <class S>
int64_t multispike(const S* x, int64_t n, int64_t D, S norm, S* y, int64_t& nonzero) {
  const S top = static_cast<S>(D);
  int64_t sum = 0;
  for (int64_t i = 0; i < n; ++i) {
    const S clamped = x[i] < S(0) ? S(0) : (x[i] > top ? top : x[i]);
    // nearbyint rounds half to even in the default rounding mode, as torch.round does.
    const S count = std::nearbyint(clamped);
    y[i] = count / norm;
    if (count > S(0)) {
      ++nonzero;
      sum += static_cast<int64_t>(count);
    }
  }
  return sum;
}

template int64_t lif_step<float>(const LifParams<float>&, const float*, int64_t, float*, float*);
template int64_t lif_step<double>(const LifParams<double>&, const double*, int64_t, double*,
                                  double*);
template int64_t multispike<float>(const float*, int64_t, int64_t, float, float*, int64_t&);
template int64_t multispike<double>(const double*, int64_t, int64_t, double, double*,
                                    int64_t&);

namespace {

double rate(double events, double per_step, int64_t steps) {
  const double denom = per_step * static_cast<double>(steps);
  return denom > 0 ? events / denom : 0.0;
}

// The neuron's input x, or gain * x when the node has a `gain` (a scale folded out of the
// synaptic product before it, docs/ir.md): the one product the unfolded graph computed there.
template <class S>
const S* with_gain(const Node& node, const Array<S>& x, std::vector<S>& scaled) {
  if (!node.attrs.has("gain")) return x.data();
  const S gain = static_cast<S>(node.attrs.get_float("gain"));
  if (!(gain > S(0))) throw Error("gain must be positive");
  scaled.resize(x.size());
  for (size_t i = 0; i < x.size(); ++i) scaled[i] = gain * x[i];
  return scaled.data();
}

}  // namespace

LifParams<double> lif_params(const Attrs& attrs) {
  LifParams<double> p;
  p.tau = attrs.get_float("tau");
  p.v_threshold = attrs.get_float("v_threshold");
  p.hard_reset = attrs.has("v_reset");
  p.v_reset = p.hard_reset ? attrs.get_float("v_reset") : 0.0;
  p.decay_input = attrs.get_bool("decay_input", true);
  return p;
}

void run_lif(NodeRun& run) {
  run.expect_inputs(1, 1);
  const LifParams<double> params = lif_params(run.node.attrs);
  if (!(params.tau > 0)) throw Error("tau " + std::to_string(params.tau) + " must be positive");
  const Shape& xs = run.input(0).shape;
  const int64_t n = numel(xs);
  int64_t spikes = 0;
  with_scalar(run.precision, [&]<class S>() {
    LifParams<S> p;
    p.tau = static_cast<S>(params.tau);
    p.v_threshold = static_cast<S>(params.v_threshold);
    p.hard_reset = params.hard_reset;
    p.v_reset = static_cast<S>(params.v_reset);
    p.decay_input = params.decay_input;
    std::vector<S> v(static_cast<size_t>(n), p.v_reset);  // reset at the start of the pass
    std::vector<S> scaled;
    for_each_step<S>(run, xs, [&](int64_t t, S* y) {
      const Array<S> x(run.input(0).at(t));
      spikes += lif_step<S>(p, with_gain(run.node, x, scaled), n, v.data(), y);
    });
  });
  set_lif_stats(run, spikes, n);
}

void run_multispike(NodeRun& run) {
  run.expect_inputs(1, 1);
  const int64_t D = run.node.attrs.get_int("D");
  if (D < 1) throw Error("D " + std::to_string(D) + " must be at least 1");
  const double norm = run.node.attrs.get_float("norm", static_cast<double>(D));
  if (!(norm > 0)) throw Error("norm " + std::to_string(norm) + " must be positive");
  const Shape& xs = run.input(0).shape;
  const int64_t n = numel(xs);
  int64_t counts = 0, nonzero = 0;
  with_scalar(run.precision, [&]<class S>() {
    std::vector<S> scaled;
    for_each_step<S>(run, xs, [&](int64_t t, S* y) {
      const Array<S> x(run.input(0).at(t));
      counts += multispike<S>(with_gain(run.node, x, scaled), n, D, static_cast<S>(norm), y,
                              nonzero);
    });
  });
  set_multispike_stats(run, counts, nonzero, n, D);
}

void set_lif_stats(NodeRun& run, int64_t spikes, int64_t n) {
  run.stats.events = static_cast<double>(spikes);
  run.stats.neurons = n;
  run.stats.firing_rate = rate(run.stats.events, static_cast<double>(n), run.steps());
}

void set_multispike_stats(NodeRun& run, int64_t counts, int64_t nonzero, int64_t n, int64_t D) {
  run.stats.events = static_cast<double>(counts);
  run.stats.neurons = n;
  run.stats.firing_rate =
      rate(run.stats.events, static_cast<double>(n) * static_cast<double>(D), run.steps());
  run.stats.nonzero_fraction = rate(static_cast<double>(nonzero), static_cast<double>(n),
                                    run.steps());
}

}  // namespace ir::kernels
