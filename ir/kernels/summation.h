// Pairwise summation in S: its rounding error grows with log n rather than n, like the cascade
// sums PyTorch uses for its reductions, so float32 norms stay close to PyTorch's.
#pragma once

#include <cstdint>

namespace ir::kernels {

// The sum of term(i) for i in [begin, end), accumulated in S.
template <class S, class Term>
S pairwise_sum(int64_t begin, int64_t end, const Term& term) {
  constexpr int64_t kBlock = 16;
  if (end - begin <= kBlock) {
    S sum = 0;
    for (int64_t i = begin; i < end; ++i) sum += term(i);
    return sum;
  }
  const int64_t mid = begin + (end - begin) / 2;
  return pairwise_sum<S>(begin, mid, term) + pairwise_sum<S>(mid, end, term);
}

}  // namespace ir::kernels
