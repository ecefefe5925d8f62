// Timing (docs/ir.md): fixed nodes execute once, timed nodes T times; a LIF makes its output
// timed; values downstream of a timed value are timed.
#include <gtest/gtest.h>

#include "ir/error.h"
#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Domain;
using ir::Op;
using ir::Timing;

namespace {

// x (fixed) -> linear -> [lif ->] linear
TestGraph chain(bool with_lif) {
  TestGraph g(4);
  const auto x = g.input("x", {2, 3});
  g.param("w", {3, 3}, random_values(9, 1));
  const auto first = g.node(Op::linear, "first", {x}, {{2, 3}}, {}, {{"weight", "w"}});
  ir::ValueId mid = first;
  const Timing after = with_lif ? Timing::timed : Timing::fixed;
  if (with_lif)
    mid = g.node(Op::lif, "lif", {first}, {{2, 3}, Domain::spike, Timing::timed},
                 attrs({{"tau", 2.0}, {"decay_input", true}, {"v_threshold", 0.1},
                        {"v_reset", 0.0}}));
  g.output(g.node(Op::linear, "second", {mid}, {{2, 3}, Domain::real, after}, {},
                  {{"weight", "w"}}));
  return g;
}

}  // namespace

TEST(Timing, AGraphOfFixedInputsExecutesEveryNodeOnce) {
  const TestGraph g = chain(false);
  const ir::RunResult r = run(g, {{"x", tensor({2, 3}, random_values(6, 2))}});
  for (const ir::NodeStats& st : r.node_stats) EXPECT_EQ(st.executions, 1);
  const ir::Trace& y = r.values.at("second");
  EXPECT_EQ(y.timing, Timing::fixed);
  EXPECT_EQ(y.steps.size(), 1u);
}

TEST(Timing, ALifMakesItsOutputAndEverythingDownstreamTimed) {
  const TestGraph g = chain(true);
  const ir::RunResult r = run(g, {{"x", tensor({2, 3}, random_values(6, 2, 0, 1))}});
  EXPECT_EQ(stats_of(g, r, "first").executions, 1);
  EXPECT_EQ(stats_of(g, r, "lif").executions, 4);
  EXPECT_EQ(stats_of(g, r, "second").executions, 4);
  const ir::Trace& y = r.values.at("second");
  EXPECT_EQ(y.timing, Timing::timed);
  EXPECT_EQ(y.steps.size(), 4u);
}

TEST(Timing, AGraphDeclaringTheWrongTimingIsAnErrorNamingTheNode) {
  TestGraph g(4);
  const auto x = g.input("x", {2});
  g.output(g.node(Op::lif, "lif", {x}, {{2}, Domain::spike, Timing::fixed},
                  attrs({{"tau", 2.0}, {"v_threshold", 1.0}})));
  try {
    run(g, {{"x", tensor({2}, {1, 2})}});
    FAIL() << "expected an error";
  } catch (const ir::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'lif' (lif)"), std::string::npos) << m;
    EXPECT_NE(m.find("timed"), std::string::npos) << m;
  }
}
