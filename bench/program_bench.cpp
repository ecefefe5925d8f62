// Whole-program steps on the tiny model compiled in-process (bench/tiny_compilation.h): anneal
// moves, the traffic profile, the binary's load, and the simulator's slice-by-slice synaptic
// layer.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "bench/tiny_compilation.h"
#include "compiler/mapping/anneal_placer.h"
#include "compiler/mapping/chip_assignment.h"
#include "compiler/mapping/exchanges.h"
#include "compiler/mapping/placer.h"
#include "compiler/mapping/traffic.h"
#include "ir/cost.h"
#include "ir/interpreter.h"
#include "runtime/program.h"
#include "sim/functional_synaptic.h"
#include "sim/slice_geometry.h"
#include "sim/slice_work.h"

namespace {

using benchmark::Counter;

// The placement problem `mapping::place` hands the placer for tiny's partitioned map.
const mapping::PlacementProblem& tiny_problem() {
  static const mapping::PlacementProblem problem = [] {
    const driver::Compilation& c = bench::tiny_compilation();
    mapping::PlacementProblem p;
    p.board = c.map.board;
    p.slices = static_cast<int32_t>(c.map.slices.size());
    p.edges = mapping::edges_with_exchanges(c.map);
    p.chip_of_slice = mapping::assign_chips(p.slices, p.edges, p.board.chips,
                                            c.hw.tiles_per_chip(), 1);
    return p;
  }();
  return problem;
}

// The anneal placer with a fixed number of moves (its hilbert and greedy starts included).
void BM_AnnealPlace_Tiny(benchmark::State& state) {
  const mapping::PlacementProblem& problem = tiny_problem();
  mapping::AnnealOptions options;
  options.moves = state.range(0);
  const auto placer = mapping::make_anneal_placer(options);
  for (auto _ : state) benchmark::DoNotOptimize(placer->place(problem).objective);
  state.counters["moves/s"] = Counter(static_cast<double>(options.moves),
                                      Counter::kIsIterationInvariantRate);
  state.counters["slices"] = Counter(problem.slices);
  state.counters["edges"] = Counter(static_cast<double>(problem.edges.size()));
}
BENCHMARK(BM_AnnealPlace_Tiny)->Arg(2000)->Arg(20000)
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);

// The traffic profile: one fixed-point interpreter run per observation (one here).
// The fixed-point graph is the binary's (a compile that emits a binary frees its own copy).
void BM_TrafficProfile_Tiny(benchmark::State& state) {
  const ir::Graph& fixed = bench::tiny_program().graph;
  if (fixed.nodes.empty()) {
    state.SkipWithError("tiny's fixed-point graph is empty");
    return;
  }
  const std::vector<ir::Inputs> observations{
      ir::select_inputs(fixed, bench::tiny_compilation().calibration.front())};
  for (auto _ : state)
    benchmark::DoNotOptimize(mapping::profile_traffic(fixed, observations).data());
  state.counters["nodes/s"] =
      Counter(static_cast<double>(fixed.nodes.size()), Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_TrafficProfile_Tiny)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

// The loader on tiny's binary bytes: header, flatbuffer, checksums, decoding and every check.
void BM_LoadProgram_Tiny(benchmark::State& state) {
  const std::string& bytes = bench::tiny_compilation().binary;
  for (auto _ : state)
    benchmark::DoNotOptimize(runtime::load_program_bytes(bytes, "tiny").graph.nodes.size());
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(bytes.size()));
}
BENCHMARK(BM_LoadProgram_Tiny)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

// The simulator's functional execution of tiny's synaptic layer with the most dense MACs, slice
// by slice, on its input from the fixed-point interpreter.
struct SimLayer {
  int32_t layer = -1;
  std::vector<sim::SomaGroup> groups;
  ir::Trace input;
};
const SimLayer& largest_sim_layer() {
  static const SimLayer chosen = [] {
    const runtime::Program& p = bench::tiny_program();
    SimLayer s;
    double most = -1;
    for (size_t l = 0; l < p.map.layers.size(); ++l) {
      const ir::Node& main = p.graph.nodes[static_cast<size_t>(p.map.layers[l].main_node)];
      if (!sim::runs_slice_by_slice(main)) continue;
      const double macs = ir::dense_macs_per_execution(p.graph, main);
      if (macs > most) {
        most = macs;
        s.layer = static_cast<int32_t>(l);
      }
    }
    const mapping::Layer& info = p.map.layers[static_cast<size_t>(s.layer)];
    const ir::Node& main = p.graph.nodes[static_cast<size_t>(info.main_node)];
    s.groups = sim::soma_groups(p.map, s.layer, sim::synaptic_fan_in(p.graph, main, p.stored_weights));
    ir::RunOptions options;
    options.precision = ir::Precision::f64;
    options.keep.insert(p.graph.value(main.inputs.at(0)).name);
    const ir::Inputs inputs =
        ir::select_inputs(p.graph, bench::tiny_compilation().calibration.front());
    s.input = ir::run(p.graph, inputs, options).values.at(p.graph.value(main.inputs.at(0)).name);
    return s;
  }();
  return chosen;
}

void BM_SimSynapticLayer_TinyLargest(benchmark::State& state) {
  const runtime::Program& p = bench::tiny_program();
  const SimLayer& s = largest_sim_layer();
  const sim::LayerView view{p.graph, p.map, s.layer, s.groups, p.profile, p.stored_weights};
  const mapping::Layer& info = view.info();
  ir::NodeStats stats;
  for (auto _ : state) {
    sim::WorkTable work(p.map.slices.size());
    for (int32_t id : info.slices) {
      sim::SliceWork fresh;
      fresh.phases = sim::phase_count(view.slice(id), info);
      work[static_cast<size_t>(id)].assign(
          static_cast<size_t>(std::max<int64_t>(1, info.executions)), fresh);
    }
    stats = ir::NodeStats{};
    benchmark::DoNotOptimize(sim::run_synaptic_layer(view, s.input, stats, work).steps.data());
  }
  state.SetLabel(info.name);
  state.counters["events/s"] = Counter(stats.ac, Counter::kIsIterationInvariantRate);
  state.counters["dense_MACs/s"] = Counter(stats.dense_macs * static_cast<double>(stats.executions),
                                           Counter::kIsIterationInvariantRate);
  state.counters["slices"] = Counter(static_cast<double>(info.slices.size()));
}
BENCHMARK(BM_SimSynapticLayer_TinyLargest)->MeasureProcessCPUTime()->Unit(benchmark::kMicrosecond);

}  // namespace
