// mean_t (timed -> fixed, one execution) and mean_axis.
#include <gtest/gtest.h>

#include "ir/error.h"
#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Domain;
using ir::Op;
using ir::Precision;
using ir::Timing;

TEST(MeanT, AveragesTheTimestepsIntoOneFixedValueAndExecutesOnce) {
  TestGraph g(4);
  const auto x = g.input("x", {2}, Domain::real, Timing::timed);
  g.output(g.node(Op::mean_t, "avg", {x}, {{2}, Domain::real, Timing::fixed}));
  ir::RunOptions options;
  options.feeds["x"] = timed_trace({2}, {{1, 0}, {2, 0}, {3, 1}, {6, 1}});
  const ir::RunResult r = run(g, {}, Precision::f64, options);
  const ir::Trace& y = r.values.at("avg");
  EXPECT_EQ(y.timing, Timing::fixed);
  EXPECT_EQ(y.steps, (std::vector<std::vector<double>>{{3.0, 0.5}}));
  EXPECT_EQ(stats_of(g, r, "avg").executions, 1);
  EXPECT_EQ(stats_of(g, r, "avg").non_synaptic_ops, 8) << "T x numel input elements";
}

TEST(MeanT, RejectsAFixedInputNamingIt) {
  TestGraph g(4);
  const auto x = g.input("x", {2});
  g.output(g.node(Op::mean_t, "avg", {x}, {{2}}));
  try {
    run(g, {{"x", tensor({2}, {1, 2})}});
    FAIL() << "expected an error";
  } catch (const ir::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'x' is fixed"), std::string::npos) << e.what();
  }
}

TEST(MeanAxis, AveragesOverTheAxisAndRemovesIt) {
  TestGraph g;
  const auto x = g.input("x", {2, 3});
  g.output(g.node(Op::mean_axis, "rows", {x}, {{2}}, attrs({{"axis", int64_t{1}}})));
  g.output(g.node(Op::mean_axis, "cols", {x}, {{3}}, attrs({{"axis", int64_t{-2}}})));
  const ir::RunResult r = run(g, {{"x", tensor({2, 3}, {1, 2, 6, 3, 4, 8})}});
  EXPECT_EQ(r.values.at("rows").steps.at(0), (std::vector<double>{3, 5}));
  EXPECT_EQ(r.values.at("cols").steps.at(0), (std::vector<double>{2, 3, 7}));
  EXPECT_EQ(stats_of(g, r, "rows").non_synaptic_ops, 6);
}
