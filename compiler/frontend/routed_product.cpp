#include "compiler/frontend/routed_product.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace frontend {
namespace {

// The fraction bits a finite x needs: the smallest a with x · 2^a an integer.
int fraction_bits(double x) {
  if (x == 0) return 0;
  int e = 0;
  const double m = std::frexp(std::fabs(x), &e);  // x = m · 2^e, m in [0.5, 1)
  const auto mantissa = static_cast<uint64_t>(std::ldexp(m, 53));
  return std::max(0, 53 - __builtin_ctzll(mantissa) - e);
}

// Where each element of a value lands after `layout` (reshape: nowhere else; 2-D transpose:
// [r, c] -> [c, r]): result[e] is the flat index of element e in the last layout's output.
std::vector<int64_t> layout_indices(const ir::Graph& graph, ir::Shape shape,
                                    const std::vector<const ir::Node*>& layout) {
  const int64_t n = ir::numel(shape);
  std::vector<int64_t> at(static_cast<size_t>(n));  // at[p] = source element now at p
  std::iota(at.begin(), at.end(), 0);
  for (const ir::Node* op : layout) {
    if (op->op == ir::Op::transpose) {
      const int64_t rows = shape[0], cols = shape[1];
      std::vector<int64_t> t(at.size());
      for (int64_t i = 0; i < rows; ++i)
        for (int64_t j = 0; j < cols; ++j)
          t[static_cast<size_t>(j * rows + i)] = at[static_cast<size_t>(i * cols + j)];
      at = std::move(t);
    }
    shape = graph.value(op->outputs[0]).shape;
  }
  std::vector<int64_t> index(at.size());
  for (size_t p = 0; p < at.size(); ++p) index[static_cast<size_t>(at[p])] = static_cast<int64_t>(p);
  return index;
}

}  // namespace

std::optional<RoutedProduct> RoutedProduct::make(const ir::Graph& graph, const ir::Node& sv,
                                                 const ir::Trace& scores,
                                                 const NeuronAtGain& value_neuron,
                                                 const ir::Trace& value_input,
                                                 const std::vector<const ir::Node*>& value_layout) {
  const ir::Shape& s_shape = graph.value(sv.inputs[0]).shape;  // [h, Nq, Nk]
  const ir::Shape& v_shape = graph.value(sv.inputs[1]).shape;  // [Nk, h c]
  RoutedProduct p;
  p.heads_ = s_shape[0];
  p.nq_ = s_shape[1];
  p.nk_ = s_shape[2];
  p.c_ = v_shape[1] / p.heads_;
  p.factor_ = sv.attrs.get_float("factor", 1.0);
  p.scores_timed_ = scores.timing == ir::Timing::timed;

  // Value outputs: spikes (0/1) or n / norm with n <= D; a norm that is not a power of two
  // makes fractions no double holds exactly.
  int v_bits = 0;
  double v_max = 1;
  if (!value_neuron.is_lif()) {
    int e = 0;
    if (std::frexp(value_neuron.norm(), &e) != 0.5) return std::nullopt;
    v_bits = std::max(0, e - 1);
    v_max = value_neuron.max_output();
  }
  int s_bits = 0;
  double largest_row = 0;  // max over rows of sum_k |S[q, k]|
  for (const std::vector<double>& step : scores.steps) {
    for (int64_t row = 0; row < p.heads_ * p.nq_; ++row) {
      double sum = 0;
      for (int64_t k = 0; k < p.nk_; ++k) {
        const double s = step[static_cast<size_t>(row * p.nk_ + k)];
        if (!std::isfinite(s)) return std::nullopt;
        s_bits = std::max(s_bits, fraction_bits(s));
        sum += std::fabs(s);
      }
      largest_row = std::max(largest_row, sum);
    }
  }
  // Every partial sum is a multiple of 2^-(s_bits + v_bits) of magnitude at most
  // largest_row · v_max: exact in a double while that stays below 2^53 such units (the bound
  // is itself computed with rounding, hence the margin of a factor 2).
  if (s_bits + v_bits > 60 ||
      std::ldexp(largest_row * v_max, s_bits + v_bits) >= std::ldexp(1.0, 52))
    return std::nullopt;

  for (const std::vector<double>& step : scores.steps) {
    std::vector<double> t(step.size());
    for (int64_t j = 0; j < p.heads_; ++j)
      for (int64_t q = 0; q < p.nq_; ++q)
        for (int64_t k = 0; k < p.nk_; ++k)
          t[static_cast<size_t>((j * p.nk_ + k) * p.nq_ + q)] =
              step[static_cast<size_t>((j * p.nq_ + q) * p.nk_ + k)];
    p.scores_t_.push_back(std::move(t));
  }
  p.v_index_ = layout_indices(graph, value_input.shape, value_layout);
  p.value_neuron_ = &value_neuron;
  p.value_input_ = &value_input;
  const bool timed = p.scores_timed_ || value_neuron.is_lif() ||
                     value_input.timing == ir::Timing::timed;
  const int64_t steps = timed ? graph.timesteps : 1;
  const int64_t width = p.heads_ * p.c_;
  p.sums_.assign(static_cast<size_t>(steps), std::vector<double>(static_cast<size_t>(width * p.nq_), 0.0));
  p.out_.shape = {width, p.nq_};
  p.out_.timing = timed ? ir::Timing::timed : ir::Timing::fixed;
  p.out_.steps = p.sums_;
  return p;
}

const ir::Trace& RoutedProduct::at_gain(double gain) {
  value_neuron_->fire(*value_input_, gain, v_next_);
  if (!started_) {
    v_now_.assign(v_next_.size(), std::vector<double>(v_index_.size(), 0.0));
    started_ = true;
  }
  const int64_t width = heads_ * c_;
  const auto out_steps = static_cast<int64_t>(sums_.size());
  const auto v_steps = static_cast<int64_t>(v_next_.size());
  for (int64_t t = 0; t < out_steps; ++t) {
    const int64_t vt = v_steps == 1 ? 0 : t;
    const std::vector<double>& next = v_next_[static_cast<size_t>(vt)];
    const std::vector<double>& now = v_now_[static_cast<size_t>(vt)];
    const std::vector<double>& st = scores_t_[scores_timed_ ? static_cast<size_t>(t) : 0];
    double* y = sums_[static_cast<size_t>(t)].data();
    for (size_t e = 0; e < next.size(); ++e) {
      const double dv = next[e] - now[e];
      if (dv == 0) continue;
      const int64_t at = v_index_[e];
      const int64_t k = at / width, col = at % width, head = col / c_;
      const double* s = st.data() + (head * nk_ + k) * nq_;
      double* row = y + col * nq_;
      for (int64_t q = 0; q < nq_; ++q) row[q] += s[q] * dv;
    }
  }
  std::swap(v_now_, v_next_);
  for (size_t t = 0; t < sums_.size(); ++t) {
    std::vector<double>& out = out_.steps[t];
    const std::vector<double>& sum = sums_[t];
    if (factor_ == 1.0) {
      std::copy(sum.begin(), sum.end(), out.begin());
    } else {
      for (size_t i = 0; i < sum.size(); ++i) out[i] = sum[i] * factor_;
    }
  }
  return out_;
}

}  // namespace frontend
