// Row-major Eigen views over the interpreter's flat arrays, so the heavy products run as GEMMs.
#pragma once

#include <Eigen/Core>

namespace ir::kernels {

// Eigen blocks a product's inner dimension by a depth it derives from the L1 data cache size it
// reads from the CPU (GeneralBlockPanelKernel.h, evaluateProductBlockingSizesHeuristic: float
// depth up to 680 with 32 KiB, 1016 with 48 KiB; double 504 and 760), and a different depth sums
// each element in different blocks, which changes float results. Every process that links these
// kernels plans with a 48 KiB L1 instead, so every x86-64 sums alike. (The L2 and L3 sizes only
// choose row and column blocks, which change no number; they stay the CPU's.)
inline const bool kEigenBlockingPinned = [] {
  Eigen::setCpuCacheSizes(48 * 1024, Eigen::l2CacheSize(), Eigen::l3CacheSize());
  return true;
}();

template <class S>
using RowMatrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <class S>
using MatrixView = Eigen::Map<const RowMatrix<S>>;
template <class S>
using MutableMatrixView = Eigen::Map<RowMatrix<S>>;
// A column slice of a wider row-major matrix (one head's or one block's channels).
template <class S>
using StridedView = Eigen::Map<const RowMatrix<S>, 0, Eigen::OuterStride<>>;
template <class S>
using MutableStridedView = Eigen::Map<RowMatrix<S>, 0, Eigen::OuterStride<>>;

}  // namespace ir::kernels
