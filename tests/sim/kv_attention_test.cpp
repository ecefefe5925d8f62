// tiny with every reassociable attention in the key-value-first order (kv_matmul, q_kv_matmul;
// the SIE's with its key mask): the binary carries the two ops, and the simulator executes them
// slice by slice bit-exact with the fixed-point interpreter, also with the keys of kv_matmul
// split over fan-in slices.
#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <map>
#include <string>

#include "compiler/codegen/emit_binary.h"
#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/model_config.h"
#include "compiler/frontend/param_source.h"
#include "compiler/frontend/synthetic_checkpoint.h"
#include "compiler/frontend/vla_builder.h"
#include "compiler/mapping/map_model.h"
#include "compiler/passes/pipeline.h"
#include "compiler/passes/quantize.h"
#include "compiler/passes/reassociate_attention.h"
#include "ir/printer.h"
#include "runtime/hardware_profile.h"
#include "sim/functional.h"
#include "tests/sim/sim_testing.h"

namespace {

const ir::Graph& kv_first_fixed_graph() {
  static const ir::Graph graph = [] {
    const frontend::ModelConfig config = frontend::load_model_config("tiny");
    const frontend::SyntheticCheckpoint synthetic =
        frontend::make_synthetic_checkpoint(config, 3, 1, frontend::SieForm::training);
    const frontend::Checkpoint checkpoint =
        frontend::in_memory_checkpoint("synthetic tiny", synthetic.tensors, synthetic.metadata);
    frontend::CheckpointParams params(checkpoint);
    ir::Graph model = frontend::build_model(config, params);
    const std::vector<ir::Inputs> observations = frontend::calibration_inputs_for(model, 7, 2);
    ir::Graph inference = passes::run_pipeline(std::move(model), observations, nullptr);
    std::vector<passes::AttentionOrder> orders;
    for (const auto& [qk, sv] : passes::reassociable_attentions(inference)) {
      passes::AttentionOrder o;
      o.sv = inference.nodes.at(static_cast<size_t>(sv)).name;
      o.kv_first = true;
      orders.push_back(o);
    }
    inference = passes::apply_attention_orders(std::move(inference), orders);
    std::vector<ir::Inputs> calibration = frontend::calibration_inputs(config, 11, 2);
    for (ir::Inputs& in : calibration) in = ir::select_inputs(inference, std::move(in));
    return passes::quantize(inference, {}, calibration);
  }();
  return graph;
}

// Tiles of 56 axons: the SVE's kv_matmul reads 64 keys, so its keys split over two slices.
runtime::HardwareProfile narrow_tiles() {
  runtime::HardwareProfile hw = runtime::load_hardware_profile("tianjic");
  hw.axons_per_tile = 56;
  return hw;
}

const runtime::Program& program(const std::string& profile) {
  static std::map<std::string, runtime::Program> made;
  auto it = made.find(profile);
  if (it != made.end()) return it->second;
  const runtime::HardwareProfile hw =
      profile == "narrow" ? narrow_tiles() : runtime::load_hardware_profile(profile);
  mapping::MappingOptions options;
  options.strategy = "greedy";
  options.uniform_traffic = true;
  const mapping::CoreMap map = mapping::map_model(kv_first_fixed_graph(), hw, options, {});
  const std::string bytes = codegen::emit_binary(kv_first_fixed_graph(), hw, map);
  return made.emplace(profile, runtime::load_program_bytes(bytes, "tiny-kv-" + profile))
      .first->second;
}

int count_ops(const ir::Graph& g, ir::Op op) {
  int n = 0;
  for (const ir::Node& node : g.nodes) n += node.op == op;
  return n;
}

TEST(KvFirstProgram, TheBinaryCarriesTheKeyValueFirstOpsAsTheyWereCompiled) {
  const ir::Graph& g = kv_first_fixed_graph();
  EXPECT_EQ(count_ops(g, ir::Op::kv_matmul), 4);  // two SVE views, two SIE layers
  EXPECT_EQ(count_ops(g, ir::Op::q_kv_matmul), 4);
  const runtime::Program& p = program("tianjic");
  EXPECT_EQ(ir::print(p.graph), ir::print(g));
  int dynamic = 0;
  for (const mapping::Layer& layer : p.map.layers) {
    const ir::Op op = p.graph.nodes.at(static_cast<size_t>(layer.main_node)).op;
    if (op != ir::Op::kv_matmul && op != ir::Op::q_kv_matmul) continue;
    EXPECT_EQ(layer.mode, mapping::TileMode::dynamic) << layer.name;
    ++dynamic;
  }
  EXPECT_EQ(dynamic, 8);
}

class KvFirstBitExact : public ::testing::TestWithParam<std::string> {};

TEST_P(KvFirstBitExact, EveryValueAndNodeStatEqualsTheFixedPointInterpreters) {
  const runtime::Program& p = program(GetParam());
  ir::RunOptions options;
  options.precision = ir::Precision::f64;
  options.keep_all = true;
  const ir::RunResult want = ir::run(p.graph, sim_testing::tiny_observation(), options);
  sim::FunctionalOptions sim_options;
  sim_options.keep_all = true;
  const sim::FunctionalResult got = sim::execute(p, sim_testing::tiny_observation(), sim_options);
  for (const auto& [name, trace] : want.values) {
    auto it = got.values.find(name);
    ASSERT_NE(it, got.values.end()) << name << " is missing";
    ASSERT_EQ(trace.steps.size(), it->second.steps.size()) << name;
    for (size_t t = 0; t < trace.steps.size(); ++t) {
      ASSERT_EQ(trace.steps[t].size(), it->second.steps[t].size()) << name;
      EXPECT_EQ(0, std::memcmp(trace.steps[t].data(), it->second.steps[t].data(),
                               trace.steps[t].size() * sizeof(double)))
          << name << " differs at step " << t;
    }
  }
  for (size_t n = 0; n < want.node_stats.size(); ++n) {
    const ir::NodeStats &a = want.node_stats[n], &b = got.node_stats[n];
    EXPECT_EQ(std::bit_cast<uint64_t>(a.ac), std::bit_cast<uint64_t>(b.ac))
        << p.graph.nodes[n].name;
    EXPECT_EQ(std::bit_cast<uint64_t>(a.mac), std::bit_cast<uint64_t>(b.mac))
        << p.graph.nodes[n].name;
  }
  // The products' slices counted their synaptic ops and the run-time operand writes; driven by
  // spikes (the SIE's), one op per spike and synapse reached is the paper's count exactly.
  int spike_driven = 0;
  for (size_t l = 0; l < p.map.layers.size(); ++l) {
    const mapping::Layer& layer = p.map.layers[l];
    const ir::Node& main = p.graph.nodes.at(static_cast<size_t>(layer.main_node));
    const ir::Op op = main.op;
    if (op != ir::Op::kv_matmul && op != ir::Op::q_kv_matmul) continue;
    int64_t ops = 0, writes = 0;
    for (int32_t s : layer.slices)
      for (const sim::SliceWork& w : got.work.at(static_cast<size_t>(s))) {
        ops += w.synaptic_ops;
        writes += w.synapse_writes;
      }
    EXPECT_GT(ops, 0) << layer.name;
    EXPECT_GT(writes, 0) << layer.name;
    if (p.graph.value(main.inputs.at(0)).domain != ir::Domain::spike) continue;
    EXPECT_DOUBLE_EQ(static_cast<double>(ops),
                     want.node_stats.at(static_cast<size_t>(layer.main_node)).ac)
        << layer.name;
    ++spike_driven;
  }
  EXPECT_EQ(spike_driven, 4);  // the SIE's kv_matmul and q_kv_matmul, two layers
}

TEST(KvFirstProgram, NarrowTilesSplitTheKeysOfTheVisualKvProductOverFanInSlices) {
  const runtime::Program& p = program("narrow");
  int split = 0;
  for (const mapping::Layer& layer : p.map.layers) {
    if (p.graph.nodes.at(static_cast<size_t>(layer.main_node)).op != ir::Op::kv_matmul) continue;
    for (int32_t s : layer.slices)
      split += p.map.slices.at(static_cast<size_t>(s)).soma_slice != s;
  }
  EXPECT_GT(split, 0);
}

INSTANTIATE_TEST_SUITE_P(Profiles, KvFirstBitExact,
                         ::testing::Values("tianjic", "loihi", "narrow"));

}  // namespace
