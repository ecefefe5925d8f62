// A fixed-point linear node end to end through the interpreter: its outputs are the requantized
// integer sums of docs/ir.md ("Fixed-point form"), and weights that are not integer codes are an
// error naming the first one.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ir/kernels/fixed_point.h"
#include "tests/ir/interpreter_graph.h"
#include "tests/testing.h"

using namespace interpreter_graph;

namespace {

// x [2 rows, 3 spikes] -> linear to 2 outputs, in fixed point with weight codes `weight`.
TestGraph fixed_linear_graph(std::vector<double> weight) {
  TestGraph g(1);
  const ir::ValueId x = g.input("x", {2, 3}, ir::Domain::spike);
  g.param("w", {2, 3}, std::move(weight));
  g.param("b", {2}, {8, -8});
  g.output(g.node(ir::Op::linear, "y", {x}, {{2, 2}},
                  attrs({{"fixed_point", true},
                         {"membrane_bits", int64_t{8}},
                         {"input_scale", 1.0},
                         {"out_scale", 0.5},
                         {"requant_multiplier", std::vector<int64_t>{3, 5}},
                         {"requant_shift", int64_t{1}},
                         {"bias_shift", int64_t{2}}}),
                  {{"weight", "w"}, {"bias", "b"}}));
  return g;
}

TEST(FixedLinearNode, OutputsAreTheRequantizedIntegerSums) {
  const TestGraph g = fixed_linear_graph({1, -2, 3, 4, 5, -6});
  const ir::RunResult r = run(g, {{"x", tensor({2, 3}, {1, 0, 1, 1, 1, 0})}});
  const ir::kernels::AccumulatorShifts shifts{1, 2};
  // Row 0 sums: 1 + 3 = 4 and 4 - 6 = -2; row 1: 1 - 2 = -1 and 4 + 5 = 9.
  const std::vector<double> want = {
      0.5 * static_cast<double>(ir::kernels::requantize_with_bias(4, 8, 3, shifts, 8)),
      0.5 * static_cast<double>(ir::kernels::requantize_with_bias(-2, -8, 5, shifts, 8)),
      0.5 * static_cast<double>(ir::kernels::requantize_with_bias(-1, 8, 3, shifts, 8)),
      0.5 * static_cast<double>(ir::kernels::requantize_with_bias(9, -8, 5, shifts, 8))};
  EXPECT_EQ(r.values.at("y").steps.at(0), want);
  // (4 * 4 + 8) * 3 / 2^3 = 9; (-2 * 4 - 8) * 5 / 8 = -10; (-4 + 8) * 3 / 8 = 1.5 -> 2;
  // (36 - 8) * 5 / 8 = 17.5 -> 18 (ties to even).
  EXPECT_EQ(want, (std::vector<double>{4.5, -5.0, 1.0, 9.0}));
}

TEST(FixedLinearNode, ANonIntegerWeightIsAnErrorNamingIt) {
  const TestGraph g = fixed_linear_graph({1, -2, 3, 4.5, 5, 0.25});
  const std::string message = testing_helpers::message_of(
      [&] { run(g, {{"x", tensor({2, 3}, {1, 0, 1, 1, 1, 0})}}); });
  EXPECT_CONTAINS(message, "parameter 'weight' of a fixed-point node holds the non-integer 4.5");
  EXPECT_CONTAINS(message, "quantize the graph");
}

}  // namespace
