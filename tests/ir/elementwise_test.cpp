// add (a fixed operand broadcasts over time), scale (scalar and per channel), tanh.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Domain;
using ir::Op;
using ir::Precision;
using ir::Timing;

TEST(Add, BroadcastsAFixedOperandOverTheTimestepsOfATimedOne) {
  TestGraph g(3);
  const auto a = g.input("a", {2}, Domain::real, Timing::timed);
  const auto b = g.input("b", {2});
  g.output(g.node(Op::add, "sum", {a, b}, {{2}, Domain::real, Timing::timed}));
  ir::RunOptions options;
  options.feeds["a"] = timed_trace({2}, {{1, 2}, {3, 4}, {5, 6}});
  const ir::RunResult r = run(g, {{"b", tensor({2}, {10, 20})}}, Precision::f64, options);
  EXPECT_EQ(r.values.at("sum").steps,
            (std::vector<std::vector<double>>{{11, 22}, {13, 24}, {15, 26}}));
  EXPECT_EQ(stats_of(g, r, "sum").executions, 3);
}

TEST(Scale, MultipliesByTheFactorAndThePerChannelParameter) {
  TestGraph g;
  const auto x = g.input("x", {2, 2});
  g.param("gamma", {2}, {3, -1});
  g.output(g.node(Op::scale, "scalar", {x}, {{2, 2}}, attrs({{"factor", 0.5}})));
  g.output(g.node(Op::scale, "channel", {x}, {{2, 2}}, {}, {{"scale", "gamma"}}));
  const ir::RunResult r = run(g, {{"x", tensor({2, 2}, {2, 4, 6, 8})}});
  EXPECT_EQ(r.values.at("scalar").steps.at(0), (std::vector<double>{1, 2, 3, 4}));
  EXPECT_EQ(r.values.at("channel").steps.at(0), (std::vector<double>{6, -4, 18, -8}));
}

TEST(Tanh, AppliesTanhElementwiseAndCountsItsElements) {
  TestGraph g;
  const auto x = g.input("x", {3});
  g.output(g.node(Op::tanh, "act", {x}, {{3}}));
  const ir::RunResult r = run(g, {{"x", tensor({3}, {-1, 0, 2})}});
  EXPECT_EQ(r.values.at("act").steps.at(0),
            (std::vector<double>{std::tanh(-1.0), 0.0, std::tanh(2.0)}));
  EXPECT_EQ(stats_of(g, r, "act").non_synaptic_ops, 3);
}
