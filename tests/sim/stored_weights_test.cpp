// The simulator on a program whose synaptic weights stayed in their stored 8-bit form
// (runtime::LoadOptions::keep_synaptic_weights_stored) computes what it computes on the fully
// decoded program: the same outputs, node statistics, counts and latency.
#include <gtest/gtest.h>

#include "compiler/codegen/emit_binary.h"
#include "runtime/program.h"
#include "sim/simulator.h"
#include "tests/sim/sim_testing.h"
#include "tests/test_paths.h"

namespace {

TEST(StoredWeights, SimulatingWithStoredWeightsGivesTheDecodedProgramsResult) {
  const runtime::Program& decoded = sim_testing::tiny_program("greedy", "tianjic");
  const std::string path = testing_paths::temp_dir("sim_stored") + "/tiny.ntb";
  codegen::write_binary(path, decoded.graph, decoded.profile, decoded.map);
  runtime::LoadOptions options;
  options.keep_synaptic_weights_stored = true;
  const runtime::Program stored = runtime::load_program(path, options);
  ASSERT_FALSE(stored.stored_weights.empty());

  const sim::SimResult want = sim::simulate(decoded, sim_testing::tiny_observation());
  const sim::SimResult got = sim::simulate(stored, sim_testing::tiny_observation());
  ASSERT_EQ(got.outputs.size(), want.outputs.size());
  for (const auto& [name, trace] : want.outputs) EXPECT_EQ(got.outputs.at(name).steps, trace.steps) << name;
  ASSERT_EQ(got.node_stats.size(), want.node_stats.size());
  for (size_t n = 0; n < want.node_stats.size(); ++n) {
    EXPECT_EQ(got.node_stats[n].events, want.node_stats[n].events) << n;
    EXPECT_EQ(got.node_stats[n].dense_macs, want.node_stats[n].dense_macs) << n;
  }
  EXPECT_EQ(got.first_chunk.timing.latency_cycles, want.first_chunk.timing.latency_cycles);
  EXPECT_EQ(got.first_chunk.counters.total.synaptic_ops, want.first_chunk.counters.total.synaptic_ops);
  EXPECT_EQ(got.first_chunk.counters.total.flits, want.first_chunk.counters.total.flits);
  EXPECT_EQ(got.first_chunk.hardware_energy.total_pj(), want.first_chunk.hardware_energy.total_pj());
}

}  // namespace
