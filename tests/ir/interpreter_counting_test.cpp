// The counters of docs/ir.md "Counting": ACs from events, MACs from real inputs, per execution.
#include <gtest/gtest.h>

#include <numeric>

#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Domain;
using ir::Op;
using ir::Precision;
using ir::Timing;

namespace {

double sum(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0); }

// A linear [rows, in] -> [rows, out] on an input of the given domain.
TestGraph linear_graph(Domain domain, double unit, Timing timing, int64_t T = 4) {
  TestGraph g(T);
  const auto x = g.input("x", {3, 4}, domain, timing, unit);
  g.param("w", {5, 4}, random_values(20, 1));
  g.output(g.node(Op::linear, "fc", {x}, {{3, 5}, Domain::real, timing}, {}, {{"weight", "w"}}));
  return g;
}

}  // namespace

TEST(Counting, AcOfASpikeInputIsDenseMacsTimesEventsOverNumel) {
  const TestGraph g = linear_graph(Domain::spike, 1.0, Timing::fixed);
  const std::vector<double> spikes = random_spikes(12, 2);
  const ir::RunResult r = run(g, {{"x", tensor({3, 4}, spikes)}});
  const ir::NodeStats& st = stats_of(g, r, "fc");
  const double M = 3 * 4 * 5;
  EXPECT_DOUBLE_EQ(st.dense_macs, M);
  EXPECT_DOUBLE_EQ(st.ac, M * sum(spikes) / 12);
  EXPECT_EQ(st.mac, 0);
  EXPECT_EQ(st.executions, 1) << "a fixed input executes once even with T = 4";
}

TEST(Counting, AcOfACountInputCountsEachCountNAsNEvents) {
  const TestGraph g = linear_graph(Domain::count, 0.25, Timing::fixed);
  const std::vector<double> n{0, 1, 2, 3, 4, 0, 0, 1, 2, 0, 0, 4};
  std::vector<double> x;
  for (double c : n) x.push_back(c * 0.25);
  const ir::RunResult r = run(g, {{"x", tensor({3, 4}, x)}});
  EXPECT_DOUBLE_EQ(stats_of(g, r, "fc").ac, 60.0 * sum(n) / 12);
}

TEST(Counting, MacOfARealInputIsTheDenseMacsPerExecution) {
  const TestGraph g = linear_graph(Domain::real, 1.0, Timing::fixed);
  const ir::RunResult r = run(g, {{"x", tensor({3, 4}, random_values(12, 3))}});
  const ir::NodeStats& st = stats_of(g, r, "fc");
  EXPECT_DOUBLE_EQ(st.mac, 60);
  EXPECT_EQ(st.ac, 0);
}

TEST(Counting, ATimedSynapticNodeSumsItsCountsOverTheTimesteps) {
  const int64_t T = 3;
  TestGraph g = linear_graph(Domain::spike, 1.0, Timing::timed, T);
  std::vector<std::vector<double>> steps;
  double events = 0;
  for (int64_t t = 0; t < T; ++t) {
    steps.push_back(random_spikes(12, 10 + static_cast<uint32_t>(t)));
    events += sum(steps.back());
  }
  ir::RunOptions options;
  options.feeds["x"] = timed_trace({3, 4}, steps);
  const ir::RunResult r = run(g, {}, Precision::f64, options);
  const ir::NodeStats& st = stats_of(g, r, "fc");
  EXPECT_EQ(st.executions, T);
  EXPECT_DOUBLE_EQ(st.ac, 60.0 * events / 12);
  EXPECT_DOUBLE_EQ(st.dense_macs, 60) << "dense MACs are per execution";
}

TEST(Counting, ConvAcOfASpikeImageIsDenseMacsTimesEventsOverNumel) {
  TestGraph g;
  const auto x = g.input("x", {2, 5, 5}, Domain::spike);
  g.param("w", {3, 2, 3, 3}, random_values(54, 4));
  g.output(g.node(Op::conv2d, "conv", {x}, {{3, 3, 3}},
                  attrs({{"stride", int64_t{2}}, {"padding", int64_t{1}}}), {{"weight", "w"}}));
  const std::vector<double> spikes = random_spikes(50, 5);
  const ir::RunResult r = run(g, {{"x", tensor({2, 5, 5}, spikes)}});
  const double M = 3.0 * 3 * 3 * 2 * 3 * 3;
  EXPECT_DOUBLE_EQ(stats_of(g, r, "conv").ac, M * sum(spikes) / 50);
}

TEST(Counting, QkAcIsQueryEventsTimesKeysAndRealQueriesCostDenseMacs) {
  const int64_t h = 2, c = 3, nq = 4, nk = 5;
  for (Domain domain : {Domain::spike, Domain::real}) {
    TestGraph g;
    const auto q = g.input("q", {nq, h * c}, domain), k = g.input("k", {nk, h * c}, domain);
    g.output(g.node(Op::qk_matmul, "r", {q, k}, {{h, nq, nk}, Domain::count}, attrs({{"heads", h}})));
    const std::vector<double> qs = random_spikes(nq * h * c, 6);
    const ir::RunResult r =
        run(g, {{"q", tensor({nq, h * c}, qs)}, {"k", tensor({nk, h * c}, random_spikes(nk * h * c, 7))}});
    const ir::NodeStats& st = stats_of(g, r, "r");
    if (domain == Domain::spike) {
      EXPECT_DOUBLE_EQ(st.ac, sum(qs) * nk);
      EXPECT_EQ(st.mac, 0);
    } else {
      EXPECT_DOUBLE_EQ(st.mac, static_cast<double>(h * nq * nk * c));
      EXPECT_EQ(st.ac, 0);
    }
  }
}

TEST(Counting, SvAcIsWinnersTimesChannelsForAWtaMaskElseValueEventsTimesQueries) {
  const int64_t h = 2, c = 3, nq = 4, nk = 5;
  const std::vector<double> s_spikes = random_spikes(h * nq * nk, 8);
  const std::vector<double> v_spikes = random_spikes(nk * h * c, 9);
  struct Case {
    Domain s, v;
    double ac, mac;
  };
  const Case cases[] = {
      {Domain::spike, Domain::spike, sum(s_spikes) * c, 0},
      {Domain::count, Domain::spike, sum(v_spikes) * nq, 0},
      {Domain::real, Domain::real, 0, static_cast<double>(h * nq * nk * c)},
  };
  for (const Case& cs : cases) {
    TestGraph g;
    const auto s = g.input("s", {h, nq, nk}, cs.s), v = g.input("v", {nk, h * c}, cs.v);
    g.output(g.node(Op::sv_matmul, "ctx", {s, v}, {{nq, h * c}}, attrs({{"heads", h}})));
    const ir::RunResult r =
        run(g, {{"s", tensor({h, nq, nk}, s_spikes)}, {"v", tensor({nk, h * c}, v_spikes)}});
    const ir::NodeStats& st = stats_of(g, r, "ctx");
    EXPECT_DOUBLE_EQ(st.ac, cs.ac);
    EXPECT_DOUBLE_EQ(st.mac, cs.mac);
  }
}

TEST(Counting, OpsThatAreNeitherSynapticNorNeuronsCountNothing) {
  TestGraph g;
  const auto a = g.input("a", {3}), b = g.input("b", {3});
  g.output(g.node(Op::add, "sum", {a, b}, {{3}}));
  const ir::RunResult r =
      run(g, {{"a", tensor({3}, {1, 2, 3})}, {"b", tensor({3}, {1, 2, 3})}});
  const ir::NodeStats& st = stats_of(g, r, "sum");
  EXPECT_EQ(st.executions, 1);
  EXPECT_EQ(st.ac + st.mac + st.dense_macs + st.non_synaptic_ops + st.events, 0);
}
