// 2-D convolution of one [C, H, W] image (docs/ir.md `conv2d`): im2col + GEMM per group.
#pragma once

#include <cstdint>

#include "ir/kernels/node_run.h"

namespace ir::kernels {

struct Conv2dGeometry {
  int64_t in_channels = 0, height = 0, width = 0;
  int64_t out_channels = 0, kernel_h = 0, kernel_w = 0;
  int64_t stride = 1, padding = 0, groups = 1;
  int64_t out_height = 0, out_width = 0;

  // Dense MACs of one execution: Co * Ho * Wo * (Ci / g) * kh * kw.
  double dense_macs() const;
};

// y [Co, Ho, Wo] = cross-correlation of x [Ci, H, W] with weight [Co, Ci/g, kh, kw] as
// torch.nn.functional.conv2d, plus bias [Co] when not null; the border is padded with
// pad_value[c] for input channel c (zeros when pad_value is null).
template <class S>
void conv2d(const Conv2dGeometry& g, const S* x, const S* weight, const S* bias,
            const S* pad_value, S* y);

// The `conv2d` op: validates shapes and attributes, computes, counts ACs or MACs.
void run_conv2d(NodeRun& run);

}  // namespace ir::kernels
