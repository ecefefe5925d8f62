#include "ir/verifier.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "ir/error.h"
#include "ir/graph.h"
#include "ir/shape_inference.h"
#include "tests/testing.h"

namespace {

using ir::Domain;
using ir::Op;
using ir::Shape;
using ir::Timing;
using ir::ValueId;

ir::AttrValue I(int64_t v) { return v; }

ir::Node make_node(Op op, const std::string& name, std::vector<ValueId> inputs) {
  ir::Node n;
  n.op = op;
  n.name = name;
  n.inputs = std::move(inputs);
  return n;
}

// image [3, 8, 8] -> conv (weight, bias) -> multispike -> conv (no bias) -> lif; output the
// spikes. Node indices: 0 input, 1 enc, 2 ms, 3 conv2, 4 lif.
class Verifier : public ::testing::Test {
 protected:
  void SetUp() override {
    g.model = "small";
    g.timesteps = 4;
    image = ir::add_input(g, "image", {3, 8, 8}, Domain::real, Timing::fixed);
    g.params["enc.weight"] = ir::make_tensor({4, 3, 3, 3}, 0.1);
    g.params["enc.bias"] = ir::make_tensor({4}, 0.0);
    g.params["conv2.weight"] = ir::make_tensor({4, 4, 1, 1}, 0.2);
    ir::Node enc = make_node(Op::conv2d, "enc", {image});
    enc.attrs.set("stride", I(2));
    enc.attrs.set("padding", I(1));
    enc.params = {{"weight", "enc.weight"}, {"bias", "enc.bias"}};
    enc_out = ir::add_op(g, enc, "enc_out");
    ir::Node ms = make_node(Op::multispike, "ms", {enc_out});
    ms.attrs.set("D", I(4));
    counts = ir::add_op(g, ms, "counts");
    ir::Node conv2 = make_node(Op::conv2d, "conv2", {counts});
    conv2.attrs.set("stride", I(1));
    conv2.attrs.set("padding", I(0));
    conv2.params = {{"weight", "conv2.weight"}};
    conv2_out = ir::add_op(g, conv2, "conv2_out");
    ir::Node lif = make_node(Op::lif, "neuron", {conv2_out});
    lif.attrs.set("tau", 2.0);
    lif.attrs.set("decay_input", true);
    lif.attrs.set("v_threshold", 1.0);
    spikes = ir::add_op(g, lif, "spikes");
    g.outputs = {spikes};
  }

  // The single problem verify_all reports (fails the test if there is not exactly one).
  std::string only_problem() {
    const std::vector<std::string> problems = ir::verify_all(g);
    EXPECT_EQ(problems.size(), 1u) << ::testing::PrintToString(problems);
    return problems.empty() ? std::string() : problems.front();
  }

  ir::Graph g;
  ValueId image = -1, enc_out = -1, counts = -1, conv2_out = -1, spikes = -1;
};

TEST_F(Verifier, ValidGraphPasses) {
  EXPECT_TRUE(ir::verify_all(g).empty()) << ::testing::PrintToString(ir::verify_all(g));
  EXPECT_NO_THROW(ir::verify(g));
}

TEST_F(Verifier, InputOfMissingValueNamesNodeAndId) {
  g.nodes[3].inputs[0] = 42;
  std::string msg = only_problem();
  EXPECT_CONTAINS(msg, "node 3 'conv2' (conv2d)");
  EXPECT_CONTAINS(msg, "refers to value %42, which does not exist");
}

TEST_F(Verifier, InputProducedByALaterNodeBreaksTopologicalOrder) {
  g.nodes[2].inputs[0] = conv2_out;  // the multispike now reads what node 3 computes: a cycle
  const std::vector<std::string> problems = ir::verify_all(g);
  ASSERT_FALSE(problems.empty());
  EXPECT_CONTAINS(problems.front(), "node 2 'ms' (multispike)");
  EXPECT_CONTAINS(problems.front(), "produced by node 3, which does not come before it");
  EXPECT_CONTAINS(problems.front(), "topological order");
}

TEST_F(Verifier, ValueProducedByTwoNodesIsRefused) {
  g.nodes[3].outputs = {counts};
  g.value(conv2_out).producer_node = -1;
  const std::vector<std::string> problems = ir::verify_all(g);
  ASSERT_FALSE(problems.empty());
  bool twice = false, none = false;
  for (const std::string& p : problems) {
    twice = twice || (p.find("'counts' is produced by node 2 'ms' (multispike) and node 3 "
                             "'conv2' (conv2d)") != std::string::npos);
    none = none || p.find("'conv2_out' is produced by no node") != std::string::npos;
  }
  EXPECT_TRUE(twice) << ::testing::PrintToString(problems);
  EXPECT_TRUE(none) << ::testing::PrintToString(problems);
}

TEST_F(Verifier, ValueWithoutProducerIsRefused) {
  ir::Value orphan;
  orphan.name = "orphan";
  orphan.shape = {2};
  g.add_value(orphan);
  EXPECT_CONTAINS(only_problem(), "value %5 'orphan' is produced by no node");
}

TEST_F(Verifier, WrongProducerNodeRecordIsRefused) {
  g.value(counts).producer_node = 4;
  EXPECT_CONTAINS(only_problem(), "'counts' records producer_node 4 but node 2 produces it");
}

TEST_F(Verifier, StoredShapeDifferentFromInferredIsNamed) {
  g.value(enc_out).shape = {4, 8, 8};
  const std::vector<std::string> problems = ir::verify_all(g);
  ASSERT_FALSE(problems.empty());
  EXPECT_CONTAINS(problems.front(), "node 1 'enc' (conv2d)");
  EXPECT_CONTAINS(problems.front(),
                  "is stored as real fixed [4, 8, 8] but conv2d makes real fixed [4, 4, 4]");
}

TEST_F(Verifier, StoredDomainTimingAndUnitDifferentFromInferredAreNamed) {
  g.value(spikes).domain = Domain::real;
  g.value(conv2_out).timing = Timing::timed;
  g.value(counts).unit = 0.5;
  const std::vector<std::string> problems = ir::verify_all(g);
  ASSERT_EQ(problems.size(), 3u) << ::testing::PrintToString(problems);
  EXPECT_CONTAINS(problems[0], "node 2 'ms' (multispike)");
  EXPECT_CONTAINS(problems[0], "stored as count(unit=0.5) fixed [4, 4, 4] but multispike makes "
                               "count(unit=0.25) fixed [4, 4, 4]");
  EXPECT_CONTAINS(problems[1], "node 3 'conv2' (conv2d)");
  EXPECT_CONTAINS(problems[1], "stored as real timed [4, 4, 4] but conv2d makes real fixed");
  EXPECT_CONTAINS(problems[2], "node 4 'neuron' (lif)");
  EXPECT_CONTAINS(problems[2], "stored as real timed [4, 4, 4] but lif makes spike timed");
}

TEST_F(Verifier, MissingRequiredParameterRoleIsNamed) {
  g.nodes[3].params.clear();
  std::string msg = only_problem();
  EXPECT_CONTAINS(msg, "node 3 'conv2' (conv2d)");
  EXPECT_CONTAINS(msg, "needs parameter role 'weight'");
}

TEST_F(Verifier, ParameterOfWrongShapeIsNamed) {
  g.params["enc.bias"] = ir::make_tensor({5});
  std::string msg = only_problem();
  EXPECT_CONTAINS(msg, "node 1 'enc' (conv2d)");
  EXPECT_CONTAINS(msg, "bias 'enc.bias' [5] must be [4]");
}

TEST_F(Verifier, ConvWeightThatIsNot4DIsNamed) {
  g.params["conv2.weight"] = ir::make_tensor({4, 4});
  EXPECT_CONTAINS(only_problem(), "weight 'conv2.weight' [4, 4] must be 4-D");
}

TEST_F(Verifier, ParameterMissingFromTheGraphIsNamed) {
  g.params.erase("enc.weight");
  EXPECT_CONTAINS(only_problem(), "parameter 'enc.weight' (role 'weight') is not in the graph");
}

TEST_F(Verifier, NonFiniteParameterIsNamed) {
  g.params["conv2.weight"].data[5] = std::numeric_limits<double>::quiet_NaN();
  std::string msg = only_problem();
  EXPECT_CONTAINS(msg, "parameter 'conv2.weight' (used by node 3 'conv2' (conv2d))");
  EXPECT_CONTAINS(msg, "element 5 is nan");
}

TEST_F(Verifier, TheFirstNonFiniteElementOfALargeParameterIsNamed) {
  // Past the first blocks the check reads at a time, an infinity before a NaN.
  g.params["table"] = ir::make_tensor({3, 4000}, 0.5);
  g.params["table"].data[9000] = -std::numeric_limits<double>::infinity();
  g.params["table"].data[9001] = std::numeric_limits<double>::quiet_NaN();
  ir::Node table = make_node(Op::constant, "table", {});
  table.params = {{"value", "table"}};
  ir::add_op(g, table, "table_out");
  std::string msg = only_problem();
  EXPECT_CONTAINS(msg, "parameter 'table'");
  EXPECT_CONTAINS(msg, "element 9000 is -inf");
}

TEST_F(Verifier, LargestFiniteParametersPass) {
  g.params["table"] = ir::make_tensor({5000}, std::numeric_limits<double>::max());
  g.params["table"].data[4999] = -std::numeric_limits<double>::max();
  g.params["table"].data[17] = std::numeric_limits<double>::denorm_min();
  ir::Node table = make_node(Op::constant, "table", {});
  table.params = {{"value", "table"}};
  ir::add_op(g, table, "table_out");
  EXPECT_TRUE(ir::verify_all(g).empty());
}

TEST_F(Verifier, ParameterWhoseDataDoesNotMatchItsShapeIsNamed) {
  g.params["enc.bias"].data.pop_back();
  EXPECT_CONTAINS(only_problem(), "parameter 'enc.bias' (used by node 1 'enc' (conv2d)): shape [4] "
                                  "does not match its 3 elements");
}

struct BadAttr {
  int node;
  const char* key;
  ir::AttrValue value;
  const char* expected;
};

class VerifierAttr : public Verifier, public ::testing::WithParamInterface<BadAttr> {};

TEST_P(VerifierAttr, OutOfRangeAttributeIsNamed) {
  const BadAttr& bad = GetParam();
  g.nodes[static_cast<size_t>(bad.node)].attrs.set(bad.key, bad.value);
  std::string msg = only_problem();
  EXPECT_CONTAINS(msg, "node " + std::to_string(bad.node) + " '");
  EXPECT_CONTAINS(msg, bad.expected);
}

INSTANTIATE_TEST_SUITE_P(
    Ranges, VerifierAttr,
    ::testing::Values(BadAttr{4, "tau", 0.0, "'tau' must be > 0"},
                      BadAttr{4, "tau", -2.0, "'tau' must be > 0"},
                      BadAttr{4, "v_threshold", 0.0, "'v_threshold' must be > 0"},
                      BadAttr{4, "v_reset", std::nan(""), "'v_reset' must be finite"},
                      BadAttr{2, "D", int64_t{0}, "'D' must be >= 1"},
                      BadAttr{1, "stride", int64_t{0}, "'stride' must be >= 1"},
                      BadAttr{1, "padding", int64_t{-1}, "'padding' must be >= 0"},
                      BadAttr{1, "groups", int64_t{0}, "'groups' must be >= 1"},
                      BadAttr{4, "decay_input", 1.0, "'decay_input' is not of type bool"}));

TEST_F(Verifier, MissingRequiredAttributeIsNamed) {
  ir::Attrs a;
  a.set("tau", 2.0);
  a.set("decay_input", true);
  g.nodes[4].attrs = a;
  std::string msg = only_problem();
  EXPECT_CONTAINS(msg, "node 4 'neuron' (lif)");
  EXPECT_CONTAINS(msg, "needs attribute 'v_threshold' (float)");
}

TEST_F(Verifier, BatchnormEpsAndWtaKAndNegativeVarianceAreChecked) {
  const ValueId r = ir::add_input(g, "r", {1, 6, 5}, Domain::count, Timing::timed);
  ir::Node wta = make_node(Op::wta_topk, "wta", {r});
  wta.attrs.set("k", I(2));
  const ValueId winners = ir::add_op(g, wta, "winners");
  const ValueId tokens = ir::add_input(g, "tokens_real", {6, 3}, Domain::real, Timing::fixed);
  for (const char* role : {"weight", "bias", "running_mean", "running_var"})
    g.params[std::string("bn.") + role] = ir::make_tensor({3}, 1.0);
  ir::Node bn = make_node(Op::batchnorm, "bn", {tokens});
  bn.attrs.set("axis", I(-1));
  bn.attrs.set("eps", 1e-5);
  for (const char* role : {"weight", "bias", "running_mean", "running_var"})
    bn.params[role] = std::string("bn.") + role;
  ir::add_op(g, bn, "bn_out");
  g.outputs.push_back(winners);
  ASSERT_TRUE(ir::verify_all(g).empty()) << ::testing::PrintToString(ir::verify_all(g));

  g.nodes[6].attrs.set("k", I(0));
  EXPECT_CONTAINS(only_problem(), "node 6 'wta' (wta_topk): attribute 'k' must be >= 1");
  g.nodes[6].attrs.set("k", I(2));
  g.nodes[8].attrs.set("eps", -1e-5);
  EXPECT_CONTAINS(only_problem(), "node 8 'bn' (batchnorm): attribute 'eps' must be > 0");
  g.nodes[8].attrs.set("eps", 1e-5);
  g.params["bn.running_var"].data[1] = -0.5;
  EXPECT_CONTAINS(only_problem(), "node 8 'bn' (batchnorm): parameter 'bn.running_var' "
                                  "(running_var) holds -0.5");
}

TEST_F(Verifier, InputNodeWithInputsIsRefused) {
  g.nodes[0].inputs = {spikes};
  const std::vector<std::string> problems = ir::verify_all(g);
  ASSERT_FALSE(problems.empty());
  EXPECT_CONTAINS(problems.front(), "node 0 'image' (input): an input node takes no inputs");
}

TEST_F(Verifier, InputNodeMissingFromGraphInputsIsRefused) {
  g.inputs.clear();
  EXPECT_CONTAINS(only_problem(), "node 0 'image' (input): its value is missing from the graph's inputs");
}

TEST_F(Verifier, GraphWithoutOutputsOrWithAMissingOutputIsRefused) {
  g.outputs.clear();
  EXPECT_CONTAINS(only_problem(), "the graph has no outputs");
  g.outputs = {99};
  EXPECT_CONTAINS(only_problem(), "graph output %99 does not exist");
}

TEST_F(Verifier, NonPositiveTimestepsAreRefused) {
  g.timesteps = 0;
  EXPECT_CONTAINS(only_problem(), "timesteps = 0");
}

TEST_F(Verifier, DuplicateValueNamesAreRefused) {
  g.value(counts).name = "enc_out";
  EXPECT_CONTAINS(only_problem(), "value %2 'enc_out': the name is also used by value %1");
}

TEST_F(Verifier, NodeWithTwoOutputsIsRefused) {
  ir::Value extra;
  extra.name = "extra";
  extra.shape = {4, 4, 4};
  const ValueId id = g.add_value(extra);
  g.nodes[3].outputs.push_back(id);
  g.value(id).producer_node = 3;
  EXPECT_CONTAINS(only_problem(), "node 3 'conv2' (conv2d): has 2 outputs");
}

TEST_F(Verifier, EmbeddingOfRealIdsIsRefused) {
  g.params["table"] = ir::make_tensor({10, 4});
  ir::Node emb = make_node(Op::embedding, "emb", {image});
  emb.params = {{"weight", "table"}};
  // Appended by hand: add_op would refuse it already.
  ir::Value out;
  out.name = "emb_out";
  out.shape = {3, 4};
  emb.outputs = {g.add_value(out)};
  g.add_node(emb);
  std::string msg = only_problem();
  EXPECT_CONTAINS(msg, "node 5 'emb' (embedding)");
  EXPECT_CONTAINS(msg, "must be token ids");
}

// A count-domain key mask, and a constant mask holding a value other than 0 and 1.
TEST_F(Verifier, KeyMaskMustBeSpikeOrRealZeroOne) {
  const ValueId r = ir::add_input(g, "r", {2, 3, 5}, Domain::count, Timing::timed);
  g.params["mask"] = ir::make_tensor({5}, 1.0);
  ir::Node c = make_node(Op::constant, "mask", {});
  c.params = {{"value", "mask"}};
  const ValueId mask = ir::add_op(g, c, "mask");
  const ValueId masked = ir::add_op(g, make_node(Op::key_mask, "km", {r, mask}), "masked");
  g.outputs.push_back(masked);
  ASSERT_TRUE(ir::verify_all(g).empty()) << ::testing::PrintToString(ir::verify_all(g));

  g.params["mask"].data[3] = 0.5;
  EXPECT_CONTAINS(only_problem(), "node 7 'km' (key_mask): the key mask 'mask' is a constant "
                                  "holding 0.5");
  g.params["mask"].data[3] = 1.0;
  g.nodes[6].attrs.set("domain", std::string("count"));
  g.value(mask).domain = Domain::count;
  EXPECT_CONTAINS(only_problem(), "node 7 'km' (key_mask): input 1 'mask' count [5] is the key "
                                  "mask: it must be a 0/1 vector in the spike or real domain");
}

TEST_F(Verifier, ConstantContentsMustFitTheirDomain) {
  g.params["qa"] = ir::make_tensor({2, 3}, 1.0);
  ir::Node c = make_node(Op::constant, "qa", {});
  c.params = {{"value", "qa"}};
  c.attrs.set("domain", std::string("spike"));
  const ValueId qa = ir::add_op(g, c, "qa");
  g.outputs.push_back(qa);
  ASSERT_TRUE(ir::verify_all(g).empty());
  g.params["qa"].data[4] = 2.0;
  EXPECT_CONTAINS(only_problem(), "node 5 'qa' (constant): parameter 'qa' element 4 = 2 is not 0 "
                                  "or 1 as its spike domain requires");
  g.nodes[5].attrs.set("domain", std::string("count"));
  g.nodes[5].attrs.set("unit", 0.5);
  g.value(qa).domain = Domain::count;
  g.value(qa).unit = 0.5;
  EXPECT_TRUE(ir::verify_all(g).empty());
  g.params["qa"].data[4] = 0.75;
  EXPECT_CONTAINS(only_problem(), "element 4 = 0.75 is not n * unit");
}

TEST_F(Verifier, VerifyAllCollectsEveryProblemAndVerifyThrowsTheFirst) {
  g.nodes[4].attrs.set("tau", -1.0);
  g.nodes[2].attrs.set("D", I(0));
  g.outputs = {77};
  const std::vector<std::string> problems = ir::verify_all(g);
  ASSERT_EQ(problems.size(), 3u) << ::testing::PrintToString(problems);
  EXPECT_CONTAINS(problems[0], "node 2 'ms'");
  EXPECT_CONTAINS(problems[1], "node 4 'neuron'");
  EXPECT_CONTAINS(problems[2], "graph output %77");
  try {
    ir::verify(g);
    ADD_FAILURE() << "verify accepted an invalid graph";
  } catch (const ir::Error& e) {
    EXPECT_CONTAINS(e.what(), "invalid graph 'small': " + problems[0]);
    EXPECT_CONTAINS(e.what(), "(and 2 more problems");
  }
}

TEST_F(Verifier, SynapticKindFollowsTheDrivingInputDomain) {
  EXPECT_EQ(ir::synaptic_kind(g, g.nodes[1]), "MAC");  // real pixels
  EXPECT_EQ(ir::synaptic_kind(g, g.nodes[3]), "AC");   // multispike counts
  EXPECT_EQ(ir::synaptic_kind(g, g.nodes[2]), "");     // a neuron
  EXPECT_EQ(ir::synaptic_kind(g, g.nodes[4]), "");
}

TEST(SynapticKind, AttentionProductsAreDrivenByQueriesOrByMaskAndValues) {
  ir::Graph g;
  const ValueId q_spike = ir::add_input(g, "q", {4, 8}, Domain::spike, Timing::timed);
  const ValueId q_real = ir::add_input(g, "qr", {4, 8}, Domain::real, Timing::timed);
  const ValueId mask = ir::add_input(g, "mask", {2, 4, 4}, Domain::spike, Timing::timed);
  const ValueId counts = ir::add_input(g, "counts", {2, 4, 4}, Domain::count, Timing::timed);
  const ValueId v_spike = ir::add_input(g, "v", {4, 8}, Domain::spike, Timing::timed);
  const ValueId v_real = ir::add_input(g, "vr", {4, 8}, Domain::real, Timing::timed);
  auto kind = [&](Op op, ValueId a, ValueId b) {
    ir::Node n = make_node(op, "n", {a, b});
    return ir::synaptic_kind(g, n);
  };
  EXPECT_EQ(kind(Op::qk_matmul, q_spike, q_real), "AC");
  EXPECT_EQ(kind(Op::qk_matmul, q_real, q_spike), "MAC");
  EXPECT_EQ(kind(Op::sv_matmul, mask, v_real), "AC");     // events(s) · c
  EXPECT_EQ(kind(Op::sv_matmul, counts, v_spike), "AC");  // events(v) · Nq
  EXPECT_EQ(kind(Op::sv_matmul, counts, v_real), "MAC");
  EXPECT_EQ(kind(Op::key_mask, counts, mask), "");
}

}  // namespace
