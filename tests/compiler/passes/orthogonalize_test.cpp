#include "compiler/passes/orthogonalize.h"

#include <gtest/gtest.h>

#include "ir/interpreter.h"
#include "ir/verifier.h"
#include "tests/compiler/passes/fold_testing.h"

namespace {

using fold_testing::compare;
using fold_testing::tiny_training_graph;

TEST(Orthogonalize, EveryTransformReadsMsignOfItsRawMatrixAndNoneAppliesMsign) {
  const ir::Graph& before = tiny_training_graph(1);
  const ir::Graph after = passes::orthogonalize(before);
  ir::verify(after);
  int64_t transforms = 0;
  for (size_t i = 0; i < after.nodes.size(); ++i) {
    const ir::Node& node = after.nodes[i];
    if (node.op != ir::Op::orthogonal) continue;
    ++transforms;
    EXPECT_FALSE(node.attrs.get_bool("msign")) << node.name;
    const std::string& raw_key = before.nodes[i].params.at("matrix");
    EXPECT_EQ(node.params.at("matrix"), raw_key + ".msign");
    EXPECT_EQ(after.param(node.params.at("matrix")).data, ir::msign(before.param(raw_key)).data)
        << node.name;
    EXPECT_EQ(after.params.count(raw_key), 0u) << "the raw " << raw_key << " is still stored";
  }
  EXPECT_EQ(transforms, fold_testing::count_ops(before, ir::Op::orthogonal));
  EXPECT_GT(transforms, 0);
}

TEST(Orthogonalize, InterpreterOutputsStayBitIdenticalInBothPrecisions) {
  const ir::Graph& before = tiny_training_graph(1);
  const ir::Graph after = passes::orthogonalize(before);
  const auto inputs = fold_testing::observations(before, 1, 1);
  for (ir::Precision p : {ir::Precision::f64, ir::Precision::f32}) {
    const auto a = compare(before, after, inputs, p);
    EXPECT_EQ(a.event_mismatches, 0);
    EXPECT_TRUE(a.missing.empty());
    EXPECT_EQ(a.max_relative, 0.0) << a.worst;
    EXPECT_EQ(a.values_compared + a.neuron_layers,
              static_cast<int64_t>(before.values.size()) - 2)  // token inputs
        << "every value keeps its name";
  }
}

}  // namespace
