#include "compiler/passes/cse.h"

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "compiler/frontend/model_config.h"
#include "ir/verifier.h"
#include "tests/compiler/passes/pass_equivalence.h"

namespace {

using pass_testing::count_ops;
using pass_testing::expect_same_behaviour;
using pass_testing::tiny_graph;
using pass_testing::tiny_inputs;

// The neuron populations Eq. (fusion_projection) and SpikeACT duplicate, each with the one
// that survives (the first in program order).
std::vector<std::pair<std::string, std::string>> duplicated_populations(int64_t mwsf_layers) {
  std::vector<std::pair<std::string, std::string>> merged;
  for (int64_t i = 0; i < mwsf_layers; ++i) {
    const std::string p = "mwsf." + std::to_string(i);
    merged.emplace_back(p + ".v_v.in_sn", p + ".q_v.in_sn");  // SN(Z_v)
    merged.emplace_back(p + ".v_l.in_sn", p + ".k_l.in_sn");  // SN(Z_l)
  }
  merged.emplace_back("spike_act.v.in_sn", "spike_act.k.in_sn");  // SN(M~)
  return merged;
}

TEST(Cse, MergesTheDuplicatedNeuronPopulationsOfMwsfAndSpikeAct) {
  const auto config = frontend::load_model_config("tiny");
  const ir::Graph& g = tiny_graph(1);
  const ir::Graph out = passes::cse(g);
  EXPECT_TRUE(ir::verify_all(out).empty());
  const int64_t expected = 2 * config.mwsf_layers + 1;
  EXPECT_EQ(count_ops(g, ir::Op::lif) - count_ops(out, ir::Op::lif), expected);
  EXPECT_EQ(static_cast<int64_t>(g.nodes.size() - out.nodes.size()), expected);
  for (const auto& [removed, kept] : duplicated_populations(config.mwsf_layers)) {
    EXPECT_EQ(out.find_value(removed), -1) << removed;
    EXPECT_GE(out.find_value(kept), 0) << kept;
  }
}

TEST(Cse, MergedGraphKeepsEverySpikeTrainAndTheActionsForThreeSeeds) {
  const auto config = frontend::load_model_config("tiny");
  const auto merged = duplicated_populations(config.mwsf_layers);
  for (uint64_t seed : {1, 2, 3}) {
    const ir::Graph& g = tiny_graph(seed);
    const ir::Graph out = passes::cse(g);
    const auto cmp = expect_same_behaviour(g, out, tiny_inputs(g, seed), merged);
    EXPECT_TRUE(cmp.neuron_layers_missing.empty()) << cmp.neuron_layers_missing.front();
  }
}

TEST(Cse, RunningTwiceRemovesNothingMore) {
  const ir::Graph once = passes::cse(tiny_graph(1));
  EXPECT_EQ(passes::cse(once).nodes.size(), once.nodes.size());
}

TEST(Cse, DoesNotMergeNodesThatDifferInOneAttribute) {
  ir::Graph g = tiny_graph(1);
  for (ir::Node& node : g.nodes)
    if (node.name == "spike_act.v.in_sn") node.attrs.set("v_threshold", 0.75);
  const ir::Graph out = passes::cse(g);
  EXPECT_GE(out.find_value("spike_act.v.in_sn"), 0);
}

}  // namespace
