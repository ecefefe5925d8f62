// bind(): every graph input must be given with its shape; unknown inputs are refused.
#include <gtest/gtest.h>

#include "ir/error.h"
#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Domain;
using ir::Op;

namespace {

TestGraph graph() {
  TestGraph g;
  const auto a = g.input("image_main", {3, 2, 2});
  const auto b = g.input("state", {4});
  g.output(g.node(Op::mean_axis, "pooled", {a}, {{3, 2}}, attrs({{"axis", int64_t{1}}})));
  g.output(g.node(Op::tanh, "s", {b}, {{4}}));
  return g;
}

std::string bind_error(const ir::Inputs& inputs) {
  const TestGraph g = graph();
  ir::Interpreter interpreter(g.graph, {});
  try {
    interpreter.bind(inputs);
  } catch (const ir::Error& e) {
    return e.what();
  }
  return "";
}

const ir::Tensor kImage = tensor({3, 2, 2}, random_values(12, 1));
const ir::Tensor kState = tensor({4}, {1, 2, 3, 4});

}  // namespace

TEST(Bind, AcceptsEveryInputWithItsShape) {
  EXPECT_EQ(bind_error({{"image_main", kImage}, {"state", kState}}), "");
}

TEST(Bind, AMissingInputIsAnErrorNamingItAndItsShape) {
  const std::string m = bind_error({{"image_main", kImage}});
  EXPECT_NE(m.find("'state' [4]"), std::string::npos) << m;
}

TEST(Bind, AWrongShapeIsAnErrorNamingTheInputAndTheExpectedAndGivenShapes) {
  const std::string m = bind_error({{"image_main", tensor({3, 4}, random_values(12, 2))},
                                    {"state", kState}});
  EXPECT_NE(m.find("'image_main'"), std::string::npos) << m;
  EXPECT_NE(m.find("[3, 4]"), std::string::npos) << m;
  EXPECT_NE(m.find("[3, 2, 2]"), std::string::npos) << m;
}

TEST(Bind, ExtraInputsAreAnErrorNamingThem) {
  const std::string m = bind_error({{"image_main", kImage}, {"state", kState},
                                    {"image_wrist", kImage}, {"pooled", kState}});
  EXPECT_NE(m.find("'image_wrist'"), std::string::npos) << m;
  EXPECT_NE(m.find("'pooled'"), std::string::npos) << m;
}

TEST(Bind, RoundsInputsToFloat32InAFloat32Run) {
  const TestGraph g = graph();
  ir::RunOptions options;
  options.precision = ir::Precision::f32;
  options.keep = {"state"};
  const ir::RunResult r = ir::run(g.graph, {{"image_main", kImage},
                                            {"state", tensor({4}, {0.1, 0.2, 0.3, 0.4})}},
                                  options);
  EXPECT_EQ(r.values.at("state").steps.at(0), as_f32({0.1, 0.2, 0.3, 0.4}));
}
