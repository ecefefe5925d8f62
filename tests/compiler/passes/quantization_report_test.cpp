#include "compiler/passes/quantization_report.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "compiler/passes/quantize.h"
#include "ir/shape_inference.h"

namespace {

ir::Node multispike_reading(ir::ValueId input, const std::string& name) {
  ir::Node ms;
  ms.op = ir::Op::multispike;
  ms.name = name;
  ms.inputs = {input};
  ms.attrs.set("D", int64_t{4});
  return ms;
}

// x -> lif a -> multispike b (a layer reading another layer's spikes) and x -> multispike c (a
// layer sharing its input with a).
ir::Graph chain() {
  ir::Graph g;
  g.model = "chain";
  g.timesteps = 4;
  const ir::ValueId x = ir::add_input(g, "x", {512}, ir::Domain::real, ir::Timing::fixed);
  ir::Node lif;
  lif.op = ir::Op::lif;
  lif.name = "a";
  lif.inputs = {x};
  lif.attrs.set("tau", 2.0);
  lif.attrs.set("decay_input", true);
  lif.attrs.set("v_threshold", 0.5);
  lif.attrs.set("v_reset", 0.0);
  const ir::ValueId a = ir::add_op(g, lif, "a");
  const ir::ValueId b = ir::add_op(g, multispike_reading(a, "b"), "b");
  const ir::ValueId c = ir::add_op(g, multispike_reading(x, "c"), "c");
  g.outputs = {b, c};
  return g;
}

std::vector<ir::Inputs> observations(uint64_t seed, int count) {
  std::vector<ir::Inputs> out;
  uint64_t state = seed;
  for (int o = 0; o < count; ++o) {
    ir::Tensor x = ir::make_tensor({512}, 0.0, ir::DType::f64);
    for (double& v : x.data) {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      v = static_cast<double>(state >> 11) / 9007199254740992.0 * 3.0 - 0.5;
    }
    out.push_back({{"x", x}});
  }
  return out;
}

// Counts, over all steps, the outputs of `name` and those equal in both runs.
struct Counted {
  int64_t equal = 0, elements = 0;
  void add(const ir::RunResult& want, const ir::RunResult& got, const std::string& name) {
    const auto& a = want.values.at(name).steps;
    const auto& b = got.values.at(name).steps;
    for (size_t t = 0; t < a.size(); ++t)
      for (size_t i = 0; i < a[t].size(); ++i) {
        equal += a[t][i] == b.at(t).at(i);
        ++elements;
      }
  }
  double fraction() const { return static_cast<double>(equal) / static_cast<double>(elements); }
};

// Teacher forcing by its definition: b fed the float graph's own spikes of a; a and c read the
// graph input, so forced they run as free.
TEST(QuantizationReport, ALayerReadingAnotherLayersSpikesIsForcedWithTheFloatSpikes) {
  const ir::Graph f = chain();
  ir::Graph fixed = passes::quantize(f, {}, observations(3, 2));
  // Twice the threshold quantize chose: a's fixed-point spikes differ from the float ones, so
  // b fed a's float spikes and b fed a's fixed-point spikes agree differently.
  for (ir::Node& node : fixed.nodes)
    if (node.name == "a")
      node.attrs.set("threshold_code", 2 * node.attrs.get_int("threshold_code"));
  const std::vector<ir::Inputs> evaluation = observations(11, 2);
  const passes::QuantizationReport report = passes::report_quantization(f, fixed, evaluation);
  ASSERT_EQ(report.layers.size(), 3u);
  ir::RunOptions keep;
  keep.precision = ir::Precision::f64;
  keep.keep = {"a", "b", "c"};
  Counted free_a, forced_b, free_b, free_c;
  for (const ir::Inputs& in : evaluation) {
    const ir::RunResult ref = ir::run(f, in, keep);
    const ir::RunResult free = ir::run(fixed, in, keep);
    ir::RunOptions fed = keep;
    fed.feeds["a"] = ref.values.at("a");
    const ir::RunResult forced = ir::run(fixed, in, fed);
    free_a.add(ref, free, "a");
    free_b.add(ref, free, "b");
    forced_b.add(ref, forced, "b");
    free_c.add(ref, free, "c");
  }
  ASSERT_NE(forced_b.equal, free_b.equal) << "a's spikes should differ between the graphs";
  ASSERT_LT(free_a.fraction(), 1.0);
  EXPECT_EQ(report.layers[0].name, "a");
  EXPECT_EQ(report.layers[0].teacher_forced, free_a.fraction());
  EXPECT_EQ(report.layers[1].name, "b");
  EXPECT_EQ(report.layers[1].teacher_forced, forced_b.fraction());
  EXPECT_EQ(report.layers[1].free_running, free_b.fraction());
  EXPECT_EQ(report.layers[2].name, "c");
  EXPECT_EQ(report.layers[2].teacher_forced, free_c.fraction());
  EXPECT_EQ(report.layers[2].free_running, free_c.fraction());
}

}  // namespace
