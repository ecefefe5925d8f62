// The spiking neurons (docs/model.md, Neurons; docs/ir.md `lif`, `multispike`).
#pragma once

#include <cstdint>

#include "ir/kernels/node_run.h"

namespace ir::kernels {

template <class S>
struct LifParams {
  S tau = 2, v_threshold = 1, v_reset = 0;  // v_reset is 0 for a soft reset
  bool decay_input = true;
  bool hard_reset = true;
};

// The parameters of a lif node's attributes (docs/ir.md `lif`): tau, v_threshold, decay_input
// (true when absent) and v_reset, whose absence means a soft reset.
LifParams<double> lif_params(const Attrs& attrs);

// One timestep of SpikingJelly's LIFNode over n neurons: charges v with x, fires s = v >= v_th
// into `spikes` (0/1), resets v. Returns the number of spikes.
template <class S>
int64_t lif_step(const LifParams<S>& p, const S* x, int64_t n, S* v, S* spikes);

// SDT-V3 MultiSpike: y = n / norm with n = round_half_even(clamp(x, 0, D)) (norm = D in the
// encoder, 1 in the classifier head). Returns sum(n); adds the outputs with n > 0 to `nonzero`.
template <class S>
int64_t multispike(const S* x, int64_t n, int64_t D, S norm, S* y, int64_t& nonzero);

// The ops: a LIF runs T steps (a fixed input is integrated at every step) and reports spikes,
// neurons and firing rate spikes / (neurons * T); a multispike reports sum(n), the firing rate
// sum(n) / (neurons * D * executions) and the fraction of outputs with n > 0.
void run_lif(NodeRun& run);
void run_multispike(NodeRun& run);

// The statistics of a LIF run (float or fixed point): `spikes` over n neurons and the run's
// executions.
void set_lif_stats(NodeRun& run, int64_t spikes, int64_t n);
// The statistics of a multispike run: sum(n) = `counts`, `nonzero` outputs with n > 0, over n
// neurons of D levels and the run's executions.
void set_multispike_stats(NodeRun& run, int64_t counts, int64_t nonzero, int64_t n, int64_t D);

}  // namespace ir::kernels
