// constant, concat (fixed inputs broadcast over time), slice, reshape, transpose.
#include <gtest/gtest.h>

#include "ir/error.h"
#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Domain;
using ir::Op;
using ir::Precision;
using ir::Timing;

TEST(Constant, IsItsParameterAsAFixedValueRoundedToFloat32InAFloat32Run) {
  TestGraph g;
  g.param("c", {2}, {0.1, 2.0});
  g.output(g.node(Op::constant, "const", {}, {{2}}, {}, {{"value", "c"}}));
  const ir::RunResult r = run(g, {}, Precision::f32);
  EXPECT_EQ(r.values.at("const").steps.at(0),
            (std::vector<double>{static_cast<double>(0.1f), 2.0}));
}

TEST(Concat, JoinsAlongTheAxisAndRepeatsAFixedInputAtEveryTimestep) {
  TestGraph g(2);
  const auto a = g.input("a", {1, 2}, Domain::real, Timing::timed);
  const auto b = g.input("b", {2, 2});
  g.output(g.node(Op::concat, "rows", {a, b}, {{3, 2}, Domain::real, Timing::timed},
                  attrs({{"axis", int64_t{0}}})));
  g.output(g.node(Op::concat, "cols", {b, b}, {{2, 4}}, attrs({{"axis", int64_t{-1}}})));
  ir::RunOptions options;
  options.feeds["a"] = timed_trace({1, 2}, {{1, 2}, {3, 4}});
  const ir::RunResult r = run(g, {{"b", tensor({2, 2}, {5, 6, 7, 8})}}, Precision::f64, options);
  EXPECT_EQ(r.values.at("rows").steps,
            (std::vector<std::vector<double>>{{1, 2, 5, 6, 7, 8}, {3, 4, 5, 6, 7, 8}}));
  EXPECT_EQ(r.values.at("cols").steps.at(0), (std::vector<double>{5, 6, 5, 6, 7, 8, 7, 8}));
}

TEST(Slice, TakesLengthElementsFromStartAlongTheAxis) {
  TestGraph g;
  const auto x = g.input("x", {2, 4});
  g.output(g.node(Op::slice, "mid", {x}, {{2, 2}},
                  attrs({{"axis", int64_t{1}}, {"start", int64_t{1}}, {"length", int64_t{2}}})));
  const ir::RunResult r = run(g, {{"x", tensor({2, 4}, {0, 1, 2, 3, 4, 5, 6, 7})}});
  EXPECT_EQ(r.values.at("mid").steps.at(0), (std::vector<double>{1, 2, 5, 6}));
}

TEST(Slice, RejectsARangeBeyondTheAxis) {
  TestGraph g;
  const auto x = g.input("x", {4});
  g.output(g.node(Op::slice, "tail", {x}, {{2}},
                  attrs({{"axis", int64_t{0}}, {"start", int64_t{3}}, {"length", int64_t{2}}})));
  EXPECT_THROW(run(g, {{"x", tensor({4}, {0, 1, 2, 3})}}), ir::Error);
}

TEST(Reshape, KeepsTheRowMajorElements) {
  TestGraph g;
  const auto x = g.input("x", {2, 3});
  g.output(g.node(Op::reshape, "flat", {x}, {{3, 2}},
                  attrs({{"shape", std::vector<int64_t>{3, 2}}})));
  const ir::RunResult r = run(g, {{"x", tensor({2, 3}, {0, 1, 2, 3, 4, 5})}});
  EXPECT_EQ(r.values.at("flat").steps.at(0), (std::vector<double>{0, 1, 2, 3, 4, 5}));
}

TEST(Transpose, PermutesAxesLikeTorchPermute) {
  const int64_t A = 2, B = 3, C = 4;
  std::vector<double> x(static_cast<size_t>(A * B * C));
  for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(i);
  TestGraph g;
  const auto in = g.input("x", {A, B, C});
  g.output(g.node(Op::transpose, "t", {in}, {{C, A, B}},
                  attrs({{"perm", std::vector<int64_t>{2, 0, 1}}})));
  const ir::RunResult r = run(g, {{"x", tensor({A, B, C}, x)}});
  const std::vector<double>& y = r.values.at("t").steps.at(0);
  for (int64_t c = 0; c < C; ++c)
    for (int64_t a = 0; a < A; ++a)
      for (int64_t b = 0; b < B; ++b)
        EXPECT_EQ(y[static_cast<size_t>((c * A + a) * B + b)],
                  x[static_cast<size_t>((a * B + b) * C + c)]);
}
