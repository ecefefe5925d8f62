#include "ir/kernels/fixed_synaptic.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <type_traits>

#include "ir/kernels/parallel.h"
#include "ir/kernels/simd_clones.h"

namespace ir::kernels {
namespace {

__extension__ typedef unsigned __int128 Uint128;

// Below this many outputs per group a conv2d accumulates plane by plane (depthwise and other
// narrow groups): an event's contiguous run of outputs would be too short to vectorise.
constexpr int64_t kChannelLastOutputs = 8;
// Rows of a linear's input accumulated by one task (they share its weight panel in cache).
constexpr int64_t kLinearRows = 8;

uint64_t magnitude(int64_t v) {
  return v < 0 ? uint64_t{0} - static_cast<uint64_t>(v) : static_cast<uint64_t>(v);
}

uint64_t max_magnitude(const int64_t* v, int64_t n) {
  uint64_t m = 0;
  for (int64_t i = 0; i < n; ++i) m = std::max(m, magnitude(v[i]));
  return m;
}

// a[0..n) += v * w[0..n): the work of one input event on a contiguous run of outputs. A spike
// (v = 1) adds the weights without multiplying.
template <class T>
[[gnu::always_inline]] inline void add_event(T* __restrict a, const T* __restrict w, T v,
                                             int64_t n) {
  if (v == 1) {
    for (int64_t o = 0; o < n; ++o) a[o] += w[o];
  } else {
    for (int64_t o = 0; o < n; ++o) a[o] += v * w[o];
  }
}

// The nonzero codes of each padded pixel of each group: pixel k of group g (k = row * wp + col of
// the padded image) holds entries [start[g * pixels + k], start[g * pixels + k + 1]) of
// (channel within the group, code).
template <class T>
struct PixelEvents {
  std::vector<int64_t> start;
  std::vector<int32_t> channel;
  std::vector<T> code;
};

template <class T>
void pixel_events(const FixedConvGeometry& g, const int64_t* x, const int64_t* pad_code,
                  PixelEvents<T>& ev) {
  const int64_t hp = g.height + 2 * g.padding, wp = g.width + 2 * g.padding;
  const int64_t cig = g.in_per_group(), pixels = hp * wp, image = g.height * g.width;
  ev.start.assign(static_cast<size_t>(g.groups * pixels + 1), 0);
  ev.channel.clear();
  ev.code.clear();
  size_t k = 0;
  for (int64_t grp = 0; grp < g.groups; ++grp)
    for (int64_t r = 0; r < hp; ++r)
      for (int64_t q = 0; q < wp; ++q) {
        const int64_t hi = r - g.padding, wi = q - g.padding;
        const bool inside = hi >= 0 && hi < g.height && wi >= 0 && wi < g.width;
        const int64_t* src = x + grp * cig * image + (inside ? hi * g.width + wi : 0);
        for (int64_t c = 0; c < cig; ++c) {
          const int64_t v = inside ? src[c * image] : pad_code[grp * cig + c];
          if (v == 0) continue;
          ev.channel.push_back(static_cast<int32_t>(c));
          ev.code.push_back(static_cast<T>(v));
        }
        ev.start[++k] = static_cast<int64_t>(ev.code.size());
      }
}

// Outputs accumulated in registers at once by conv_row_by_events: eight AVX2 registers.
template <class T>
constexpr int64_t kRegisterOutputs = 256 / sizeof(T);

// One output row r of group grp by events: for every output pixel, the nonzero codes under each
// tap add their weights to the group's contiguous outputs, kRegisterOutputs of them at a time
// held in registers (the rest through `a`). Writes acc's entries of that row.
template <class T>
[[gnu::always_inline]] inline void conv_row_by_events(const FixedConvGeometry& g,
                                                      const PixelEvents<T>& ev, const T* weights,
                                                      int64_t grp, int64_t r, T* a,
                                                      int64_t* acc) {
  constexpr int64_t K = kRegisterOutputs<T>;
  const int64_t wp = g.width + 2 * g.padding, pixels = (g.height + 2 * g.padding) * wp;
  const int64_t cog = g.out_per_group(), cig = g.in_per_group(), wo = g.out_w();
  const int64_t plane = g.plane(), taps = g.kernel_h * g.kernel_w;
  const T* group_weights = weights + grp * taps * cig * cog;
  const int64_t* start = ev.start.data() + grp * pixels;
  const int32_t* channel = ev.channel.data();
  const T* code = ev.code.data();
  for (int64_t q = 0; q < wo; ++q) {
    const int64_t corner = r * g.stride * wp + q * g.stride;
    int64_t o0 = 0;
    for (; o0 + K <= cog; o0 += K) {
      T sum[K] = {};
      for (int64_t i = 0; i < g.kernel_h; ++i)
        for (int64_t j = 0; j < g.kernel_w; ++j) {
          const int64_t pixel = corner + i * wp + j;
          const T* tap = group_weights + (i * g.kernel_w + j) * cig * cog + o0;
          for (int64_t e = start[pixel]; e < start[pixel + 1]; ++e) {
            const T* __restrict w = tap + channel[e] * cog;
            const T v = code[e];
            if (v == 1) {
              for (int64_t k = 0; k < K; ++k) sum[k] += w[k];
            } else {
              for (int64_t k = 0; k < K; ++k) sum[k] += v * w[k];
            }
          }
        }
      std::copy(sum, sum + K, a + o0);
    }
    if (o0 < cog) {
      std::fill(a + o0, a + cog, T{0});
      for (int64_t i = 0; i < g.kernel_h; ++i)
        for (int64_t j = 0; j < g.kernel_w; ++j) {
          const int64_t pixel = corner + i * wp + j;
          const T* tap = group_weights + (i * g.kernel_w + j) * cig * cog + o0;
          for (int64_t e = start[pixel]; e < start[pixel + 1]; ++e)
            add_event<T>(a + o0, tap + channel[e] * cog, code[e], cog - o0);
        }
    }
    int64_t* out = acc + grp * cog * plane + r * wo + q;
    for (int64_t o = 0; o < cog; ++o) out[o * plane] = a[o];
  }
}

// Integer SIMD pays off with AVX2 (8 int32 lanes, vpmulld); the default clone runs anywhere.
NEUROTILE_SIMD_CLONES void conv_row_by_events32(
    const FixedConvGeometry& g, const PixelEvents<int32_t>& ev, const int32_t* weights,
    int64_t grp, int64_t r, int32_t* a, int64_t* acc) {
  conv_row_by_events<int32_t>(g, ev, weights, grp, r, a, acc);
}
void conv_row_by_events64(const FixedConvGeometry& g, const PixelEvents<int64_t>& ev,
                          const int64_t* weights, int64_t grp, int64_t r, int64_t* a,
                          int64_t* acc) {
  conv_row_by_events<int64_t>(g, ev, weights, grp, r, a, acc);
}

// x [Ci][H][W] padded with pad_code into [Ci][Hp][Wp] as T.
template <class T>
void padded_planes(const FixedConvGeometry& g, const int64_t* x, const int64_t* pad_code,
                   std::vector<T>& xp) {
  const int64_t hp = g.height + 2 * g.padding, wp = g.width + 2 * g.padding;
  xp.resize(static_cast<size_t>(g.in_channels * hp * wp));
  for (int64_t c = 0; c < g.in_channels; ++c) {
    T* img = xp.data() + c * hp * wp;
    std::fill(img, img + hp * wp, static_cast<T>(pad_code[c]));
    const int64_t* src = x + c * g.height * g.width;
    for (int64_t r = 0; r < g.height; ++r)
      for (int64_t q = 0; q < g.width; ++q)
        img[(r + g.padding) * wp + q + g.padding] = static_cast<T>(src[r * g.width + q]);
  }
}

// Output channel o plane by plane: each nonzero tap adds its weight times the shifted padded
// input rows (contiguous for stride 1). Writes acc's plane of channel o.
template <class T>
[[gnu::always_inline]] inline void conv_channel_by_planes(const FixedConvGeometry& g,
                                                          const int64_t* weight, const T* xp,
                                                          int64_t o, T* a, int64_t* acc) {
  const int64_t hp = g.height + 2 * g.padding, wp = g.width + 2 * g.padding;
  const int64_t cig = g.in_per_group(), ho = g.out_h(), wo = g.out_w(), plane = g.plane();
  const int64_t grp = o / g.out_per_group(), s = g.stride;
  std::fill(a, a + plane, T{0});
  for (int64_t c = 0; c < cig; ++c) {
    const T* img = xp + (grp * cig + c) * hp * wp;
    for (int64_t i = 0; i < g.kernel_h; ++i)
      for (int64_t j = 0; j < g.kernel_w; ++j) {
        const int64_t tap = weight[((o * cig + c) * g.kernel_h + i) * g.kernel_w + j];
        if (tap == 0) continue;
        const T w = static_cast<T>(tap);
        for (int64_t r = 0; r < ho; ++r) {
          const T* __restrict src = img + (r * s + i) * wp + j;
          T* __restrict dst = a + r * wo;
          if (s == 1)
            for (int64_t q = 0; q < wo; ++q) dst[q] += w * src[q];
          else
            for (int64_t q = 0; q < wo; ++q) dst[q] += w * src[q * s];
        }
      }
  }
  std::copy(a, a + plane, acc + o * plane);
}

NEUROTILE_SIMD_CLONES void conv_channel_by_planes32(
    const FixedConvGeometry& g, const int64_t* weight, const int32_t* xp, int64_t o, int32_t* a,
    int64_t* acc) {
  conv_channel_by_planes<int32_t>(g, weight, xp, o, a, acc);
}
void conv_channel_by_planes64(const FixedConvGeometry& g, const int64_t* weight,
                              const int64_t* xp, int64_t o, int64_t* a, int64_t* acc) {
  conv_channel_by_planes<int64_t>(g, weight, xp, o, a, acc);
}

// Rows [r0, r1) of a linear over output columns [o0, o0 + width): each nonzero code adds its
// row of the transposed weights, kRegisterOutputs columns at a time held in registers. `ks` and
// `vs` (in entries each) collect a row's nonzero codes; `a` (width entries) the remainder.
template <class T>
[[gnu::always_inline]] inline void linear_block(const int64_t* x, int64_t in, int64_t out,
                                                const T* wt, int64_t r0, int64_t r1, int64_t o0,
                                                int64_t width, T* a, int64_t* ks, T* vs,
                                                int64_t* acc) {
  constexpr int64_t K = kRegisterOutputs<T>;
  for (int64_t r = r0; r < r1; ++r) {
    const int64_t* xr = x + r * in;
    int64_t events = 0;
    for (int64_t k = 0; k < in; ++k) {
      if (xr[k] == 0) continue;  // event-driven: a silent input adds nothing
      ks[events] = k;
      vs[events++] = static_cast<T>(xr[k]);
    }
    int64_t* out_row = acc + r * out + o0;
    int64_t c0 = 0;
    for (; c0 + K <= width; c0 += K) {
      T sum[K] = {};
      for (int64_t e = 0; e < events; ++e) {
        const T* __restrict w = wt + ks[e] * out + o0 + c0;
        const T v = vs[e];
        if (v == 1) {
          for (int64_t k = 0; k < K; ++k) sum[k] += w[k];
        } else {
          for (int64_t k = 0; k < K; ++k) sum[k] += v * w[k];
        }
      }
      std::copy(sum, sum + K, out_row + c0);
    }
    if (c0 < width) {
      std::fill(a, a + (width - c0), T{0});
      for (int64_t e = 0; e < events; ++e)
        add_event<T>(a, wt + ks[e] * out + o0 + c0, vs[e], width - c0);
      std::copy(a, a + (width - c0), out_row + c0);
    }
  }
}

NEUROTILE_SIMD_CLONES void linear_block32(const int64_t* x, int64_t in, int64_t out,
                                          const int32_t* wt, int64_t r0, int64_t r1, int64_t o0,
                                          int64_t width, int32_t* a, int64_t* ks, int32_t* vs,
                                          int64_t* acc) {
  linear_block<int32_t>(x, in, out, wt, r0, r1, o0, width, a, ks, vs, acc);
}
void linear_block64(const int64_t* x, int64_t in, int64_t out, const int64_t* wt, int64_t r0,
                    int64_t r1, int64_t o0, int64_t width, int64_t* a, int64_t* ks, int64_t* vs,
                    int64_t* acc) {
  linear_block<int64_t>(x, in, out, wt, r0, r1, o0, width, a, ks, vs, acc);
}

}  // namespace

bool fits_int32_sums(int64_t fan_in, uint64_t max_weight, uint64_t max_code) {
  const uint64_t limit = std::numeric_limits<int32_t>::max();
  if (fan_in < 0 || max_weight > limit || max_code > limit) return false;
  return static_cast<Uint128>(max_weight) * max_code * static_cast<uint64_t>(fan_in) <= limit;
}

FixedConvWeights::FixedConvWeights(const FixedConvGeometry& geometry, std::vector<int64_t> weight)
    : g_(geometry), weight_(std::move(weight)) {
  max_weight_ = max_magnitude(weight_.data(), static_cast<int64_t>(weight_.size()));
}

template <class T>
const std::vector<T>& FixedConvWeights::channel_last() const {
  std::vector<T>* slot = nullptr;
  if constexpr (std::is_same_v<T, int32_t>)
    slot = &channel_last32_;
  else
    slot = &channel_last64_;
  std::vector<T>& out = *slot;
  if (!out.empty() || weight_.empty()) return out;
  const int64_t cog = g_.out_per_group(), cig = g_.in_per_group();
  const int64_t kh = g_.kernel_h, kw = g_.kernel_w;
  out.resize(weight_.size());
  for (int64_t o = 0; o < g_.out_channels; ++o) {
    const int64_t grp = o / cog, oo = o % cog;
    for (int64_t c = 0; c < cig; ++c)
      for (int64_t i = 0; i < kh; ++i)
        for (int64_t j = 0; j < kw; ++j)
          out[static_cast<size_t>((((grp * kh + i) * kw + j) * cig + c) * cog + oo)] =
              static_cast<T>(weight_[static_cast<size_t>(((o * cig + c) * kh + i) * kw + j)]);
  }
  return out;
}

template <class T>
void FixedConvWeights::sums_as(const int64_t* x, const int64_t* pad_code, int64_t* acc) const {
  const double macs = static_cast<double>(g_.out_channels * g_.plane() * g_.fan_in());
  const int workers = parallel_workers();
  if (g_.out_per_group() >= kChannelLastOutputs) {
    const std::vector<T>& weights = channel_last<T>();
    PixelEvents<T> ev;
    pixel_events<T>(g_, x, pad_code, ev);
    std::vector<std::vector<T>> scratch(static_cast<size_t>(workers));
    const int64_t ho = g_.out_h();
    // Task = (group, output row): each writes its own row of every output channel of its group.
    parallel_tasks(g_.groups * ho, macs, workers, [&](int64_t task, int worker) {
      std::vector<T>& a = scratch[static_cast<size_t>(worker)];
      a.resize(static_cast<size_t>(g_.out_per_group()));
      if constexpr (std::is_same_v<T, int32_t>)
        conv_row_by_events32(g_, ev, weights.data(), task / ho, task % ho, a.data(), acc);
      else
        conv_row_by_events64(g_, ev, weights.data(), task / ho, task % ho, a.data(), acc);
    });
    return;
  }
  std::vector<T> xp;
  padded_planes<T>(g_, x, pad_code, xp);
  std::vector<std::vector<T>> scratch(static_cast<size_t>(workers));
  // Task = output channel: each writes its own plane.
  parallel_tasks(g_.out_channels, macs, workers, [&](int64_t o, int worker) {
    std::vector<T>& a = scratch[static_cast<size_t>(worker)];
    a.resize(static_cast<size_t>(g_.plane()));
    if constexpr (std::is_same_v<T, int32_t>)
      conv_channel_by_planes32(g_, weight_.data(), xp.data(), o, a.data(), acc);
    else
      conv_channel_by_planes64(g_, weight_.data(), xp.data(), o, a.data(), acc);
  });
}

void FixedConvWeights::sums(const int64_t* x, const int64_t* pad_code, int64_t* acc) const {
  const uint64_t max_code =
      std::max(max_magnitude(x, g_.in_channels * g_.height * g_.width),
               g_.padding > 0 ? max_magnitude(pad_code, g_.in_channels) : uint64_t{0});
  if (fits_int32_sums(g_.fan_in(), max_weight_, max_code))
    sums_as<int32_t>(x, pad_code, acc);
  else
    sums_as<int64_t>(x, pad_code, acc);
}

namespace {

// What a transposition found in its columns.
struct ColumnFacts {
  int64_t max_abs = 0;    // max |w| (int32 pass)
  bool beyond32 = false;  // some |w| > 2^31 - 1: transpose into int64 instead
  bool fraction = false;  // some w is not an integer in [-2^63, 2^63)
};

// wt[k * out + o] = w[o * in + k] for o in [o0, o1), in tiles that keep both sides in cache,
// checking on the way that every w is an integer (so the weights are read once).
template <class T>
[[gnu::always_inline]] inline ColumnFacts transpose_columns(const double* w, int64_t in,
                                                            int64_t out, int64_t o0, int64_t o1,
                                                            T* wt) {
  constexpr int64_t kTile = 64;
  constexpr double kTwo52 = 0x1p52;  // every double from 2^52 up is an integer
  constexpr double kTop = std::is_same_v<T, int32_t>
                              ? static_cast<double>(std::numeric_limits<int32_t>::max())
                              : 0x1p63;
  int64_t max_abs = 0;
  int beyond = 0, fraction = 0;
  for (int64_t k0 = 0; k0 < in; k0 += kTile) {
    const int64_t k1 = std::min(in, k0 + kTile);
    for (int64_t o = o0; o < o1; ++o)
      for (int64_t k = k0; k < k1; ++k) {  // bitwise operators: no branches
        const double v = w[o * in + k];
        const double a = std::fabs(v);
        fraction |= static_cast<int>(!((a >= kTwo52) | ((a + kTwo52) - kTwo52 == a)));
        const bool fits = std::is_same_v<T, int32_t> ? a <= kTop : (v >= -0x1p63) & (v < kTop);
        beyond |= static_cast<int>(!fits);
        const T code = static_cast<T>(fits ? v : 0.0);
        wt[k * out + o] = code;
        if constexpr (std::is_same_v<T, int32_t>)
          max_abs = std::max<int64_t>(max_abs, code < 0 ? -int64_t{code} : code);
      }
  }
  return {max_abs, std::is_same_v<T, int32_t> && beyond != 0,
          fraction != 0 || (!std::is_same_v<T, int32_t> && beyond != 0)};
}

NEUROTILE_SIMD_CLONES ColumnFacts transpose_columns32(const double* w, int64_t in, int64_t out,
                                                      int64_t o0, int64_t o1, int32_t* wt) {
  return transpose_columns<int32_t>(w, in, out, o0, o1, wt);
}

// The transposed weights as T and what the transposition found over all columns.
template <class T>
ColumnFacts transpose_weights(const double* w, int64_t in, int64_t out, std::vector<T>& wt) {
  constexpr int64_t kColumns = 64;
  wt.resize(static_cast<size_t>(in * out));
  const int64_t tasks = (out + kColumns - 1) / kColumns;
  std::vector<ColumnFacts> facts(static_cast<size_t>(tasks));
  const double macs = static_cast<double>(in) * static_cast<double>(out);
  // Task = a block of output columns: each writes its own columns of every row of wt.
  parallel_tasks(tasks, macs, parallel_workers(), [&](int64_t task, int) {
    const int64_t o0 = task * kColumns, o1 = std::min(out, o0 + kColumns);
    if constexpr (std::is_same_v<T, int32_t>)
      facts[static_cast<size_t>(task)] = transpose_columns32(w, in, out, o0, o1, wt.data());
    else
      facts[static_cast<size_t>(task)] = transpose_columns<T>(w, in, out, o0, o1, wt.data());
  });
  ColumnFacts all;
  for (const ColumnFacts& f : facts) {
    all.max_abs = std::max(all.max_abs, f.max_abs);
    all.beyond32 = all.beyond32 || f.beyond32;
    all.fraction = all.fraction || f.fraction;
  }
  return all;
}

}  // namespace

FixedLinearWeights::FixedLinearWeights(int64_t in, int64_t out, const double* weight)
    : in_(in), out_(out) {
  ColumnFacts facts = transpose_weights<int32_t>(weight, in, out, transposed32_);
  max_weight_ = static_cast<uint64_t>(facts.max_abs);
  if (facts.beyond32) {
    transposed32_.clear();
    facts = transpose_weights<int64_t>(weight, in, out, transposed64_);
    max_weight_ = max_magnitude(transposed64_.data(), in * out);
  }
  integers_ = !facts.fraction;
}

template <class T>
const std::vector<T>& FixedLinearWeights::transposed() const {
  if constexpr (std::is_same_v<T, int32_t>) {
    return transposed32_;
  } else {
    if (transposed64_.empty()) transposed64_.assign(transposed32_.begin(), transposed32_.end());
    return transposed64_;
  }
}

template <class T>
void FixedLinearWeights::sums_as(const int64_t* x, int64_t rows, int64_t* acc) const {
  const std::vector<T>& wt = transposed<T>();
  const int workers = parallel_workers();
  struct Scratch {
    std::vector<T> a, vs;
    std::vector<int64_t> ks;
  };
  std::vector<Scratch> scratch(static_cast<size_t>(workers));
  const int64_t blocks = (rows + kLinearRows - 1) / kLinearRows, panels = panel_count(out_);
  const double macs = static_cast<double>(rows) * static_cast<double>(in_ * out_);
  // Task = (block of rows, panel of output columns): each writes its own block of acc.
  parallel_tasks(blocks * panels, macs, workers, [&](int64_t task, int worker) {
    const int64_t r0 = (task / panels) * kLinearRows, r1 = std::min(rows, r0 + kLinearRows);
    const int64_t o0 = (task % panels) * kPanelColumns;
    const int64_t width = std::min(kPanelColumns, out_ - o0);
    Scratch& sc = scratch[static_cast<size_t>(worker)];
    sc.a.resize(static_cast<size_t>(width));
    sc.ks.resize(static_cast<size_t>(in_));
    sc.vs.resize(static_cast<size_t>(in_));
    if constexpr (std::is_same_v<T, int32_t>)
      linear_block32(x, in_, out_, wt.data(), r0, r1, o0, width, sc.a.data(), sc.ks.data(),
                     sc.vs.data(), acc);
    else
      linear_block64(x, in_, out_, wt.data(), r0, r1, o0, width, sc.a.data(), sc.ks.data(),
                     sc.vs.data(), acc);
  });
}

void FixedLinearWeights::sums(const int64_t* x, int64_t rows, int64_t* acc) const {
  const bool narrow =
      !transposed32_.empty() && fits_int32_sums(in_, max_weight_, max_magnitude(x, rows * in_));
  if (narrow)
    sums_as<int32_t>(x, rows, acc);
  else
    sums_as<int64_t>(x, rows, acc);
}

}  // namespace ir::kernels
