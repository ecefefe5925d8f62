#include "compiler/passes/fold_scales.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "compiler/frontend/model_config.h"
#include "ir/shape_inference.h"
#include "ir/verifier.h"
#include "tests/compiler/passes/pass_equivalence.h"

namespace {

using pass_testing::count_ops;
using pass_testing::expect_same_behaviour;
using pass_testing::tiny_graph;
using pass_testing::tiny_inputs;

const ir::Node& producer(const ir::Graph& g, const std::string& value) {
  const ir::ValueId id = g.find_value(value);
  EXPECT_GE(id, 0) << value;
  return g.nodes.at(static_cast<size_t>(g.value(id).producer_node));
}

// Every synaptic op whose driving input carries events reads spikes or integer counts (unit 1).
void expect_event_inputs_have_unit_one(const ir::Graph& g) {
  for (const ir::Node& n : g.nodes) {
    if (n.op != ir::Op::conv2d && n.op != ir::Op::linear && n.op != ir::Op::qk_matmul &&
        n.op != ir::Op::sv_matmul)
      continue;
    for (ir::ValueId in : n.inputs) {
      const ir::Value& v = g.value(in);
      if (v.domain == ir::Domain::count) {
        EXPECT_EQ(v.unit, 1.0) << n.name << " reads " << v.name;
      }
    }
  }
}

TEST(FoldScales, EverySynapticInputOfTinyBecomesAPureSpikeOrCountEvent) {
  const ir::Graph& g = tiny_graph(1);
  passes::FoldScalesReport report;
  const ir::Graph out = passes::fold_scales(g, report);
  EXPECT_TRUE(ir::verify_all(out).empty()) << ir::verify_all(out).front();
  EXPECT_TRUE(report.kept.empty()) << report.kept.front();
  // Every multispike of the SVE (norm D = 4) and the SIE's sv_matmul factor (one per layer)
  // fold; the SVE's factor 2/sqrt(32/8) is 1 in tiny.
  EXPECT_EQ(static_cast<int>(report.folded.size()),
            count_ops(g, ir::Op::multispike) + frontend::load_model_config("tiny").sie->layers);
  expect_event_inputs_have_unit_one(out);
  EXPECT_EQ(out.nodes.size(), g.nodes.size());
}

TEST(FoldScales, SieAttentionFactorMovesIntoTheThresholdOfTheLifAfterIt) {
  const ir::Graph out = passes::fold_scales(tiny_graph(1));
  const ir::Node& ctx = producer(out, "sie.layer.0.attention.ctx");
  EXPECT_EQ(ctx.attrs.get_float("factor", 1.0), 1.0);
  EXPECT_EQ(out.value(out.find_value("sie.layer.0.attention.ctx")).unit, 1.0);
  const ir::Node& lif = producer(out, "sie.layer.0.attention.ctx_spikes");
  const auto tiny = frontend::load_model_config("tiny");
  // 0.5 / 0.125: a power of two, so threshold (and v_reset 0) scale exactly and no gain is set.
  EXPECT_EQ(lif.attrs.get_float("v_threshold"), tiny.sie->attn_v_threshold / tiny.sie->scale);
  EXPECT_FALSE(lif.attrs.has("gain"));
}

TEST(FoldScales, SveAttentionScalesGoToTheOutputMultispikeGain) {
  const ir::Graph out = passes::fold_scales(tiny_graph(1));
  // q, k, v emit integer counts (1/4 each) and the product's 2/sqrt(C/heads) = 1 for tiny:
  // the out_ms gain is 1/64.
  const ir::Node& ms = producer(out, "sve.main.block3.0.attn.out_ms");
  EXPECT_EQ(ms.attrs.get_float("gain"), 1.0 / 64.0);
  EXPECT_EQ(ms.attrs.get_float("norm"), 1.0);
  // The 1x1 conv after it takes the 1/4 of its counts.
  EXPECT_EQ(out.value(out.find_value("sve.main.block3.0.attn.out_ms")).unit, 1.0);
}

TEST(FoldScales, SharedWeightsOfTheTwoViewsAreScaledOnce) {
  const ir::Graph& g = tiny_graph(1);
  const ir::Graph out = passes::fold_scales(g);
  const std::string key = "sve.block3.0.attn.proj_conv.0.weight";
  ASSERT_EQ(out.params.count(key), 1u);
  EXPECT_EQ(out.param(key).data.at(0), g.param(key).data.at(0) / 4.0);
  EXPECT_EQ(out.params.size(), g.params.size());
}

TEST(FoldScales, FoldedGraphKeepsEverySpikeTrainAndTheActionsForThreeSeeds) {
  for (uint64_t seed : {1, 2, 3}) {
    const ir::Graph& g = tiny_graph(seed);
    const ir::Graph out = passes::fold_scales(g);
    const auto cmp = expect_same_behaviour(g, out, tiny_inputs(g, seed));
    EXPECT_TRUE(cmp.neuron_layers_missing.empty());
  }
}

// An SDT-V3 attention factor that is no power of two (2/sqrt(45) of libero's dim-360 blocks):
// it must end as the out multispike's gain, the one product the unfolded graph made there.
TEST(FoldScales, NonPowerOfTwoAttentionFactorFoldsIntoTheGainWithIdenticalSpikes) {
  for (uint64_t seed : {1, 2}) {
    ir::Graph g = tiny_graph(seed);
    const double factor = 2.0 / std::sqrt(45.0);
    for (ir::Node& n : g.nodes)
      if (n.op == ir::Op::sv_matmul && n.module == "sve") n.attrs.set("factor", factor);
    for (ir::Node& n : g.nodes) {
      if (n.op == ir::Op::input) continue;
      g.value(n.outputs[0]).unit = ir::infer_output(g, n).unit;
    }
    ASSERT_TRUE(ir::verify_all(g).empty());
    passes::FoldScalesReport report;
    const ir::Graph out = passes::fold_scales(g, report);
    EXPECT_TRUE(report.kept.empty());
    EXPECT_EQ(producer(out, "sve.main.block3.0.attn.out_ms").attrs.get_float("gain"),
              factor / 64.0);
    expect_same_behaviour(g, out, tiny_inputs(g, seed));
  }
}

TEST(FoldScales, ScaleReachingARealReaderIsKept) {
  ir::Graph g = tiny_graph(1);
  // Make the SIE context feed an add as well: its 0.125 then has a reader it cannot fold into.
  const ir::ValueId ctx = g.find_value("sie.layer.1.attention.ctx");
  ir::Node add;
  add.op = ir::Op::add;
  add.name = "probe";
  add.inputs = {ctx, ctx};
  g.outputs.push_back(ir::add_op(g, add, "probe"));
  passes::FoldScalesReport report;
  const ir::Graph out = passes::fold_scales(g, report);
  ASSERT_EQ(report.kept.size(), 1u);
  EXPECT_NE(report.kept[0].find("sie.layer.1.attention.ctx"), std::string::npos);
  EXPECT_EQ(producer(out, "sie.layer.1.attention.ctx").attrs.get_float("factor"), 0.125);
  expect_same_behaviour(g, out, tiny_inputs(g, 1));
}

}  // namespace
