// Row-major Eigen views over the interpreter's flat arrays, so the heavy products run as GEMMs.
#pragma once

#include <Eigen/Core>

namespace ir::kernels {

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
