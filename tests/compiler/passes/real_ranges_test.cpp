#include "compiler/passes/real_ranges.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>

#include "compiler/passes/orthogonal_as_linear.h"
#include "compiler/passes/pipeline.h"
#include "compiler/passes/quantize.h"
#include "compiler/passes/side_by_side.h"
#include "ir/printer.h"
#include "tests/compiler/passes/fold_testing.h"

namespace {

// tiny through the pipeline one pass at a time as the compile driver runs it, with the ranges
// reassociate_attention's runs record.
struct Measured {
  ir::Graph inference;
  passes::RealRanges ranges;
  std::vector<ir::Inputs> calibration;
};

const Measured& tiny_measured() {
  static const Measured m = [] {
    Measured out;
    ir::Graph g = fold_testing::tiny_training_graph(1);
    const std::vector<ir::Inputs> observations = fold_testing::observations(g, 5, 2);
    for (const passes::Pass& pass : passes::pipeline_passes()) {
      passes::PassReport report;
      g = passes::run_pass(pass, std::move(g), observations, report, &out.ranges);
    }
    for (const ir::Inputs& in : observations) out.calibration.push_back(ir::select_inputs(g, in));
    out.inference = std::move(g);
    return out;
  }();
  return m;
}

// Every parameter of `a` equal to `b`'s, by key, element for element.
void expect_same_params(const ir::Graph& a, const ir::Graph& b) {
  ASSERT_EQ(a.params.size(), b.params.size());
  for (const auto& [key, tensor] : a.params) {
    ASSERT_TRUE(b.params.count(key)) << key;
    EXPECT_EQ(tensor.data, b.params.at(key).data) << key;
  }
}

TEST(RealRanges, ReassociateAttentionRecordsEveryRealValueQuantizeScales) {
  const Measured& m = tiny_measured();
  EXPECT_EQ(m.ranges.observations, 2);
  int64_t real = 0;
  for (const ir::Node& node : m.inference.nodes) {
    const ir::Value& v = m.inference.value(node.outputs.at(0));
    if (node.op == ir::Op::input || v.domain != ir::Domain::real) continue;
    ++real;
    EXPECT_TRUE(m.ranges.max_abs.count(v.name)) << v.name;
  }
  EXPECT_GT(real, 50);
}

TEST(RealRanges, TheRecordedRangesAreTheOnesQuantizeMeasuresOnTheInferenceForm) {
  const Measured& m = tiny_measured();
  // quantize measures the graph with its transforms as linear layers.
  const passes::RealRanges own =
      passes::measure_real_ranges(passes::orthogonal_as_linear(m.inference), m.calibration);
  ASSERT_EQ(own.observations, 2);
  for (const auto& [name, max_abs] : own.max_abs) {
    ASSERT_TRUE(m.ranges.max_abs.count(name)) << name;
    EXPECT_EQ(m.ranges.max_abs.at(name), max_abs) << name;
  }
}

TEST(RealRanges, QuantizeOnTheRecordedRangesMakesTheGraphItsOwnRunsMake) {
  const Measured& m = tiny_measured();
  const ir::Graph own = passes::quantize(m.inference, {}, m.calibration);
  const ir::Graph reused = passes::quantize(m.inference, {}, m.calibration, &m.ranges);
  EXPECT_EQ(ir::print(own), ir::print(reused));
  expect_same_params(own, reused);
}

// The out_scale quantize gives the value `name` (its producer's attribute).
double out_scale(const ir::Graph& fixed, const std::string& name) {
  const ir::Value& v = fixed.value(fixed.find_value(name));
  return fixed.nodes.at(static_cast<size_t>(v.producer_node)).attrs.get_float("out_scale");
}

// The first real value computed by a node of `g`.
std::string first_computed_real(const ir::Graph& g) {
  for (const ir::Node& node : g.nodes)
    if (node.op != ir::Op::input && g.value(node.outputs.at(0)).domain == ir::Domain::real)
      return g.value(node.outputs.at(0)).name;
  return {};
}

TEST(RealRanges, QuantizeReadsTheGridsFromTheRecordWhenItCoversTheGraph) {
  const Measured& m = tiny_measured();
  const std::string name = first_computed_real(m.inference);
  passes::RealRanges wider = m.ranges;
  wider.max_abs.at(name) *= 64;  // six more bits: the grid is 2^6 coarser
  const ir::Graph own = passes::quantize(m.inference, {}, m.calibration);
  const ir::Graph fixed = passes::quantize(m.inference, {}, m.calibration, &wider);
  EXPECT_EQ(out_scale(fixed, name), 64 * out_scale(own, name));
}

TEST(RealRanges, QuantizeMeasuresItselfWhenTheRecordMissesAValueOrAnObservation) {
  const Measured& m = tiny_measured();
  const std::string name = first_computed_real(m.inference);
  const ir::Graph own = passes::quantize(m.inference, {}, m.calibration);
  passes::RealRanges missing = m.ranges;
  missing.max_abs.erase(name);
  for (auto& [key, max_abs] : missing.max_abs) max_abs *= 64;  // would move every grid if read
  EXPECT_EQ(ir::print(passes::quantize(m.inference, {}, m.calibration, &missing)), ir::print(own));
  passes::RealRanges fewer = m.ranges;
  fewer.observations = 1;
  fewer.max_abs.at(name) *= 64;
  EXPECT_EQ(ir::print(passes::quantize(m.inference, {}, m.calibration, &fewer)), ir::print(own));
}

TEST(SideBySide, RunsEveryTaskAndRethrowsTheLowestNumberedError) {
  std::atomic<int> ran{0};
  std::vector<std::function<void()>> tasks;
  for (int i = 0; i < 5; ++i)
    tasks.push_back([&ran, i] {
      ++ran;
      if (i == 1 || i == 3) throw std::runtime_error("task " + std::to_string(i));
    });
  try {
    passes::run_side_by_side(tasks);
    FAIL() << "the tasks' errors were not rethrown";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "task 1");
  }
  EXPECT_EQ(ran.load(), 5);
}

}  // namespace
