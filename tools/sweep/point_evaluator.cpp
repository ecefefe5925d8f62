#include "tools/sweep/point_evaluator.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <tuple>

#include <fmt/core.h>

#include "compiler/driver/driver.h"
#include "compiler/mapping/partition.h"
#include "compiler/mapping/traffic.h"
#include "ir/error.h"
#include "runtime/program.h"
#include "runtime/program_check.h"
#include "sim/simulator.h"
#include "tools/lowering.h"
#include "tools/observation_input.h"
#include "tools/profile_variant.h"

namespace sweep {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// What a point asks for, and the keys of the stages it shares.
struct Plan {
  nlohmann::json values;
  runtime::HardwareProfile profile;
  std::string profile_error;  // the varied profile does not load
  int weight_bits = 0;
  int32_t chips = 0;
  std::string placer = "anneal";
  std::string quantize_key, partition_key, mapping_key;
};

template <class T>
struct Cached {
  std::string key;
  std::optional<T> value;
  std::string error;  // the stage failed for this key
  bool holds(const std::string& k) const { return !key.empty() && key == k; }
};

struct FixedStage {
  ir::Graph fixed;
  mapping::TrafficProfile traffic;
  ir::Inputs inputs;       // the simulated observation, bound to the graph
  int64_t timesteps = 0;   // a graph's own inputs: T (0: the graph's)
};

struct PartitionStage {
  mapping::CoreMap map;
  mapping::PartitionSummary summary;
};

struct MappingStage {
  runtime::Program program;
  sim::Dataflow dataflow;
  sim::FunctionalResult functional;
  int64_t tiles = 0;
};

}  // namespace

struct PointEvaluator::State {
  const SweepSpec& spec;
  std::vector<PointCoords> points;
  SharedWork stats;
  std::optional<driver::Compilation> floated;
  driver::CompileOptions options;
  Cached<FixedStage> fixed;
  Cached<PartitionStage> partition;
  Cached<MappingStage> mapping;
  double functional_s = 0;  // of the current point: its mapping's functional execution

  State(const SweepSpec& s, std::vector<PointCoords> p) : spec(s), points(std::move(p)) {
    options = tools::compile_options(spec.lowering, passes::pipeline_passes().back().name);
    options.mapping.allocation = mapping::fold_allocation_named(spec.partition, "partition");
    options.mapping.seed = spec.placement_seed;
  }

  Plan plan_of(int64_t index) const {
    const PointCoords& point = points.at(static_cast<size_t>(index));
    Plan plan;
    plan.values = point_values(spec, point);
    nlohmann::json root = nlohmann::json::parse(spec.base.json_text);
    nlohmann::json partition_figures = nlohmann::json::object();
    nlohmann::json mapping_figures = nlohmann::json::object();
    bool varied = false;
    for (size_t k = 0; k < spec.axes.size(); ++k) {
      const Axis& axis = spec.axes[k];
      const nlohmann::json& value = axis.values[static_cast<size_t>(point[k])];
      switch (axis.kind) {
        case AxisKind::chips: plan.chips = value.get<int32_t>(); break;
        case AxisKind::weight_bits: plan.weight_bits = value.get<int>(); break;
        case AxisKind::placer: plan.placer = value.get<std::string>(); break;
        case AxisKind::figure: {
          tools::profile_entry(root, axis.field)["value"] = value;
          varied = true;
          const FigureLevel level = figure_level(axis.field);
          if (level == FigureLevel::quantize || level == FigureLevel::partition)
            partition_figures[axis.key] = value;
          else if (level == FigureLevel::mapping)
            mapping_figures[axis.key] = value;
          break;
        }
      }
    }
    if (!varied) {
      plan.profile = spec.base;
    } else {
      try {
        plan.profile = runtime::parse_hardware_profile(
            root.dump(2), fmt::format("the '{}' profile of sweep point {}", spec.base.name, index));
      } catch (const ir::Error& e) {
        plan.profile_error = e.what();
      }
    }
    if (plan.weight_bits == 0)
      plan.weight_bits = spec.lowering.weight_bits != 0 ? spec.lowering.weight_bits
                                                        : plan.profile.weight_bits;
    plan.quantize_key = fmt::format("w{}/m{}", plan.weight_bits, plan.profile.membrane_bits);
    plan.partition_key =
        fmt::format("{}|chips {}|{}", plan.quantize_key, plan.chips, partition_figures.dump());
    plan.mapping_key =
        fmt::format("{}|{}|{}", plan.partition_key, plan.placer, mapping_figures.dump());
    return plan;
  }

  const driver::Compilation& float_graph() {
    if (!floated) {
      floated = driver::compile(options);
      ++stats.float_graphs;
    }
    return *floated;
  }

  // Runs `make` for `key` unless the cache holds it; a failure is kept for the key and rethrown.
  template <class T, class Make>
  T& stage(Cached<T>& cache, const std::string& key, Make make) {
    if (!cache.holds(key)) {
      cache.key = key;
      cache.value.reset();
      cache.error.clear();
      try {
        cache.value.emplace(make());
      } catch (const ir::Error& e) {
        cache.error = e.what();
      }
    }
    if (!cache.error.empty()) throw ir::Error(cache.error);
    return *cache.value;
  }

  const FixedStage& fixed_stage(const Plan& plan) {
    return stage(fixed, plan.quantize_key, [&] {
      const driver::Compilation& c = float_graph();
      // The later stages are recomputed under this key.
      partition = {};
      mapping = {};
      FixedStage s;
      ++stats.quantizations;
      s.fixed = driver::quantize_at(c, options, plan.weight_bits, plan.profile.membrane_bits);
      if (c.nir) s.traffic = mapping::uniform_traffic(s.fixed, options.nir_firing_rate);
      else s.traffic = mapping::profile_traffic(s.fixed, {c.calibration.front()});
      if (tools::takes_observation(s.fixed)) {
        const input::Observation obs = tools::load_observation_for(spec.observation, c.config);
        s.inputs = ir::select_inputs(s.fixed, tools::bind_for(obs, spec.observation, c.config));
      } else {
        tools::GraphInputs in = tools::load_graph_inputs(spec.observation, s.fixed);
        s.inputs = std::move(in.inputs);
        s.timesteps = in.timesteps;
      }
      return s;
    });
  }

  const PartitionStage& partition_stage(const Plan& plan, const FixedStage& f) {
    return stage(partition, plan.partition_key, [&] {
      mapping = {};
      PartitionStage s;
      mapping::PartitionOptions p;
      p.chips = plan.chips;
      p.allocation = options.mapping.allocation;
      ++stats.partitions;
      s.map = mapping::partition_with_traffic(f.fixed, plan.profile, p, f.traffic, &s.summary);
      try {
        runtime::check_partitioned_map(s.map, f.fixed, plan.profile);
      } catch (const ir::Error& e) {
        throw ir::Error(std::string("stage partition left an invalid core map: ") + e.what());
      }
      return s;
    });
  }

  MappingStage& mapping_stage(const Plan& plan, const FixedStage& f,
                                    const PartitionStage& p) {
    return stage(mapping, plan.mapping_key, [&] {
      driver::CompileOptions o;
      o.mapping = options.mapping;
      o.mapping.strategy = plan.placer;
      o.mapping.chips = plan.chips;
      ++stats.mappings;
      driver::Mapped m = driver::place_route_codegen(f.fixed, plan.profile, p.map, o);
      MappingStage s{std::move(m.program), {}, {}, p.summary.tiles};
      if (f.timesteps > 0) runtime::set_timesteps(s.program, f.timesteps);
      const auto functional_start = std::chrono::steady_clock::now();
      s.dataflow = sim::dataflow_of(s.program);
      s.functional = sim::execute(s.program, f.inputs);
      functional_s = seconds_since(functional_start);
      ++stats.functional_runs;
      return s;
    });
  }

  nlohmann::json figures_of(const Plan& plan, MappingStage& m) {
    const runtime::HardwareProfile shared = m.program.profile;
    m.program.profile = plan.profile;
    sim::ChunkReport r;
    try {
      r = sim::report_chunk(m.program, m.dataflow, m.functional, {}, sim::SimOptions{});
    } catch (...) {
      m.program.profile = shared;
      throw;
    }
    m.program.profile = shared;
    ++stats.chunk_reports;
    nlohmann::json terms = nlohmann::json::object();
    for (const sim::EnergyTerm& t : r.hardware_energy.terms) terms[t.name] = t.pj * 1e-9;
    const sim::LatencyBreakdown& b = r.timing.breakdown;
    return {{"chips", m.program.map.board.chips},
            {"tiles", m.tiles},
            {"latency_cycles", r.timing.latency_cycles},
            {"latency_us", r.latency_us},
            {"breakdown_cycles", {{"compute", b.compute_cycles},
                                  {"noc", b.noc_cycles},
                                  {"interchip", b.interchip_cycles},
                                  {"load_imbalance", b.load_imbalance_cycles},
                                  {"barrier", b.barrier_cycles},
                                  {"dram", b.dram_cycles}}},
            {"paper_mj", r.paper_energy.total_pj() * 1e-9},
            {"hardware_mj", r.hardware_energy.total_pj() * 1e-9},
            {"hardware_terms_mj", terms},
            {"packet_hops", r.counters.total.packet_hops},
            {"peak_link_flits", r.counters.peak_link_flits}};
  }
};

PointEvaluator::PointEvaluator(const SweepSpec& spec, std::vector<PointCoords> points)
    : state_(std::make_unique<State>(spec, std::move(points))) {}

PointEvaluator::~PointEvaluator() = default;

std::string PointEvaluator::run(int64_t index) {
  State& s = *state_;
  ++s.stats.points;
  const Plan plan = s.plan_of(index);
  nlohmann::json line = {{"index", index}, {"values", plan.values}};
  const auto start = std::chrono::steady_clock::now();
  double compile_s = 0;
  s.functional_s = 0;
  s.float_graph();  // outside the point's error: an unreadable checkpoint stops the sweep
  try {
    if (!plan.profile_error.empty()) throw ir::Error(plan.profile_error);
    const FixedStage& f = s.fixed_stage(plan);
    const PartitionStage& p = s.partition_stage(plan, f);
    MappingStage& m = s.mapping_stage(plan, f, p);
    compile_s = seconds_since(start) - s.functional_s;
    const nlohmann::json figures = s.figures_of(plan, m);
    for (const auto& [k, v] : figures.items()) line[k] = v;
  } catch (const ir::Error& e) {
    line["error"] = e.what();
    ++s.stats.failed;
    if (compile_s == 0) compile_s = seconds_since(start) - s.functional_s;
  }
  line["compile_s"] = compile_s;
  line["simulate_s"] = seconds_since(start) - compile_s;
  return line.dump();
}

std::vector<int64_t> PointEvaluator::sharing_order(std::vector<int64_t> todo) const {
  std::vector<std::tuple<std::string, std::string, std::string, int64_t>> keyed;
  for (int64_t i : todo) {
    const Plan p = state_->plan_of(i);
    keyed.emplace_back(p.quantize_key, p.partition_key, p.mapping_key, i);
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<int64_t> out;
  for (const auto& k : keyed) out.push_back(std::get<3>(k));
  return out;
}

const SharedWork& PointEvaluator::stats() const { return state_->stats; }

SplitLine strip_timings(const std::string& line) {
  nlohmann::json j = nlohmann::json::parse(line);
  nlohmann::json times = {{"index", j["index"]}};
  for (const char* k : kTimingKeys)
    if (j.contains(k)) {
      times[k] = j[k];
      j.erase(k);
    }
  return {j.dump(), times.dump()};
}

}  // namespace sweep
