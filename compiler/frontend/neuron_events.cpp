#include "compiler/frontend/neuron_events.h"

#include <algorithm>

#include <emmintrin.h>  // SSE2, part of every x86-64

#include "ir/error.h"

namespace frontend {
namespace {

// round_half_even(c) for 0 <= c <= 2^51 in the default rounding mode: c + 2^52 lies where the
// doubles are the integers, so the sum rounds c half to even and subtracting 2^52 is exact. The
// same number as std::nearbyint(c) (what ir::kernels::multispike rounds with), in two additions
// the compiler can vectorise.
constexpr double kRoundShift = 0x1.0p52;

inline double multispike_count(double x, double top) {
  const double clamped = x < 0.0 ? 0.0 : (x > top ? top : x);
  return (clamped + kRoundShift) - kRoundShift;
}

// The sum of the counts of gain · in[0, n): the integers ir::kernels::multispike adds (a NaN adds
// nothing). The sum of integers below 2^53 is exact in any order, so two lanes of SSE2 (the
// x86-64 baseline, on every such CPU) add them; a plain loop would not vectorise, since the
// compiler keeps a floating-point sum in its written order.
double multispike_sum(const double* in, int64_t n, double gain, double top) {
  const __m128d g = _mm_set1_pd(gain), hi = _mm_set1_pd(top), shift = _mm_set1_pd(kRoundShift);
  const __m128d zero = _mm_setzero_pd();
  __m128d acc = zero;
  int64_t i = 0;
  for (; i + 2 <= n; i += 2) {
    const __m128d x = _mm_mul_pd(g, _mm_loadu_pd(in + i));
    const __m128d above = _mm_cmpgt_pd(x, hi), below = _mm_cmplt_pd(x, zero);
    // x < 0 ? 0 : (x > top ? top : x), a NaN kept
    const __m128d clamped =
        _mm_andnot_pd(below, _mm_or_pd(_mm_and_pd(above, hi), _mm_andnot_pd(above, x)));
    const __m128d count = _mm_sub_pd(_mm_add_pd(clamped, shift), shift);
    acc = _mm_add_pd(acc, _mm_and_pd(_mm_cmpgt_pd(count, zero), count));
  }
  double lanes[2];
  _mm_storeu_pd(lanes, acc);
  double sum = lanes[0] + lanes[1];
  for (; i < n; ++i) {
    const double count = multispike_count(gain * in[i], top);
    sum += count > 0.0 ? count : 0.0;
  }
  return sum;
}

// One LIF step over n neurons on gain · in, as ir::kernels::lif_step charges, fires and resets;
// writes the spikes when `spikes` is given and returns how many fired.
template <bool kDecayInput, bool kHardReset>
double lif_pass(const double* in, int64_t n, double gain, double tau, double v_threshold,
                double v_reset, double* v, double* spikes) {
  int64_t fired = 0;
  for (int64_t i = 0; i < n; ++i) {
    const double x = gain * in[i];
    double u = v[i];
    if constexpr (kDecayInput)
      u = u + (x - (u - v_reset)) / tau;
    else
      u = u - (u - v_reset) / tau + x;
    const bool fire = u >= v_threshold;
    const double reset = kHardReset ? v_reset : u - v_threshold;
    v[i] = fire ? reset : u;
    fired += fire ? 1 : 0;
    if (spikes) spikes[i] = fire ? 1.0 : 0.0;
  }
  return static_cast<double>(fired);
}

using LifPass = double (*)(const double*, int64_t, double, double, double, double, double*,
                           double*);

LifPass lif_pass_for(bool decay_input, bool hard_reset) {
  if (decay_input) return hard_reset ? lif_pass<true, true> : lif_pass<true, false>;
  return hard_reset ? lif_pass<false, true> : lif_pass<false, false>;
}

}  // namespace

NeuronAtGain::NeuronAtGain(const ir::Graph& graph, const ir::Node& node)
    : timesteps_(graph.timesteps) {
  if (node.op == ir::Op::lif) {
    lif_ = true;
    lif_params_ = ir::kernels::lif_params(node.attrs);
  } else if (node.op == ir::Op::multispike) {
    lif_ = false;
    D_ = node.attrs.get_int("D");
    norm_ = node.attrs.get_float("norm", static_cast<double>(D_));
    if (D_ < 1 || D_ > (int64_t{1} << 51))
      throw ir::Error("multispike '" + node.name + "' has D " + std::to_string(D_) +
                      "; the calibration takes 1 <= D <= 2^51");
  } else {
    throw ir::Error("node '" + node.name + "' is not a neuron (lif or multispike)");
  }
}

int64_t NeuronAtGain::output_steps(const ir::Trace& input) const {
  return lif_ ? timesteps_ : static_cast<int64_t>(input.steps.size());
}

double NeuronAtGain::capacity(const ir::Trace& input) const {
  const auto n = static_cast<double>(ir::numel(input.shape));
  if (lif_) return n * static_cast<double>(timesteps_);
  return n * static_cast<double>(D_) * static_cast<double>(input.steps.size());
}

double NeuronAtGain::events(const ir::Trace& input, double gain) const {
  const int64_t n = ir::numel(input.shape);
  double total = 0;
  if (lif_) {
    membrane_.assign(static_cast<size_t>(n), lif_params_.v_reset);
    const LifPass pass = lif_pass_for(lif_params_.decay_input, lif_params_.hard_reset);
    for (int64_t t = 0; t < timesteps_; ++t)
      total += pass(input.at(t).data(), n, gain, lif_params_.tau, lif_params_.v_threshold,
                    lif_params_.v_reset, membrane_.data(), nullptr);
    return total;
  }
  const double top = static_cast<double>(D_);
  for (const std::vector<double>& step : input.steps) {
    total += multispike_sum(step.data(), n, gain, top);
  }
  return total;
}

double NeuronAtGain::fire(const ir::Trace& input, double gain,
                          std::vector<std::vector<double>>& out) const {
  const int64_t n = ir::numel(input.shape);
  const auto steps = static_cast<size_t>(output_steps(input));
  out.resize(steps);
  double total = 0;
  if (lif_) {
    membrane_.assign(static_cast<size_t>(n), lif_params_.v_reset);
    const LifPass pass = lif_pass_for(lif_params_.decay_input, lif_params_.hard_reset);
    for (size_t t = 0; t < steps; ++t) {
      out[t].resize(static_cast<size_t>(n));
      total += pass(input.at(static_cast<int64_t>(t)).data(), n, gain, lif_params_.tau,
                    lif_params_.v_threshold, lif_params_.v_reset, membrane_.data(),
                    out[t].data());
    }
    return total;
  }
  const double top = static_cast<double>(D_);
  for (size_t t = 0; t < steps; ++t) {
    const double* in = input.steps[t].data();
    out[t].resize(static_cast<size_t>(n));
    double* y = out[t].data();
    double sum = 0;
    for (int64_t i = 0; i < n; ++i) {
      const double count = multispike_count(gain * in[i], top);
      y[i] = count / norm_;
      sum += count > 0.0 ? count : 0.0;
    }
    total += sum;
  }
  return total;
}

}  // namespace frontend
