// The weighted sums of the fixed-point conv2d and linear (docs/ir.md, "Fixed-point form"): exact
// int64 sums of integer weights times integer input codes, accumulated event by event over the
// nonzero codes (spike and multispike inputs are mostly zero; a silent input adds nothing,
// Eq. layer_sops counts only the events). Integer addition is associative, so the order of the
// sum is free: the kernels visit events in whatever order is fast, split the outputs into tasks
// fixed by the geometry (ir/kernels/parallel.h) and accumulate in int32 when the largest
// possible partial sum, fan-in x max|weight| x max|code|, fits 31 bits, else in int64.
#pragma once

#include <cstdint>
#include <vector>

namespace ir::kernels {

// A conv2d over x [Ci, H, W] with weight [Co, Ci/groups, kh, kw], square stride and padding.
struct FixedConvGeometry {
  int64_t in_channels = 0, height = 0, width = 0;
  int64_t out_channels = 0, kernel_h = 0, kernel_w = 0;
  int64_t stride = 1, padding = 0, groups = 1;

  int64_t in_per_group() const { return in_channels / groups; }
  int64_t out_per_group() const { return out_channels / groups; }
  int64_t out_h() const { return (height + 2 * padding - kernel_h) / stride + 1; }
  int64_t out_w() const { return (width + 2 * padding - kernel_w) / stride + 1; }
  int64_t plane() const { return out_h() * out_w(); }
  int64_t fan_in() const { return in_per_group() * kernel_h * kernel_w; }
};

// A conv2d's integer weights, rearranged once per node run for conv2d_sums.
class FixedConvWeights {
 public:
  // `weight` is [Co][Ci/groups][kh][kw] in row-major order; the geometry must be consistent.
  FixedConvWeights(const FixedConvGeometry& geometry, std::vector<int64_t> weight);

  // acc[o * plane + r * out_w + q] = sum over c, i, j of weight[o][c][i][j] *
  // xp[g * Ci/groups + c][r * stride + i][q * stride + j], g = o / (Co/groups), where xp is
  // x [Ci][H][W] padded on every side with `padding` pixels of pad_code[channel]: exact int64.
  void sums(const int64_t* x, const int64_t* pad_code, int64_t* acc) const;

  const FixedConvGeometry& geometry() const { return g_; }

 private:
  template <class T>
  void sums_as(const int64_t* x, const int64_t* pad_code, int64_t* acc) const;
  template <class T>
  const std::vector<T>& channel_last() const;

  FixedConvGeometry g_;
  std::vector<int64_t> weight_;  // as given
  uint64_t max_weight_ = 0;      // max |weight|
  // [g][i][j][c][o]: each tap's weights to the group's outputs contiguous (the event path),
  // filled on first use by sums (which is therefore not to be called concurrently on one object).
  mutable std::vector<int32_t> channel_last32_;
  mutable std::vector<int64_t> channel_last64_;
};

// A linear's integer weights [out][in], rearranged once per node run for linear_sums.
class FixedLinearWeights {
 public:
  // `weight` holds out * in numbers, row-major: integers, as a fixed-point node's parameter
  // stores them; integers() says whether they all were (sums are meaningless otherwise).
  FixedLinearWeights(int64_t in, int64_t out, const double* weight);

  // Whether every weight is an integer in [-2^63, 2^63).
  bool integers() const { return integers_; }

  // acc[r * out + o] = sum over k of x[r * in + k] * weight[o][k] for r in [0, rows): exact int64.
  void sums(const int64_t* x, int64_t rows, int64_t* acc) const;

 private:
  template <class T>
  void sums_as(const int64_t* x, int64_t rows, int64_t* acc) const;
  template <class T>
  const std::vector<T>& transposed() const;

  int64_t in_ = 0, out_ = 0;
  uint64_t max_weight_ = 0;
  bool integers_ = true;
  // [in][out]: the narrow copy when every weight fits int32; the wide one filled on first use.
  std::vector<int32_t> transposed32_;
  mutable std::vector<int64_t> transposed64_;
};

// Whether every partial sum of `fan_in` products of |weight| <= max_weight and |code| <=
// max_code fits a signed 32-bit integer (so int32 accumulation is exact).
bool fits_int32_sums(int64_t fan_in, uint64_t max_weight, uint64_t max_code);

}  // namespace ir::kernels
