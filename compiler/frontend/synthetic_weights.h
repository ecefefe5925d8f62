// Deterministic synthetic weights for any model config: a ParamSource that makes up every tensor
// the builder asks for, by role (docs/model.md, "Synthetic checkpoints"). BN statistics come out as
// placeholders (mean 0, var 1) until calibrate_batchnorm (synthetic_checkpoint.h) sets them.
#pragma once

#include <cstdint>
#include <map>
#include <random>
#include <string>

#include "compiler/frontend/param_source.h"

namespace frontend {

// A portable pseudo-random stream: std::mt19937_64 with our own mapping to floats, because the
// standard distributions differ between library implementations.
class Random {
 public:
  explicit Random(uint64_t seed) : engine_(seed) {}
  double uniform();                        // [0, 1)
  double uniform(double lo, double hi);    // [lo, hi)
  double normal();                         // N(0, 1), Box-Muller
  // n draws of scale · normal(), the same numbers in the same order as n calls; the engine runs
  // in order one batch ahead, beside the Box-Muller transforms (the logarithms and cosines) of
  // the batch before, which run on all cores.
  void fill_normal(double scale, double* out, int64_t n);
  uint64_t below(uint64_t n);              // [0, n)

 private:
  std::mt19937_64 engine_;
};

class SyntheticParams : public ParamSource {
 public:
  // `sie_training_form`: make the raw transforms H~ of SmoothSpike's training form (randomised
  // Hadamard matrices), so that the SIE keeps its orthogonal ops until the compiler folds them.
  SyntheticParams(uint64_t seed, bool sie_training_form);

  ir::Tensor take(const std::string& key, const ir::Shape& shape, ParamRole role) override;
  bool has(const std::string& key) const override;

  // Every tensor made so far, in checkpoint shapes, with its shape and dtype but no data: the
  // values went to the caller of take (a model's weights are a gigabyte of doubles, so they are
  // not kept twice). A key taken again is made again, from its own stream: the same values.
  const std::map<std::string, ir::Tensor>& made() const { return made_; }

 private:
  ir::Tensor make(const std::string& key, const ir::Shape& shape, ParamRole role);

  uint64_t seed_;
  bool sie_training_form_;
  std::map<std::string, ir::Tensor> made_;  // shapes and dtypes only
};

// A randomised Hadamard matrix of order n (random row signs, random column signs, columns
// permuted): block-diagonal Sylvester blocks of the largest power of two dividing n, scaled to be
// orthogonal. Exactly orthogonal before msign.
ir::Tensor randomized_hadamard(int64_t n, Random& random);

}  // namespace frontend
