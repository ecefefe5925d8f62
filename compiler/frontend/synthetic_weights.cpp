#include "compiler/frontend/synthetic_weights.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "ir/kernels/parallel.h"

#include "ir/error.h"
#include "ir/fnv1a.h"

namespace frontend {

double Random::uniform() {
  // 53 random bits -> [0, 1), the same on every platform.
  return static_cast<double>(engine_() >> 11) * 0x1.0p-53;
}

double Random::uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

double Random::normal() {
  const double u1 = 1.0 - uniform();  // (0, 1]
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}


namespace {

double unit_of(uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

// Box-Muller of two engine outputs, as Random::normal computes it.
double box_muller(uint64_t first, uint64_t second) {
  const double u1 = 1.0 - unit_of(first);
  const double u2 = unit_of(second);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

}  // namespace

void Random::fill_normal(double scale, double* out, int64_t n) {
  constexpr int64_t kChunk = int64_t{1} << 16;  // draws per task
  constexpr int64_t kBatch = kChunk * 8;        // draws whose engine outputs are made at once
  // The engine runs one batch ahead: task 0 of each batch's tasks draws the next batch's engine
  // outputs into the other buffer while the remaining tasks transform this batch, so the engine
  // (the only part in order) and the transforms share the cores. The engine still makes every
  // output in order, one batch after another.
  std::vector<uint64_t> bits[2];
  const auto draw = [&](int64_t start, std::vector<uint64_t>& into) {
    into.resize(static_cast<size_t>(2 * std::min(kBatch, n - start)));
    for (uint64_t& b : into) b = engine_();
  };
  if (n > 0) draw(0, bits[0]);
  for (int64_t start = 0, batch = 0; start < n; start += kBatch, ++batch) {
    const int64_t count = std::min(kBatch, n - start);
    const std::vector<uint64_t>& now = bits[batch % 2];
    std::vector<uint64_t>& next = bits[(batch + 1) % 2];
    const bool more = start + kBatch < n;
    const int64_t first_transform = more ? 1 : 0;
    const int64_t tasks = first_transform + (count + kChunk - 1) / kChunk;
    // Each transform costs about as much as a few tens of multiply-adds.
    ir::kernels::parallel_tasks(tasks, 30.0 * static_cast<double>(count),
                                ir::kernels::parallel_workers(), [&](int64_t task, int) {
      if (task < first_transform) {
        draw(start + kBatch, next);
        return;
      }
      const int64_t lo = (task - first_transform) * kChunk, hi = std::min(count, lo + kChunk);
      for (int64_t i = lo; i < hi; ++i)
        out[start + i] = scale * box_muller(now[static_cast<size_t>(2 * i)],
                                            now[static_cast<size_t>(2 * i + 1)]);
    });
  }
}

uint64_t Random::below(uint64_t n) { return n == 0 ? 0 : engine_() % n; }

namespace {

// A per-key stream, so a tensor does not change when another tensor is added to the model.
uint64_t key_seed(uint64_t seed, const std::string& key) {
  // FNV-1a from the seed mixed into 1469598103934665603, not the FNV basis (a digit shorter):
  // every synthetic checkpoint's weights derive from this start, so it stays.
  return ir::fnv1a64(key, 1469598103934665603ull ^ seed);
}

int64_t fan_in(const ir::Shape& shape) {
  int64_t f = 1;
  for (size_t i = 1; i < shape.size(); ++i) f *= shape[i];
  return std::max<int64_t>(f, 1);
}

}  // namespace

ir::Tensor randomized_hadamard(int64_t n, Random& random) {
  int64_t block = 1;
  while (n % (block * 2) == 0) block *= 2;
  ir::Tensor t = ir::make_tensor({n, n});
  const double norm = 1.0 / std::sqrt(static_cast<double>(block));
  std::vector<int64_t> perm(static_cast<size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  for (int64_t i = n - 1; i > 0; --i)
    std::swap(perm[static_cast<size_t>(i)],
              perm[random.below(static_cast<uint64_t>(i + 1))]);
  std::vector<double> row_sign(static_cast<size_t>(n)), col_sign(static_cast<size_t>(n));
  for (auto& s : row_sign) s = random.uniform() < 0.5 ? -1.0 : 1.0;
  for (auto& s : col_sign) s = random.uniform() < 0.5 ? -1.0 : 1.0;
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t j = 0; j < n; ++j) {
      const int64_t pj = perm[static_cast<size_t>(j)];
      if (i / block != pj / block) continue;
      // Sylvester Hadamard entry: (-1)^popcount(a & b).
      const int sign = __builtin_popcountll(static_cast<uint64_t>((i % block) & (pj % block))) & 1;
      t.data[static_cast<size_t>(i * n + j)] =
          (sign ? -1.0 : 1.0) * norm * row_sign[static_cast<size_t>(i)] *
          col_sign[static_cast<size_t>(j)];
    }
  }
  return t;
}

SyntheticParams::SyntheticParams(uint64_t seed, bool sie_training_form)
    : seed_(seed), sie_training_form_(sie_training_form) {}

bool SyntheticParams::has(const std::string& key) const {
  // The builder asks for H2 to learn the SIE form.
  if (key.ends_with(".attention.H2")) return sie_training_form_;
  return true;
}

ir::Tensor SyntheticParams::take(const std::string& key, const ir::Shape& shape, ParamRole role) {
  auto it = made_.find(key);
  if (it != made_.end() && it->second.shape != shape)
    throw ir::Error("synthetic weight '" + key + "' requested as " + ir::shape_string(shape) +
                    " and as " + ir::shape_string(it->second.shape));
  ir::Tensor t = make(key, shape, role);
  // Stored as float32 numbers, as a trained checkpoint would be (rounded on every core: each
  // value alone).
  constexpr int64_t kChunk = int64_t{1} << 18;
  const auto size = static_cast<int64_t>(t.data.size());
  ir::kernels::parallel_tasks((size + kChunk - 1) / kChunk, static_cast<double>(size),
                              ir::kernels::parallel_workers(), [&](int64_t task, int) {
    const int64_t hi = std::min(size, (task + 1) * kChunk);
    for (int64_t i = task * kChunk; i < hi; ++i) {
      double& v = t.data[static_cast<size_t>(i)];
      v = static_cast<double>(static_cast<float>(v));
    }
  });
  if (it == made_.end()) made_.emplace(key, ir::Tensor{t.shape, t.dtype, {}});
  return t;
}

ir::Tensor SyntheticParams::make(const std::string& key, const ir::Shape& shape, ParamRole role) {
  Random random(key_seed(seed_, key));
  ir::Tensor t = ir::make_tensor(shape);
  auto fill = [&](auto draw) {
    for (double& v : t.data) v = draw();
  };
  switch (role) {
    case ParamRole::conv_weight:
    case ParamRole::linear_weight: {
      const double std = 1.0 / std::sqrt(static_cast<double>(fan_in(shape)));
      random.fill_normal(std, t.data.data(), static_cast<int64_t>(t.data.size()));
      break;
    }
    case ParamRole::bias: fill([&] { return random.uniform(-0.05, 0.05); }); break;
    case ParamRole::bn_weight: fill([&] { return random.uniform(0.8, 1.2); }); break;
    case ParamRole::bn_residual_weight: fill([&] { return random.uniform(0.08, 0.12); }); break;
    case ParamRole::bn_bias: fill([&] { return random.uniform(-0.1, 0.1); }); break;
    case ParamRole::bn_mean: break;
    case ParamRole::bn_var: fill([] { return 1.0; }); break;
    case ParamRole::norm_weight: fill([&] { return random.uniform(0.9, 1.1); }); break;
    case ParamRole::norm_bias: break;
    case ParamRole::embedding:
      random.fill_normal(1.0, t.data.data(), static_cast<int64_t>(t.data.size()));
      break;
    case ParamRole::gamma: fill([&] { return random.uniform(0.2, 0.6); }); break;
    case ParamRole::action_tokens:
      random.fill_normal(1.2, t.data.data(), static_cast<int64_t>(t.data.size()));
      break;
    case ParamRole::orthogonal: {
      if (shape.size() == 2) {
        t = randomized_hadamard(shape[0], random);
      } else {
        const int64_t n = shape[1];
        for (int64_t b = 0; b < shape[0]; ++b) {
          const ir::Tensor block = randomized_hadamard(n, random);
          std::copy(block.data.begin(), block.data.end(),
                    t.data.begin() + static_cast<std::ptrdiff_t>(b * n * n));
        }
      }
      break;
    }
  }
  return t;
}

}  // namespace frontend
