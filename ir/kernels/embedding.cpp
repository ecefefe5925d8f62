#include "ir/kernels/embedding.h"

#include <cmath>

#include <fmt/core.h>

namespace ir::kernels {

void run_embedding(NodeRun& run) {
  run.expect_inputs(1, 1);
  const Tensor& table = run.param("weight");
  if (table.shape.size() != 2)
    throw Error("weight has shape " + shape_string(table.shape) + "; expected a table [V, d]");
  const int64_t rows = table.shape[0], dim = table.shape[1];
  Shape out_shape = run.input(0).shape;
  out_shape.push_back(dim);
  with_scalar(run.precision, [&]<class S>() {
    for_each_step<S>(run, out_shape, [&](int64_t t, S* y) {
      const std::vector<double>& ids = run.input(0).at(t);
      for (size_t i = 0; i < ids.size(); ++i) {
        const double id = ids[i];
        if (!(id >= 0 && id < static_cast<double>(rows) && std::floor(id) == id))
          throw Error("token id " + fmt::format("{:g}", id) + " at position " + std::to_string(i) +
                      " of '" + run.input_value(0).name + "' is outside the table '" +
                      run.node.params.at("weight") + "' of " + std::to_string(rows) +
                      " rows (valid ids 0.." + std::to_string(rows - 1) + ")");
        const auto row = static_cast<int64_t>(id);
        // Only the rows used are read: converting a whole 30522-row table would cost more.
        for (int64_t k = 0; k < dim; ++k)
          y[static_cast<int64_t>(i) * dim + k] =
              static_cast<S>(table.data[static_cast<size_t>(row * dim + k)]);
      }
    });
  });
}

}  // namespace ir::kernels
