// qk_matmul and sv_matmul per head against direct loops; key_mask; wta_topk's selection rule
// (Eq. wta_selection): k highest, only r > 0, ties to the lower key, masked keys never win.
#include <gtest/gtest.h>

#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Domain;
using ir::Op;
using ir::Precision;

TEST(QkMatmul, ComputesPerHeadScoresLikeDirectLoopsInBothPrecisions) {
  const int64_t h = 3, c = 5, nq = 4, nk = 6;
  const std::vector<double> q = random_values(nq * h * c, 1), k = random_values(nk * h * c, 2);
  for (Precision precision : {Precision::f64, Precision::f32}) {
    TestGraph g;
    const auto qi = g.input("q", {nq, h * c}), ki = g.input("k", {nk, h * c});
    g.output(g.node(Op::qk_matmul, "r", {qi, ki}, {{h, nq, nk}}, attrs({{"heads", h}})));
    const ir::RunResult r =
        run(g, {{"q", tensor({nq, h * c}, q)}, {"k", tensor({nk, h * c}, k)}}, precision);
    const std::vector<double>& y = r.values.at("r").steps.at(0);
    const std::vector<double> qf = precision == Precision::f32 ? as_f32(q) : q;
    const std::vector<double> kf = precision == Precision::f32 ? as_f32(k) : k;
    const double tol = precision == Precision::f64 ? 1e-14 : f32_tolerance(2.0, c);
    for (int64_t j = 0; j < h; ++j)
      for (int64_t a = 0; a < nq; ++a)
        for (int64_t b = 0; b < nk; ++b) {
          long double sum = 0;
          for (int64_t i = 0; i < c; ++i)
            sum += static_cast<long double>(qf[static_cast<size_t>(a * h * c + j * c + i)]) *
                   kf[static_cast<size_t>(b * h * c + j * c + i)];
          ASSERT_NEAR(y[static_cast<size_t>((j * nq + a) * nk + b)], static_cast<double>(sum), tol);
        }
    EXPECT_DOUBLE_EQ(stats_of(g, r, "r").dense_macs, static_cast<double>(h * nq * nk * c));
  }
}

TEST(SvMatmul, ComputesFactorTimesScoresTimesValuesPerHeadLikeDirectLoops) {
  const int64_t h = 2, c = 3, nq = 4, nk = 5;
  const double factor = 0.125;
  const std::vector<double> s = random_values(h * nq * nk, 3), v = random_values(nk * h * c, 4);
  for (Precision precision : {Precision::f64, Precision::f32}) {
    TestGraph g;
    const auto si = g.input("s", {h, nq, nk}), vi = g.input("v", {nk, h * c});
    g.output(g.node(Op::sv_matmul, "ctx", {si, vi}, {{nq, h * c}},
                    attrs({{"heads", h}, {"factor", factor}})));
    const ir::RunResult r =
        run(g, {{"s", tensor({h, nq, nk}, s)}, {"v", tensor({nk, h * c}, v)}}, precision);
    const std::vector<double>& y = r.values.at("ctx").steps.at(0);
    const std::vector<double> sf = precision == Precision::f32 ? as_f32(s) : s;
    const std::vector<double> vf = precision == Precision::f32 ? as_f32(v) : v;
    const double tol = precision == Precision::f64 ? 1e-14 : f32_tolerance(1.0, nk + 1);
    for (int64_t a = 0; a < nq; ++a)
      for (int64_t j = 0; j < h; ++j)
        for (int64_t i = 0; i < c; ++i) {
          long double sum = 0;
          for (int64_t b = 0; b < nk; ++b)
            sum += static_cast<long double>(sf[static_cast<size_t>((j * nq + a) * nk + b)]) *
                   vf[static_cast<size_t>(b * h * c + j * c + i)];
          ASSERT_NEAR(y[static_cast<size_t>(a * h * c + j * c + i)],
                      static_cast<double>(factor * sum), tol);
        }
  }
}

TEST(KeyMask, ZeroesTheScoreColumnsOfInvalidKeys) {
  TestGraph g;
  const auto ri = g.input("r", {1, 2, 3}), mi = g.input("mask", {3});
  g.output(g.node(Op::key_mask, "masked", {ri, mi}, {{1, 2, 3}}));
  const ir::RunResult r = run(g, {{"r", tensor({1, 2, 3}, {1, 2, 3, 4, 5, 6})},
                                  {"mask", tensor({3}, {1, 0, 1})}});
  EXPECT_EQ(r.values.at("masked").steps.at(0), (std::vector<double>{1, 0, 3, 4, 0, 6}));
  EXPECT_EQ(stats_of(g, r, "masked").non_synaptic_ops, 6);
}

namespace {

// One wta_topk row of scores over keys, with an optional mask.
std::vector<double> wta_row(const std::vector<double>& scores, int64_t k,
                            const std::vector<double>& mask = {}) {
  const auto nk = static_cast<int64_t>(scores.size());
  TestGraph g;
  const auto ri = g.input("r", {1, 1, nk}, Domain::count);
  std::vector<ir::ValueId> inputs{ri};
  ir::Inputs bound{{"r", tensor({1, 1, nk}, scores)}};
  if (!mask.empty()) {
    inputs.push_back(g.input("mask", {nk}, Domain::spike));
    bound["mask"] = tensor({nk}, mask);
  }
  g.output(g.node(Op::wta_topk, "win", inputs, {{1, 1, nk}, Domain::spike},
                  attrs({{"k", k}})));
  return run(g, bound).values.at("win").steps.at(0);
}

}  // namespace

TEST(WtaTopk, SelectsTheKHighestEntriesOfEachRow) {
  EXPECT_EQ(wta_row({3, 9, 1, 7, 5}, 2), (std::vector<double>{0, 1, 0, 1, 0}));
}

TEST(WtaTopk, NeverSelectsEntriesThatAreNotPositive) {
  EXPECT_EQ(wta_row({0, -2, 0, 1, 0}, 3), (std::vector<double>{0, 0, 0, 1, 0}));
}

TEST(WtaTopk, BreaksTiesAtTheKthPlaceTowardTheLowerKeyIndex) {
  EXPECT_EQ(wta_row({2, 5, 2, 2, 5}, 3), (std::vector<double>{1, 1, 0, 0, 1}));
  EXPECT_EQ(wta_row({4, 4, 4, 4}, 2), (std::vector<double>{1, 1, 0, 0}));
}

TEST(WtaTopk, NeverSelectsMaskedKeysEvenWithTheHighestScores) {
  EXPECT_EQ(wta_row({9, 8, 1, 2}, 2, {0, 1, 1, 1}), (std::vector<double>{0, 1, 0, 1}));
}

TEST(WtaTopk, SelectsAllPositiveValidEntriesWhenFewerThanK) {
  EXPECT_EQ(wta_row({0, 3, 0, 1}, 4), (std::vector<double>{0, 1, 0, 1}));
}

TEST(WtaTopk, SelectsPerRowAndHeadAndCountsScoresAsNonSynaptic) {
  TestGraph g;
  const auto ri = g.input("r", {2, 2, 3}, Domain::count);
  g.output(g.node(Op::wta_topk, "win", {ri}, {{2, 2, 3}, Domain::spike}, attrs({{"k", int64_t{1}}})));
  const ir::RunResult r =
      run(g, {{"r", tensor({2, 2, 3}, {1, 2, 3, 3, 2, 1, 0, 0, 0, 5, 5, 1})}});
  EXPECT_EQ(r.values.at("win").steps.at(0),
            (std::vector<double>{0, 0, 1, 1, 0, 0, 0, 0, 0, 1, 0, 0}));
  EXPECT_EQ(stats_of(g, r, "win").non_synaptic_ops, 12);
}
