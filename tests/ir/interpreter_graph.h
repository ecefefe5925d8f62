// Small graphs for the interpreter tests, built value by value without the frontend, and the
// helpers to run them.
#pragma once

#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "ir/graph.h"
#include "ir/interpreter.h"
#include "ir/tensor.h"

namespace interpreter_graph {

// The declared output of a node.
struct Out {
  ir::Shape shape;
  ir::Domain domain = ir::Domain::real;
  ir::Timing timing = ir::Timing::fixed;
  double unit = 1.0;
};

class TestGraph {
 public:
  explicit TestGraph(int64_t timesteps = 4) {
    graph.model = "test";
    graph.timesteps = timesteps;
  }

  ir::ValueId input(const std::string& name, ir::Shape shape,
                    ir::Domain domain = ir::Domain::real, ir::Timing timing = ir::Timing::fixed,
                    double unit = 1.0) {
    return node(ir::Op::input, name, {}, {std::move(shape), domain, timing, unit});
  }

  // Adds a node named `name` whose one output value is also called `name`.
  ir::ValueId node(ir::Op op, const std::string& name, std::vector<ir::ValueId> inputs, Out out,
                   ir::Attrs attrs = {}, std::map<std::string, std::string> params = {}) {
    ir::Value v;
    v.name = name;
    v.shape = std::move(out.shape);
    v.domain = out.domain;
    v.timing = out.timing;
    v.unit = out.unit;
    const ir::ValueId id = graph.add_value(std::move(v));
    ir::Node n;
    n.op = op;
    n.name = name;
    n.inputs = std::move(inputs);
    n.outputs = {id};
    n.attrs = std::move(attrs);
    n.params = std::move(params);
    graph.add_node(std::move(n));
    return id;
  }

  void param(const std::string& key, ir::Shape shape, std::vector<double> data) {
    ir::Tensor t;
    t.shape = std::move(shape);
    t.data = std::move(data);
    graph.params[key] = std::move(t);
  }

  void output(ir::ValueId id) { graph.outputs.push_back(id); }

  ir::Graph graph;
};

inline ir::Tensor tensor(ir::Shape shape, std::vector<double> data) {
  ir::Tensor t;
  t.shape = std::move(shape);
  t.data = std::move(data);
  return t;
}

inline ir::Trace fixed_trace(ir::Shape shape, std::vector<double> data) {
  ir::Trace t;
  t.shape = std::move(shape);
  t.timing = ir::Timing::fixed;
  t.steps = {std::move(data)};
  return t;
}

inline ir::Trace timed_trace(ir::Shape shape, std::vector<std::vector<double>> steps) {
  ir::Trace t;
  t.shape = std::move(shape);
  t.timing = ir::Timing::timed;
  t.steps = std::move(steps);
  return t;
}

// n numbers uniform in [lo, hi), reproducible from `seed`.
inline std::vector<double> random_values(size_t n, uint32_t seed, double lo = -1.0,
                                         double hi = 1.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> dist(lo, hi);
  std::vector<double> v(n);
  for (double& x : v) x = dist(rng);
  return v;
}

// n values in {0, 1} with P(1) = p.
inline std::vector<double> random_spikes(size_t n, uint32_t seed, double p = 0.3) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution dist(p);
  std::vector<double> v(n);
  for (double& x : v) x = dist(rng) ? 1.0 : 0.0;
  return v;
}

// Rounds every number to float32, as a float32 run sees its inputs and parameters.
inline std::vector<double> as_f32(std::vector<double> v) {
  for (double& x : v) x = static_cast<double>(static_cast<float>(x));
  return v;
}

inline ir::Attrs attrs(std::initializer_list<std::pair<const char*, ir::AttrValue>> entries) {
  ir::Attrs a;
  for (const auto& [key, value] : entries) a.set(key, value);
  return a;
}

// Runs the graph and returns the result.
inline ir::RunResult run(const TestGraph& g, const ir::Inputs& inputs,
                         ir::Precision precision = ir::Precision::f64, ir::RunOptions options = {}) {
  options.precision = precision;
  return ir::run(g.graph, inputs, options);
}

// The stats of the node producing value `name`.
inline const ir::NodeStats& stats_of(const TestGraph& g, const ir::RunResult& r,
                                     const std::string& name) {
  const ir::ValueId id = g.graph.find_value(name);
  return r.node_stats.at(static_cast<size_t>(g.graph.value(id).producer_node));
}

// Tolerance of a float32 result of magnitude `scale` built from `terms` rounded operations.
inline double f32_tolerance(double scale, double terms) {
  return 4.0 * 6e-8 * scale * terms + 1e-30;
}

}  // namespace interpreter_graph
