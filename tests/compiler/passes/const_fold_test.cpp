#include "compiler/passes/const_fold.h"

#include <gtest/gtest.h>

#include "compiler/passes/dce.h"
#include "ir/error.h"
#include "ir/shape_inference.h"
#include "ir/verifier.h"
#include "tests/compiler/passes/pass_equivalence.h"

namespace {

using pass_testing::count_ops;
using pass_testing::expect_same_behaviour;
using pass_testing::tiny_graph;
using pass_testing::tiny_inputs;

TEST(ConstFold, SpikeActQueriesBecomeATimedSpikeConstant) {
  const ir::Graph& g = tiny_graph(1);
  const ir::Graph out = passes::const_fold(g);
  EXPECT_TRUE(ir::verify_all(out).empty()) << ir::verify_all(out).front();
  const ir::ValueId q_a = out.find_value("spike_act.q.sn");
  ASSERT_GE(q_a, 0);
  const ir::Value& v = out.value(q_a);
  EXPECT_EQ(v.domain, ir::Domain::spike);
  EXPECT_EQ(v.timing, ir::Timing::timed);
  const ir::Node& producer = out.nodes.at(static_cast<size_t>(v.producer_node));
  EXPECT_EQ(producer.op, ir::Op::constant);
  EXPECT_EQ(out.param(producer.params.at("value")).shape.front(), g.timesteps);
  // Q_a = SN(BN(Linear(SN(P_a)))): both LIFs, the linear and the BN leave the run-time graph,
  // and so do the action tokens, which only they read.
  EXPECT_EQ(count_ops(g, ir::Op::lif) - count_ops(out, ir::Op::lif), 2);
  EXPECT_EQ(count_ops(g, ir::Op::linear) - count_ops(out, ir::Op::linear), 1);
  EXPECT_EQ(count_ops(g, ir::Op::batchnorm) - count_ops(out, ir::Op::batchnorm), 1);
  EXPECT_EQ(out.find_value("spike_act.q.in_sn"), -1);
  EXPECT_EQ(out.params.count("spike_act.action_tokens"), 0u);
  EXPECT_EQ(out.params.count("spike_act.q.linear.weight"), 0u);
}

TEST(ConstFold, StaticPositionEmbeddingSliceStaysFixed) {
  const ir::Graph out = passes::const_fold(tiny_graph(1));
  const ir::ValueId pos = out.find_value("sie.embeddings.position");
  ASSERT_GE(pos, 0);
  EXPECT_EQ(out.value(pos).timing, ir::Timing::fixed);
  EXPECT_EQ(out.nodes.at(static_cast<size_t>(out.value(pos).producer_node)).op, ir::Op::constant);
  // The 512-row table is no longer read: only the rows the text uses remain.
  EXPECT_EQ(out.find_value("sie.embeddings.position_table"), -1);
}

TEST(ConstFold, FoldedGraphKeepsEverySpikeTrainAndTheActionsForThreeSeeds) {
  for (uint64_t seed : {1, 2, 3}) {
    const ir::Graph& g = tiny_graph(seed);
    const ir::Graph out = passes::const_fold(g);
    const auto cmp = expect_same_behaviour(g, out, tiny_inputs(g, seed));
    // The folded spike train spike_act.q.sn is compared; only SN(P_a) itself is gone.
    EXPECT_EQ(cmp.neuron_layers_missing, std::vector<std::string>{"spike_act.q.in_sn"});
  }
}

TEST(ConstFold, FoldedConstantsCostNothingAtRunTime) {
  const ir::Graph& g = tiny_graph(2);
  const ir::Graph out = passes::const_fold(g);
  const ir::Inputs in = tiny_inputs(g, 2).front();
  ir::RunOptions options;
  options.precision = ir::Precision::f64;
  double before = 0, after = 0;
  for (const auto& s : ir::run(g, in, options).node_stats) before += s.ac + s.mac;
  for (const auto& s : ir::run(out, in, options).node_stats) after += s.ac + s.mac;
  EXPECT_LT(after, before);
}

TEST(ConstFold, RunningTwiceChangesNothing) {
  const ir::Graph once = passes::const_fold(tiny_graph(1));
  const ir::Graph twice = passes::const_fold(once);
  EXPECT_EQ(twice.nodes.size(), once.nodes.size());
  EXPECT_EQ(twice.params.size(), once.params.size());
}

TEST(ConstFold, TimedConstantWithoutALeadingTAxisIsRefused) {
  ir::Graph g;
  g.timesteps = 3;
  g.params["train"] = ir::make_tensor({2, 4}, 1.0);
  ir::Node c;
  c.op = ir::Op::constant;
  c.name = "train";
  c.params["value"] = "train";
  c.attrs.set("domain", std::string("spike"));
  c.attrs.set("timed", true);
  EXPECT_THROW(ir::add_op(g, c, "train"), ir::Error);
  g.params["train"] = ir::make_tensor({3, 4}, 1.0);
  const ir::ValueId v = ir::add_op(g, c, "train");
  EXPECT_EQ(g.value(v).shape, (ir::Shape{4}));
  EXPECT_EQ(g.value(v).timing, ir::Timing::timed);
}

TEST(ConstFold, TimedConstantGivesStepTAtEachTimestep) {
  ir::Graph g;
  g.timesteps = 2;
  ir::Tensor train = ir::make_tensor({2, 3});
  train.data = {1, 0, 1, 0, 1, 1};
  g.params["train"] = train;
  ir::Node c;
  c.op = ir::Op::constant;
  c.name = "train";
  c.params["value"] = "train";
  c.attrs.set("domain", std::string("spike"));
  c.attrs.set("timed", true);
  g.outputs = {ir::add_op(g, c, "train")};
  const ir::RunResult r = ir::run(g, {}, {});
  const ir::Trace& t = r.values.at("train");
  ASSERT_EQ(t.steps.size(), 2u);
  EXPECT_EQ(t.steps[0], (std::vector<double>{1, 0, 1}));
  EXPECT_EQ(t.steps[1], (std::vector<double>{0, 1, 1}));
}

}  // namespace
