// Errors name the node and what is wrong; step-wise runs; kept and released values.
#include <gtest/gtest.h>

#include <cmath>

#include "ir/error.h"
#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Domain;
using ir::Op;

namespace {

std::string run_error(const TestGraph& g, const ir::Inputs& inputs) {
  try {
    run(g, inputs);
  } catch (const ir::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(InterpreterErrors, AnUnknownOpNamesTheNode) {
  TestGraph g;
  const auto x = g.input("x", {2});
  g.output(g.node(static_cast<Op>(31), "mystery", {x}, {{2}}));
  const std::string m = run_error(g, {{"x", tensor({2}, {1, 2})}});
  EXPECT_NE(m.find("'mystery'"), std::string::npos) << m;
  EXPECT_NE(m.find("not known"), std::string::npos) << m;
}

TEST(InterpreterErrors, AMissingParameterRoleNamesTheNodeAndTheRole) {
  TestGraph g;
  const auto x = g.input("x", {2});
  g.output(g.node(Op::linear, "head.fc", {x}, {{3}}));
  const std::string m = run_error(g, {{"x", tensor({2}, {1, 2})}});
  EXPECT_NE(m.find("'head.fc' (linear)"), std::string::npos) << m;
  EXPECT_NE(m.find("'weight'"), std::string::npos) << m;
}

TEST(InterpreterErrors, AParameterKeyMissingFromTheGraphNamesTheNodeAndTheKey) {
  TestGraph g;
  const auto x = g.input("x", {2});
  g.output(g.node(Op::linear, "head.fc", {x}, {{3}}, {}, {{"weight", "head.fc.weight"}}));
  const std::string m = run_error(g, {{"x", tensor({2}, {1, 2})}});
  EXPECT_NE(m.find("'head.fc' (linear)"), std::string::npos) << m;
  EXPECT_NE(m.find("'head.fc.weight'"), std::string::npos) << m;
}

TEST(InterpreterErrors, AnAddOfTwoShapesNamesTheNodeAndBothOperands) {
  TestGraph g;
  const auto a = g.input("a", {2}), b = g.input("b", {3});
  g.output(g.node(Op::add, "residual", {a, b}, {{2}}));
  const std::string m =
      run_error(g, {{"a", tensor({2}, {1, 2})}, {"b", tensor({3}, {1, 2, 3})}});
  EXPECT_NE(m.find("'residual' (add)"), std::string::npos) << m;
  EXPECT_NE(m.find("'a' [2]"), std::string::npos) << m;
  EXPECT_NE(m.find("'b' [3]"), std::string::npos) << m;
}

TEST(InterpreterErrors, AnOutputShapeOtherThanDeclaredNamesTheNodeAndBothShapes) {
  TestGraph g;
  const auto x = g.input("x", {2, 3});
  g.output(g.node(Op::mean_axis, "pool", {x}, {{3}}, attrs({{"axis", int64_t{1}}})));
  const std::string m = run_error(g, {{"x", tensor({2, 3}, random_values(6, 1))}});
  EXPECT_NE(m.find("'pool' (mean_axis)"), std::string::npos) << m;
  EXPECT_NE(m.find("computes shape [2]"), std::string::npos) << m;
  EXPECT_NE(m.find("[3]"), std::string::npos) << m;
}

TEST(InterpreterSteps, NodesRunInOrderAndValuesAreReadableBeforeTheirConsumerRuns) {
  TestGraph g;
  const auto x = g.input("x", {2});
  const auto t = g.node(Op::tanh, "t", {x}, {{2}});
  g.output(g.node(Op::scale, "s", {t}, {{2}}, attrs({{"factor", 2.0}})));
  ir::RunOptions options;
  options.precision = ir::Precision::f64;
  ir::Interpreter interpreter(g.graph, options);
  interpreter.bind({{"x", tensor({2}, {0, 1})}});
  EXPECT_THROW(interpreter.run_node(1), ir::Error) << "node 0 must run first";
  interpreter.run_node(0);
  interpreter.run_node(1);
  EXPECT_THROW(interpreter.value(g.graph.find_value("s")), ir::Error) << "not computed yet";
  const ir::Trace& before = interpreter.value(t);
  EXPECT_EQ(before.steps.at(0).at(1), std::tanh(1.0));
  interpreter.run_all();
  const ir::RunResult r = interpreter.finish();
  EXPECT_EQ(r.values.at("s").steps.at(0).at(1), 2 * std::tanh(1.0));
}

TEST(InterpreterSteps, IntermediateValuesAreReleasedAfterTheirLastUseUnlessKept) {
  TestGraph g;
  const auto x = g.input("x", {2});
  const auto t = g.node(Op::tanh, "t", {x}, {{2}});
  g.output(g.node(Op::scale, "s", {t}, {{2}}, attrs({{"factor", 2.0}})));
  {
    ir::Interpreter interpreter(g.graph, {});
    interpreter.bind({{"x", tensor({2}, {0, 1})}});
    interpreter.run_all();
    EXPECT_THROW(interpreter.value(t), ir::Error);
    EXPECT_EQ(interpreter.finish().values.count("t"), 0u);
  }
  ir::RunOptions keep;
  keep.keep = {"t"};
  EXPECT_EQ(run(g, {{"x", tensor({2}, {0, 1})}}, ir::Precision::f64, keep).values.count("t"), 1u);
  ir::RunOptions all;
  all.keep_all = true;
  const ir::RunResult r = run(g, {{"x", tensor({2}, {0, 1})}}, ir::Precision::f64, all);
  EXPECT_EQ(r.values.size(), 3u) << "x, t and s";
}

TEST(InterpreterSteps, KeepingAnUnknownValueIsAnErrorNamingIt) {
  TestGraph g;
  g.output(g.input("x", {2}));
  ir::RunOptions options;
  options.keep = {"nothing.here"};
  try {
    ir::Interpreter interpreter(g.graph, options);
    FAIL() << "expected an error";
  } catch (const ir::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'nothing.here'"), std::string::npos) << e.what();
  }
}
