#include "ir/kernels/conv2d.h"

#include <algorithm>
#include <vector>

#include "ir/kernels/eigen_maps.h"
#include "ir/kernels/parallel.h"

namespace ir::kernels {

double Conv2dGeometry::dense_macs() const {
  return static_cast<double>(out_channels) * static_cast<double>(out_height * out_width) *
         static_cast<double>(in_channels / groups) * static_cast<double>(kernel_h * kernel_w);
}

namespace {

// Output positions per task: the column matrix of a chunk stays about 1 MB (float), so it is
// cache-resident and each thread's buffer is small.
int64_t chunk_positions(int64_t depth, int64_t plane) {
  const int64_t target = std::max<int64_t>(64, (int64_t{1} << 18) / std::max<int64_t>(depth, 1));
  return std::min(plane, (target + 15) / 16 * 16);
}

// cols [(c, i, j), p - p0] for output positions [p0, p0 + count) of the `cig` input channels
// starting at channel c0.
template <class S>
void im2col(const Conv2dGeometry& g, const S* x, const S* pad_value, int64_t c0, int64_t cig,
            int64_t p0, int64_t count, S* cols) {
  for (int64_t c = 0; c < cig; ++c) {
    const int64_t ci = c0 + c;
    const S pad = pad_value ? pad_value[ci] : S(0);
    const S* image = x + ci * g.height * g.width;
    for (int64_t i = 0; i < g.kernel_h; ++i)
      for (int64_t j = 0; j < g.kernel_w; ++j) {
        S* row = cols + ((c * g.kernel_h + i) * g.kernel_w + j) * count;
        int64_t ho = p0 / g.out_width, wo = p0 % g.out_width;
        for (int64_t q = 0; q < count; ++q) {
          const int64_t hi = ho * g.stride - g.padding + i, wi = wo * g.stride - g.padding + j;
          const bool inside = hi >= 0 && hi < g.height && wi >= 0 && wi < g.width;
          row[q] = inside ? image[hi * g.width + wi] : pad;
          if (++wo == g.out_width) {
            wo = 0;
            ++ho;
          }
        }
      }
  }
}

// A depthwise convolution (one input and one output channel per group) computed directly: an
// im2col matrix would cost more to build than the products it feeds. Per output, the taps are
// accumulated in (i, j) order.
template <class S>
void depthwise_conv2d(const Conv2dGeometry& g, const S* x, const S* weight, const S* pad_value,
                      S* y) {
  const int64_t plane = g.out_height * g.out_width, taps = g.kernel_h * g.kernel_w;
  parallel_tasks(g.in_channels, g.dense_macs(), parallel_workers(), [&](int64_t c, int) {
    const S pad = pad_value ? pad_value[c] : S(0);
    const S* image = x + c * g.height * g.width;
    const S* w = weight + c * taps;
    S* out = y + c * plane;
    std::fill(out, out + plane, S(0));
    for (int64_t i = 0; i < g.kernel_h; ++i)
      for (int64_t j = 0; j < g.kernel_w; ++j) {
        const S tap = w[i * g.kernel_w + j];
        // Output columns whose input column j + wo s - padding lies inside the image.
        int64_t lo = 0, hi = g.out_width;
        while (lo < hi && lo * g.stride - g.padding + j < 0) ++lo;
        while (hi > lo && (hi - 1) * g.stride - g.padding + j >= g.width) --hi;
        for (int64_t ho = 0; ho < g.out_height; ++ho) {
          S* row = out + ho * g.out_width;
          const int64_t r = ho * g.stride - g.padding + i;
          if (r < 0 || r >= g.height) {
            for (int64_t wo = 0; wo < g.out_width; ++wo) row[wo] += tap * pad;
            continue;
          }
          const int64_t base = r * g.width - g.padding + j;
          for (int64_t wo = 0; wo < lo; ++wo) row[wo] += tap * pad;
          for (int64_t wo = lo; wo < hi; ++wo) row[wo] += tap * image[base + wo * g.stride];
          for (int64_t wo = hi; wo < g.out_width; ++wo) row[wo] += tap * pad;
        }
      }
  });
}

}  // namespace

template <class S>
void conv2d(const Conv2dGeometry& g, const S* x, const S* weight, const S* bias,
            const S* pad_value, S* y) {
  const int64_t cig = g.in_channels / g.groups, cog = g.out_channels / g.groups;
  const int64_t depth = cig * g.kernel_h * g.kernel_w;
  const int64_t plane = g.out_height * g.out_width;
  // A 1x1 stride-1 convolution without padding reads the image itself as its column matrix.
  const bool pointwise =
      g.kernel_h == 1 && g.kernel_w == 1 && g.stride == 1 && g.padding == 0;
  if (cig == 1 && cog == 1) {
    depthwise_conv2d(g, x, weight, pad_value, y);
    if (bias)
      for (int64_t co = 0; co < g.out_channels; ++co)
        for (int64_t p = 0; p < plane; ++p) y[co * plane + p] += bias[co];
    return;
  }
  const int64_t chunk = chunk_positions(depth, plane);
  const int64_t chunks = (plane + chunk - 1) / chunk;
  const int workers = parallel_workers();
  std::vector<std::vector<S>> buffers(static_cast<size_t>(workers));
  // Tasks are (group, chunk of output positions); each writes its own block of y.
  parallel_tasks(g.groups * chunks, g.dense_macs(), workers, [&](int64_t task, int worker) {
    const int64_t group = task / chunks, p0 = (task % chunks) * chunk;
    const int64_t count = std::min(chunk, plane - p0);
    MatrixView<S> w(weight + group * cog * depth, cog, depth);
    MutableStridedView<S> out(y + group * cog * plane + p0, cog, count,
                              Eigen::OuterStride<>(plane));
    if (pointwise) {
      StridedView<S> cols(x + group * cig * plane + p0, depth, count, Eigen::OuterStride<>(plane));
      out.noalias() = w * cols;
    } else {
      std::vector<S>& buffer = buffers[static_cast<size_t>(worker)];
      buffer.resize(static_cast<size_t>(depth * count));
      im2col(g, x, pad_value, group * cig, cig, p0, count, buffer.data());
      MatrixView<S> cols(buffer.data(), depth, count);
      out.noalias() = w * cols;
    }
    if (bias)
      for (int64_t o = 0; o < cog; ++o)
        for (int64_t q = 0; q < count; ++q) out(o, q) += bias[group * cog + o];
  });
}

template void conv2d<float>(const Conv2dGeometry&, const float*, const float*, const float*,
                            const float*, float*);
template void conv2d<double>(const Conv2dGeometry&, const double*, const double*,
                             const double*, const double*, double*);

namespace {

Conv2dGeometry conv2d_geometry(const NodeRun& run, const Tensor& weight) {
  const Shape& xs = run.input(0).shape;
  if (xs.size() != 3)
    throw Error("input has shape " + shape_string(xs) + "; conv2d takes one image [C, H, W]");
  if (weight.shape.size() != 4)
    throw Error("weight has shape " + shape_string(weight.shape) +
                "; conv2d expects [Co, Ci/groups, kh, kw]");
  Conv2dGeometry g;
  g.in_channels = xs[0];
  g.height = xs[1];
  g.width = xs[2];
  g.out_channels = weight.shape[0];
  g.kernel_h = weight.shape[2];
  g.kernel_w = weight.shape[3];
  g.stride = run.node.attrs.get_int("stride");
  g.padding = run.node.attrs.get_int("padding");
  g.groups = run.node.attrs.get_int("groups", 1);
  if (g.stride < 1) throw Error("stride " + std::to_string(g.stride) + " must be at least 1");
  if (g.padding < 0) throw Error("padding " + std::to_string(g.padding) + " must be >= 0");
  if (g.groups < 1 || g.in_channels % g.groups != 0 || g.out_channels % g.groups != 0)
    throw Error("groups " + std::to_string(g.groups) + " must divide the " +
                std::to_string(g.in_channels) + " input and " +
                std::to_string(g.out_channels) + " output channels");
  if (weight.shape[1] != g.in_channels / g.groups)
    throw Error("weight has shape " + shape_string(weight.shape) + " but the input has " +
                std::to_string(g.in_channels) + " channels in " + std::to_string(g.groups) +
                " group(s): expected weight.shape[1] = " +
                std::to_string(g.in_channels / g.groups));
  const int64_t span_h = g.height + 2 * g.padding - g.kernel_h;
  const int64_t span_w = g.width + 2 * g.padding - g.kernel_w;
  if (span_h < 0 || span_w < 0)
    throw Error("kernel " + std::to_string(g.kernel_h) + "x" + std::to_string(g.kernel_w) +
                " is larger than the padded input " + shape_string(xs));
  g.out_height = span_h / g.stride + 1;
  g.out_width = span_w / g.stride + 1;
  return g;
}

}  // namespace

void run_conv2d(NodeRun& run) {
  run.expect_inputs(1, 1);
  const Tensor& weight = run.param("weight");
  const Tensor* bias = run.optional_param("bias");
  const Conv2dGeometry g = conv2d_geometry(run, weight);
  if (bias && bias->shape != Shape{g.out_channels})
    throw Error("bias has shape " + shape_string(bias->shape) + ", expected [" +
                std::to_string(g.out_channels) + "]");
  std::vector<double> pad_value;
  if (run.node.attrs.has("pad_value")) {
    pad_value = run.node.attrs.get_floats("pad_value");
    if (static_cast<int64_t>(pad_value.size()) != g.in_channels)
      throw Error("pad_value has " + std::to_string(pad_value.size()) +
                  " entries; give one per input channel (" + std::to_string(g.in_channels) +
                  ")");
  }
  with_scalar(run.precision, [&]<class S>() {
    const Array<S> w(weight.data), b = param_array<S>(bias), pad(pad_value);
    for_each_step<S>(run, {g.out_channels, g.out_height, g.out_width}, [&](int64_t t, S* y) {
      const Array<S> x(run.input(0).at(t));
      conv2d<S>(g, x.data(), w.data(), bias ? b.data() : nullptr,
                pad_value.empty() ? nullptr : pad.data(), y);
      count_synaptic(run.stats, run.input_value(0), run.input(0).at(t), g.dense_macs());
    });
  });
  run.stats.dense_macs = g.dense_macs();
}

}  // namespace ir::kernels
