#include "compiler/passes/reassociate_attention.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "compiler/frontend/model_config.h"
#include "tests/compiler/passes/pass_equivalence.h"

namespace {

using pass_testing::tiny_graph;
using pass_testing::tiny_inputs;

TEST(ReassociateAttention, FindsTheSveAndSieAttentionsButNoneAcrossAWta) {
  const auto config = frontend::load_model_config("tiny");
  const ir::Graph& g = tiny_graph(1);
  std::set<std::string> sv;
  for (const auto& [qk, s] : passes::reassociable_attentions(g))
    sv.insert(g.nodes.at(static_cast<size_t>(s)).name);
  // One per SVE view's transformer block, one per SIE layer; MWSF and SpikeACT route by WTA.
  EXPECT_EQ(sv.size(), static_cast<size_t>(2 + config.sie->layers));
  EXPECT_TRUE(sv.count("sve.main.block3.0.attn.qkv"));
  EXPECT_TRUE(sv.count("sie.layer.0.attention.ctx"));
  for (const std::string& name : sv) EXPECT_EQ(name.rfind("mwsf", 0), std::string::npos) << name;
  for (const std::string& name : sv) EXPECT_EQ(name.rfind("spike_act", 0), std::string::npos);
}

// The (Q Kᵀ) V cost is what the interpreter counts for the two products as they run now.
TEST(ReassociateAttention, QkFirstCostEqualsTheInterpretersCountedAcs) {
  const ir::Graph& g = tiny_graph(2);
  const auto inputs = tiny_inputs(g, 2);
  const auto orders = passes::choose_attention_order(g, inputs);
  ir::RunOptions options;
  options.precision = ir::Precision::f64;
  std::vector<double> ac(g.nodes.size(), 0.0);
  for (const ir::Inputs& in : inputs) {
    const ir::RunResult r = ir::run(g, in, options);
    for (size_t i = 0; i < g.nodes.size(); ++i) ac[i] += r.node_stats[i].ac;
  }
  ASSERT_FALSE(orders.empty());
  for (const passes::AttentionOrder& o : orders) {
    double counted = 0;
    for (size_t i = 0; i < g.nodes.size(); ++i)
      if (g.nodes[i].name == o.qk || g.nodes[i].name == o.sv) counted += ac[i];
    EXPECT_DOUBLE_EQ(o.qk_first_ac, counted) << o.sv;
    EXPECT_GT(o.kv_first_ac, 0) << o.sv;
    EXPECT_EQ(o.kv_first, o.kv_first_ac < o.qk_first_ac) << o.sv;
  }
}

TEST(ReassociateAttention, LeavesTheGraphUnchangedUntilTheIrHasAKvProduct) {
  const ir::Graph& g = tiny_graph(1);
  const ir::Graph out = passes::reassociate_attention(g);
  EXPECT_EQ(out.nodes.size(), g.nodes.size());
}

}  // namespace
