// A neuron node run on gain × its input in float64, for the firing-rate calibration's bisection
// (rate_calibration.h): the events it emits, counted without storing its output, or its outputs
// written into a buffer the caller reuses. The arithmetic is that of ir::kernels::lif_step and
// ir::kernels::multispike on x = gain · input, element for element, so the counts are the
// same numbers those kernels give; only the loops are arranged so the compiler vectorises them
// and nothing is allocated per call.
#pragma once

#include <cstdint>
#include <vector>

#include "ir/graph.h"
#include "ir/interpreter.h"
#include "ir/kernels/neurons.h"

namespace frontend {

class NeuronAtGain {
 public:
  // `node` is a lif or multispike node of `graph`.
  NeuronAtGain(const ir::Graph& graph, const ir::Node& node);

  // Spikes (LIF) or multispike counts n summed, over every element and step of gain × input.
  double events(const ir::Trace& input, double gain) const;
  // Neurons × steps (LIF: T steps) or neurons × D × input steps (multispike): the firing
  // rate's denominator, as the calibration counts it.
  double capacity(const ir::Trace& input) const;
  // The outputs on gain × input, one array per output step (LIF: T steps of 0/1; multispike:
  // the input's steps of n / norm), written into `out` (resized); returns the events.
  double fire(const ir::Trace& input, double gain, std::vector<std::vector<double>>& out) const;
  // Steps of the output: T for a LIF, the input's steps for a multispike.
  int64_t output_steps(const ir::Trace& input) const;
  bool is_lif() const { return lif_; }
  // The multispike's norm (outputs are n / norm); 1 for a LIF.
  double norm() const { return norm_; }
  // The largest output: 1 (a spike) or D / norm.
  double max_output() const { return lif_ ? 1.0 : static_cast<double>(D_) / norm_; }

 private:
  bool lif_ = true;
  int64_t timesteps_ = 1;
  // LIF
  ir::kernels::LifParams<double> lif_params_;
  // multispike
  int64_t D_ = 1;
  double norm_ = 1;
  // The membranes of a LIF pass, reused between calls.
  mutable std::vector<double> membrane_;
};

}  // namespace frontend
