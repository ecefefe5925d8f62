#include "compiler/passes/dce.h"

#include <gtest/gtest.h>

#include "ir/shape_inference.h"
#include "ir/verifier.h"
#include "tests/compiler/passes/pass_equivalence.h"

namespace {

using pass_testing::expect_same_behaviour;
using pass_testing::tiny_graph;
using pass_testing::tiny_inputs;

// The tiny VLA with a dead branch: a LIF and a linear on z_v that reach no output, the linear
// reading a parameter of its own.
ir::Graph with_dead_branch(const ir::Graph& graph) {
  ir::Graph g = graph;
  const ir::ValueId z_v = g.find_value("z_v");
  const int64_t d = g.value(z_v).shape.back();
  ir::Node sn;
  sn.op = ir::Op::lif;
  sn.name = "dead.sn";
  sn.inputs = {z_v};
  sn.attrs.set("tau", 2.0);
  sn.attrs.set("decay_input", true);
  sn.attrs.set("v_threshold", 1.0);
  const ir::ValueId spikes = ir::add_op(g, sn, "dead.sn");
  g.params["dead.linear.weight"] = ir::make_tensor({d, d}, 0.5);
  ir::Node linear;
  linear.op = ir::Op::linear;
  linear.name = "dead.linear";
  linear.inputs = {spikes};
  linear.params["weight"] = "dead.linear.weight";
  ir::add_op(g, linear, "dead.linear");
  return g;
}

TEST(Dce, RemovesABranchThatReachesNoOutputWithItsValuesAndParameters) {
  const ir::Graph g = with_dead_branch(tiny_graph(1));
  const ir::Graph out = passes::dce(g);
  EXPECT_TRUE(ir::verify_all(out).empty());
  EXPECT_EQ(out.find_value("dead.sn"), -1);
  EXPECT_EQ(out.find_value("dead.linear"), -1);
  EXPECT_EQ(out.params.count("dead.linear.weight"), 0u);
  // Exactly the branch: the builder's own graph has no dead node (below).
  EXPECT_EQ(g.nodes.size() - out.nodes.size(), 2u);
  EXPECT_EQ(g.values.size() - out.values.size(), 2u);
}

// The builder emits no node whose output reaches no graph output: dce leaves the tiny VLA as is.
TEST(Dce, FindsNothingToRemoveInTheBuildersTinyVla) {
  const ir::Graph& g = tiny_graph(1);
  const ir::Graph out = passes::dce(g);
  EXPECT_EQ(out.nodes.size(), g.nodes.size());
  EXPECT_EQ(out.values.size(), g.values.size());
  EXPECT_EQ(out.params.size(), g.params.size());
}

TEST(Dce, KeepsSpikesAndActionsOfEveryRemainingLayerForThreeSeeds) {
  for (uint64_t seed : {1, 2, 3}) {
    const ir::Graph g = with_dead_branch(tiny_graph(seed));
    const ir::Graph out = passes::dce(g);
    const auto cmp = expect_same_behaviour(g, out, tiny_inputs(g, seed));
    EXPECT_EQ(cmp.neuron_layers_missing, std::vector<std::string>{"dead.sn"}) << "seed " << seed;
    EXPECT_GT(cmp.neuron_layers_compared, 20);
  }
}

TEST(Dce, KeepsAnUnreadGraphInput) {
  ir::Graph g;
  g.timesteps = 2;
  const ir::ValueId x = ir::add_input(g, "state", {4}, ir::Domain::real, ir::Timing::fixed);
  ir::add_input(g, "unused", {4}, ir::Domain::real, ir::Timing::fixed);
  ir::Node t;
  t.op = ir::Op::tanh;
  t.name = "out";
  t.inputs = {x};
  g.outputs = {ir::add_op(g, t, "out")};
  const ir::Graph out = passes::dce(g);
  EXPECT_EQ(out.inputs.size(), 2u);
  EXPECT_TRUE(ir::verify_all(out).empty());
}

}  // namespace
