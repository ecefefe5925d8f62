// RunOptions::feeds: a fed value replaces the computed one, its node does not run and counts
// nothing; a feed must match the value's shape and timing.
#include <gtest/gtest.h>

#include "ir/error.h"
#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Domain;
using ir::Op;
using ir::Precision;
using ir::Timing;

namespace {

// x -> fc (linear, weights doubled) -> out = fc + x
TestGraph graph() {
  TestGraph g(2);
  const auto x = g.input("x", {2});
  g.param("w", {2, 2}, {2, 0, 0, 2});
  const auto fc = g.node(Op::linear, "fc", {x}, {{2}}, {}, {{"weight", "w"}});
  g.output(g.node(Op::add, "out", {fc, x}, {{2}}));
  return g;
}

std::string feed_error(ir::Trace feed, const std::string& name = "fc") {
  ir::RunOptions options;
  options.feeds[name] = std::move(feed);
  try {
    run(graph(), {{"x", tensor({2}, {1, 2})}}, Precision::f64, options);
  } catch (const ir::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Feeds, ReplaceTheValueDownstreamAndLeaveTheProducerUncounted) {
  const TestGraph g = graph();
  ir::RunOptions options;
  options.feeds["fc"] = fixed_trace({2}, {100, 200});
  options.keep = {"fc"};
  const ir::RunResult r = run(g, {{"x", tensor({2}, {1, 2})}}, Precision::f64, options);
  EXPECT_EQ(r.values.at("out").steps.at(0), (std::vector<double>{101, 202}));
  EXPECT_EQ(r.values.at("fc").steps.at(0), (std::vector<double>{100, 200}));
  const ir::NodeStats& st = stats_of(g, r, "fc");
  EXPECT_EQ(st.executions, 0);
  EXPECT_EQ(st.mac, 0);
  EXPECT_EQ(st.dense_macs, 0);
}

TEST(Feeds, WithoutAFeedTheValueIsComputed) {
  const ir::RunResult r = run(graph(), {{"x", tensor({2}, {1, 2})}});
  EXPECT_EQ(r.values.at("out").steps.at(0), (std::vector<double>{3, 6}));
}

TEST(Feeds, AFeedOfTheWrongShapeIsAnErrorNamingTheValueAndBothShapes) {
  const std::string m = feed_error(fixed_trace({3}, {1, 2, 3}));
  EXPECT_NE(m.find("'fc'"), std::string::npos) << m;
  EXPECT_NE(m.find("[3]"), std::string::npos) << m;
  EXPECT_NE(m.find("[2]"), std::string::npos) << m;
}

TEST(Feeds, AFeedOfTheWrongTimingIsAnErrorNamingTheValue) {
  const std::string m = feed_error(timed_trace({2}, {{1, 2}, {3, 4}}));
  EXPECT_NE(m.find("'fc' is timed"), std::string::npos) << m;
  EXPECT_NE(m.find("fixed"), std::string::npos) << m;
}

TEST(Feeds, AFeedOfAnUnknownValueIsAnErrorNamingIt) {
  const std::string m = feed_error(fixed_trace({2}, {1, 2}), "no.such.value");
  EXPECT_NE(m.find("'no.such.value'"), std::string::npos) << m;
}

TEST(Feeds, AFedGraphInputNeedNotBeBound) {
  ir::RunOptions options;
  options.feeds["x"] = fixed_trace({2}, {1, 1});
  const ir::RunResult r = run(graph(), {}, Precision::f64, options);
  EXPECT_EQ(r.values.at("out").steps.at(0), (std::vector<double>{3, 3}));
}

TEST(Feeds, AreRoundedToFloat32InAFloat32Run) {
  ir::RunOptions options;
  options.feeds["fc"] = fixed_trace({2}, {0.1, 0.2});
  options.keep = {"fc"};
  const ir::RunResult r = run(graph(), {{"x", tensor({2}, {0, 0})}}, Precision::f32, options);
  EXPECT_EQ(r.values.at("fc").steps.at(0), as_f32({0.1, 0.2}));
}
