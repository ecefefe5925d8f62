// The attention product S V that a routed neuron reads (rate_calibration.cpp: a neuron whose
// input is S V gets its gain through the value neuron V), kept up to date as the bisection moves
// the value neuron's gain: only the value spikes that changed since the previous gain are
// propagated, Y[:, c] += S[:, k] · (v_new[k, c] − v_old[k, c]) per change, instead of the whole
// product per gain.
//
// That is the same number as the whole product only when every sum is exact: S's entries and
// V's are multiples of powers of two (integer scores or counts of a unit 1/2^a, spikes, counts
// n / norm with norm a power of two) and every partial sum stays below 2^53 units. make() checks
// both and declines otherwise; the caller then computes S V whole. With the check passed, Y is
// the product Eigen would compute in any summation order, and Y · factor (sv_matmul's factor,
// applied last) the routed neuron's input bit for bit.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "compiler/frontend/neuron_events.h"
#include "ir/graph.h"
#include "ir/interpreter.h"

namespace frontend {

class RoutedProduct {
 public:
  // `sv` is the sv_matmul node; `scores` its first input (S, [h, Nq, Nk]); the value neuron
  // `value_neuron` reads `value_input`, and its output reaches V ([Nk, h c]) through
  // `value_layout` (reshape or 2-D transpose nodes, in order). Nothing when the sums are not
  // exact (above).
  static std::optional<RoutedProduct> make(const ir::Graph& graph, const ir::Node& sv,
                                           const ir::Trace& scores,
                                           const NeuronAtGain& value_neuron,
                                           const ir::Trace& value_input,
                                           const std::vector<const ir::Node*>& value_layout);

  // S V · factor with the value neuron at gain `gain`, transposed ([h c, Nq] per step: the
  // same elements as sv_matmul's output, each step in the same order, which is all a neuron's
  // events depend on).
  const ir::Trace& at_gain(double gain);

 private:
  RoutedProduct() = default;

  const NeuronAtGain* value_neuron_ = nullptr;
  const ir::Trace* value_input_ = nullptr;
  int64_t heads_ = 1, nq_ = 0, nk_ = 0, c_ = 0;
  double factor_ = 1;
  bool scores_timed_ = false;
  // Per scores step, per head: S_jᵀ [Nk, Nq].
  std::vector<std::vector<double>> scores_t_;
  // Value neuron output element -> V's flat index k · (h c) + col.
  std::vector<int64_t> v_index_;
  // The value neuron's outputs at the current gain (per its output step) and the new ones.
  std::vector<std::vector<double>> v_now_, v_next_;
  bool started_ = false;
  // Per output step: Y = S V transposed [h c, Nq] (exact sums), and the output Y · factor.
  std::vector<std::vector<double>> sums_;
  ir::Trace out_;
};

}  // namespace frontend
