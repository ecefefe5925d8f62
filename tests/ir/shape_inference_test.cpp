#include "ir/shape_inference.h"

#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "ir/error.h"
#include "ir/graph.h"
#include "tests/testing.h"

namespace {

using testing_helpers::message_of;

using ir::Domain;
using ir::Op;
using ir::Shape;
using ir::Timing;
using ir::ValueId;

using Params = std::map<std::string, std::string>;

ir::Attrs attrs(std::initializer_list<std::pair<const char*, ir::AttrValue>> items) {
  ir::Attrs a;
  for (const auto& [k, v] : items) a.set(k, v);
  return a;
}

ir::AttrValue I(int64_t v) { return v; }

class ShapeInference : public ::testing::Test {
 protected:
  ValueId in(const std::string& name, Shape shape, Domain domain = Domain::real,
             Timing timing = Timing::fixed, double unit = 1.0) {
    return ir::add_input(g, name, std::move(shape), domain, timing, unit);
  }
  std::string param(const std::string& key, Shape shape) {
    g.params[key] = ir::make_tensor(std::move(shape), 0.5);
    return key;
  }
  static ir::Node node(Op op, const std::string& name, std::vector<ValueId> inputs,
                       ir::Attrs a = {}, Params p = {}) {
    ir::Node n;
    n.op = op;
    n.name = name;
    n.inputs = std::move(inputs);
    n.attrs = std::move(a);
    n.params = std::move(p);
    return n;
  }
  ir::InferredValue infer(const ir::Node& n) { return ir::infer_output(g, n); }
  std::string error(const ir::Node& n) {
    return message_of([&] { ir::infer_output(g, n); });
  }
  ir::Attrs lif_attrs() {
    return attrs({{"tau", 2.0}, {"decay_input", true}, {"v_threshold", 1.0}});
  }

  ir::Graph g;
};

TEST_F(ShapeInference, Conv2dOutputFollowsStridePaddingAndKernel) {
  ValueId x = in("image", {3, 32, 32});
  auto out = infer(node(Op::conv2d, "c", {x}, attrs({{"stride", I(2)}, {"padding", I(3)}}),
                        {{"weight", param("w", {32, 3, 7, 7})}, {"bias", param("b", {32})}}));
  EXPECT_EQ(out.shape, (Shape{32, 16, 16}));
  EXPECT_EQ(out.domain, Domain::real);
  EXPECT_EQ(out.timing, Timing::fixed);
}

TEST_F(ShapeInference, Conv2dDepthwiseGroupsTakeOneChannelPerGroup) {
  ValueId x = in("x", {64, 56, 56}, Domain::count, Timing::timed, 0.25);
  auto out = infer(node(Op::conv2d, "dw", {x},
                        attrs({{"stride", I(1)}, {"padding", I(3)}, {"groups", I(64)}}),
                        {{"weight", param("w", {64, 1, 7, 7})}}));
  EXPECT_EQ(out.shape, (Shape{64, 56, 56}));
  EXPECT_EQ(out.timing, Timing::timed);
}

TEST_F(ShapeInference, Conv2dWeightChannelsMismatchNamesNodeAndChannels) {
  ValueId x = in("x", {32, 8, 8});
  std::string msg = error(node(Op::conv2d, "sve.enc", {x}, attrs({{"stride", I(1)}, {"padding", I(1)}}),
                               {{"weight", param("w", {16, 16, 3, 3})}}));
  EXPECT_CONTAINS(msg, "node 1 'sve.enc' (conv2d)");
  EXPECT_CONTAINS(msg, "expects 16 input channels per group");
  EXPECT_CONTAINS(msg, "gives 32");
}

TEST_F(ShapeInference, Conv2dRejectsGroupsNotDividingChannelsBiasAndPadValueOfWrongLength) {
  ValueId x = in("x", {6, 8, 8});
  EXPECT_CONTAINS(error(node(Op::conv2d, "c", {x},
                             attrs({{"stride", I(1)}, {"padding", I(1)}, {"groups", I(4)}}),
                             {{"weight", param("w", {8, 1, 3, 3})}})),
                  "not divisible by groups = 4");
  EXPECT_CONTAINS(error(node(Op::conv2d, "c", {x}, attrs({{"stride", I(1)}, {"padding", I(1)}}),
                             {{"weight", param("w2", {4, 6, 3, 3})}, {"bias", param("b", {5})}})),
                  "must be [4]");
  EXPECT_CONTAINS(
      error(node(Op::conv2d, "c", {x},
                 attrs({{"stride", I(1)}, {"padding", I(1)}, {"pad_value", std::vector<double>{0.5}}}),
                 {{"weight", "w2"}})),
      "one per input channel (6)");
  EXPECT_CONTAINS(error(node(Op::conv2d, "c", {x}, attrs({{"stride", I(0)}, {"padding", I(1)}}),
                             {{"weight", "w2"}})),
                  "'stride' must be >= 1");
  EXPECT_CONTAINS(error(node(Op::conv2d, "c", {x}, attrs({{"stride", I(1)}, {"padding", I(1)}}),
                             {{"weight", param("w3", {4, 6, 3})}})),
                  "must be 4-D");
}

TEST_F(ShapeInference, LinearMapsLastAxisAndChecksInFeatures) {
  ValueId x = in("x", {196, 360});
  auto out = infer(node(Op::linear, "proj", {x}, {}, {{"weight", param("w", {256, 360})}}));
  EXPECT_EQ(out.shape, (Shape{196, 256}));
  std::string msg =
      error(node(Op::linear, "proj2", {x}, {}, {{"weight", param("w2", {256, 300})}}));
  EXPECT_CONTAINS(msg, "'proj2' (linear)");
  EXPECT_CONTAINS(msg, "takes 300 input features");
  EXPECT_CONTAINS(msg, "has 360 on its last axis");
}

TEST_F(ShapeInference, BatchnormChecksChannelCountOnItsAxis) {
  ValueId image = in("image", {32, 4, 4});
  ValueId tokens = in("tokens_real", {10, 32});
  auto bn = [&](ValueId x, int64_t axis, int64_t c, double eps) {
    Params p;
    for (const char* role : {"weight", "bias", "running_mean", "running_var"})
      p[role] = param(std::string("bn") + std::to_string(c) + "." + role, {c});
    return node(Op::batchnorm, "bn", {x}, attrs({{"axis", I(axis)}, {"eps", eps}}), p);
  };
  EXPECT_EQ(infer(bn(image, 0, 32, 1e-5)).shape, (Shape{32, 4, 4}));
  EXPECT_EQ(infer(bn(tokens, -1, 32, 1e-5)).shape, (Shape{10, 32}));
  EXPECT_CONTAINS(error(bn(tokens, 0, 32, 1e-5)), "the input has 10 channels on axis 0");
  EXPECT_CONTAINS(error(bn(image, 0, 32, 0.0)), "'eps' must be > 0");
  EXPECT_CONTAINS(error(bn(image, 3, 32, 1e-5)), "'axis' = 3 is outside [-3, 3)");
  ir::Node missing = bn(image, 0, 32, 1e-5);
  missing.params.erase("running_var");
  EXPECT_CONTAINS(error(missing), "needs parameter role 'running_var'");
}

TEST_F(ShapeInference, NormalizeNeedsOnePositiveStdPerChannel) {
  ValueId x = in("image", {3, 8, 8});
  auto norm = [&](std::vector<double> mean, std::vector<double> std) {
    return node(Op::normalize, "norm", {x},
                attrs({{"axis", I(0)}, {"mean", std::move(mean)}, {"std", std::move(std)}}));
  };
  EXPECT_EQ(infer(norm({0.4, 0.4, 0.4}, {0.2, 0.2, 0.2})).shape, (Shape{3, 8, 8}));
  EXPECT_CONTAINS(error(norm({0.4, 0.4}, {0.2, 0.2, 0.2})), "one per channel (3 on axis 0");
  EXPECT_CONTAINS(error(norm({0.4, 0.4, 0.4}, {0.2, 0.0, 0.2})), "> 0");
}

TEST_F(ShapeInference, LayernormAndRmsnormWeightsMatchLastAxis) {
  ValueId x = in("x", {12, 64});
  EXPECT_EQ(infer(node(Op::layernorm, "ln", {x}, attrs({{"eps", 1e-12}}),
                       {{"weight", param("lw", {64})}, {"bias", param("lb", {64})}}))
                .shape,
            (Shape{12, 64}));
  EXPECT_CONTAINS(error(node(Op::rmsnorm, "rms", {x}, attrs({{"eps", 1e-12}}),
                             {{"weight", param("rw", {32})}})),
                  "must be [64]");
  EXPECT_CONTAINS(error(node(Op::layernorm, "ln", {x}, attrs({{"eps", 1e-12}}),
                             {{"weight", "lw"}})),
                  "needs parameter role 'bias'");
}

TEST_F(ShapeInference, EmbeddingNeedsTokenIds) {
  ValueId ids = in("tokens", {12}, Domain::token);
  ValueId reals = in("reals", {12});
  auto out = infer(node(Op::embedding, "emb", {ids}, {}, {{"weight", param("table", {100, 64})}}));
  EXPECT_EQ(out.shape, (Shape{12, 64}));
  EXPECT_EQ(out.domain, Domain::real);
  EXPECT_CONTAINS(error(node(Op::embedding, "emb", {reals}, {}, {{"weight", "table"}})),
                  "must be token ids");
}

TEST_F(ShapeInference, TokenIdsAreRefusedByNumericOps) {
  ValueId ids = in("tokens", {12}, Domain::token);
  EXPECT_CONTAINS(error(node(Op::tanh, "t", {ids})), "holds token ids");
}

TEST_F(ShapeInference, OrthogonalAcceptsSquareOrBlockDiagonalMatrix) {
  ValueId x = in("x", {12, 64}, Domain::spike, Timing::timed);
  auto ortho = [&](const std::string& key) {
    return node(Op::orthogonal, "h", {x}, attrs({{"transpose", false}, {"msign", true}}),
                {{"matrix", key}});
  };
  EXPECT_EQ(infer(ortho(param("square", {64, 64}))).shape, (Shape{12, 64}));
  EXPECT_EQ(infer(ortho(param("blocks", {4, 16, 16}))).domain, Domain::real);
  EXPECT_CONTAINS(error(ortho(param("bad", {3, 16, 16}))), "block-diagonal [B, 64/B, 64/B]");
  EXPECT_CONTAINS(error(node(Op::orthogonal, "h", {x}, attrs({{"msign", true}}),
                             {{"matrix", "square"}})),
                  "needs attribute 'transpose'");
}

TEST_F(ShapeInference, LifMakesTimedSpikesFromAFixedInput) {
  ValueId x = in("x", {196, 256});
  auto out = infer(node(Op::lif, "q_lif", {x}, lif_attrs()));
  EXPECT_EQ(out.shape, (Shape{196, 256}));
  EXPECT_EQ(out.domain, Domain::spike);
  EXPECT_EQ(out.timing, Timing::timed);
  EXPECT_EQ(out.unit, 1.0);
}

TEST_F(ShapeInference, LifRefusesNonPositiveTauAndThresholdAndMissingAttributes) {
  ValueId x = in("x", {4});
  ir::Attrs a = lif_attrs();
  a.set("tau", 0.0);
  EXPECT_CONTAINS(error(node(Op::lif, "n", {x}, a)), "'tau' must be > 0");
  a = lif_attrs();
  a.set("v_threshold", -1.0);
  EXPECT_CONTAINS(error(node(Op::lif, "n", {x}, a)), "'v_threshold' must be > 0");
  EXPECT_CONTAINS(error(node(Op::lif, "n", {x}, attrs({{"tau", 2.0}, {"v_threshold", 1.0}}))),
                  "needs attribute 'decay_input'");
}

TEST_F(ShapeInference, MultispikeIsACountWithUnitOneOverNorm) {
  ValueId x = in("x", {32, 8, 8}, Domain::real, Timing::timed);
  auto out = infer(node(Op::multispike, "ms", {x}, attrs({{"D", I(4)}})));
  EXPECT_EQ(out.domain, Domain::count);
  EXPECT_EQ(out.unit, 0.25);
  EXPECT_EQ(out.timing, Timing::timed);
  EXPECT_EQ(infer(node(Op::multispike, "ms", {x}, attrs({{"D", I(4)}, {"norm", 1.0}}))).unit, 1.0);
  EXPECT_CONTAINS(error(node(Op::multispike, "ms", {x}, attrs({{"D", I(0)}}))),
                  "'D' must be >= 1");
}

TEST_F(ShapeInference, AddNeedsEqualShapesAndIsTimedWhenEitherInputIs) {
  ValueId a = in("a", {4, 8});
  ValueId b = in("b", {4, 8}, Domain::spike, Timing::timed);
  ValueId c = in("c", {8, 4});
  auto out = infer(node(Op::add, "sum", {a, b}));
  EXPECT_EQ(out.timing, Timing::timed);
  EXPECT_EQ(out.domain, Domain::real);
  EXPECT_CONTAINS(error(node(Op::add, "sum", {a, c})), "differ in shape");
  EXPECT_CONTAINS(error(node(Op::add, "sum", {a})), "takes 2 input(s), got 1");
}

TEST_F(ShapeInference, ScaleByPositiveScalarKeepsEventsAsCounts) {
  ValueId s = in("s", {4, 8}, Domain::spike);
  ValueId c = in("c", {4, 8}, Domain::count, Timing::fixed, 0.25);
  auto spike_scaled = infer(node(Op::scale, "x", {s}, attrs({{"factor", 0.5}})));
  EXPECT_EQ(spike_scaled.domain, Domain::count);
  EXPECT_EQ(spike_scaled.unit, 0.5);
  EXPECT_EQ(infer(node(Op::scale, "x", {c}, attrs({{"factor", 2.0}}))).unit, 0.5);
  EXPECT_EQ(infer(node(Op::scale, "x", {c}, attrs({{"factor", -2.0}}))).domain, Domain::real);
  auto per_channel = infer(node(Op::scale, "x", {s}, {}, {{"scale", param("gamma", {8})}}));
  EXPECT_EQ(per_channel.domain, Domain::real);
  EXPECT_CONTAINS(error(node(Op::scale, "x", {s}, {}, {{"scale", param("g4", {4})}})),
                  "must be [8]");
}

TEST_F(ShapeInference, ConcatSumsTheAxisAndKeepsASharedDomain) {
  ValueId a = in("a", {392, 32}, Domain::spike, Timing::timed);
  ValueId b = in("b", {12, 32}, Domain::spike);
  ValueId r = in("r", {12, 32});
  ValueId wide = in("wide", {12, 16}, Domain::spike);
  auto out = infer(node(Op::concat, "cat", {a, b}, attrs({{"axis", I(0)}})));
  EXPECT_EQ(out.shape, (Shape{404, 32}));
  EXPECT_EQ(out.domain, Domain::spike);
  EXPECT_EQ(out.timing, Timing::timed);
  EXPECT_EQ(infer(node(Op::concat, "cat", {a, r}, attrs({{"axis", I(0)}}))).domain, Domain::real);
  EXPECT_CONTAINS(error(node(Op::concat, "cat", {a, wide}, attrs({{"axis", I(0)}}))),
                  "does not match");
  EXPECT_EQ(infer(node(Op::concat, "cat", {b, wide}, attrs({{"axis", I(-1)}}))).shape,
            (Shape{12, 48}));
}

TEST_F(ShapeInference, SliceKeepsDomainAndRefusesRangesPastTheEnd) {
  ValueId x = in("x", {404, 32}, Domain::count, Timing::timed, 0.25);
  auto out = infer(node(Op::slice, "s", {x}, attrs({{"axis", I(0)}, {"start", I(392)}, {"length", I(12)}})));
  EXPECT_EQ(out.shape, (Shape{12, 32}));
  EXPECT_EQ(out.domain, Domain::count);
  EXPECT_EQ(out.unit, 0.25);
  EXPECT_CONTAINS(error(node(Op::slice, "s", {x},
                             attrs({{"axis", I(0)}, {"start", I(400)}, {"length", I(12)}}))),
                  "slice [400, 412) is outside axis 0");
}

TEST_F(ShapeInference, ReshapeKeepsElementCount) {
  ValueId x = in("x", {32, 14, 14}, Domain::spike);
  auto out = infer(node(Op::reshape, "r", {x}, attrs({{"shape", std::vector<int64_t>{32, 196}}})));
  EXPECT_EQ(out.shape, (Shape{32, 196}));
  EXPECT_EQ(out.domain, Domain::spike);
  EXPECT_CONTAINS(error(node(Op::reshape, "r", {x}, attrs({{"shape", std::vector<int64_t>{32, 195}}}))),
                  "has 6240 elements");
}

TEST_F(ShapeInference, ReshapeRefusesAShapeWhoseElementCountWouldOverflow) {
  ValueId x = in("x", {32, 14, 14}, Domain::spike);
  const int64_t huge = (int64_t{1} << 62) + 1;
  EXPECT_CONTAINS(error(node(Op::reshape, "r", {x}, attrs({{"shape", std::vector<int64_t>{2, huge}}}))),
                  "has more elements than");
}

TEST_F(ShapeInference, Conv2dRefusesAPaddingWhosePaddedSizeWouldOverflow) {
  ValueId x = in("image", {3, 8, 8});
  const int64_t huge = (int64_t{1} << 62) + 1;
  EXPECT_CONTAINS(error(node(Op::conv2d, "c", {x}, attrs({{"stride", I(1)}, {"padding", I(huge)}}),
                             {{"weight", param("w", {4, 3, 3, 3})}, {"bias", param("b", {4})}})),
                  "beyond 2^63 elements a side");
}

TEST_F(ShapeInference, SliceRefusesARangeWhoseEndWouldOverflow) {
  ValueId x = in("x", {404, 32});
  EXPECT_CONTAINS(error(node(Op::slice, "s", {x},
                             attrs({{"axis", I(0)}, {"start", I(INT64_MAX - 1)}, {"length", I(12)}}))),
                  "beyond 2^63) is outside axis 0");
}

TEST_F(ShapeInference, TransposePermutesAxesAndRefusesNonPermutations) {
  ValueId x = in("x", {32, 196});
  EXPECT_EQ(infer(node(Op::transpose, "t", {x}, attrs({{"perm", std::vector<int64_t>{1, 0}}}))).shape,
            (Shape{196, 32}));
  EXPECT_CONTAINS(error(node(Op::transpose, "t", {x}, attrs({{"perm", std::vector<int64_t>{1, 1}}}))),
                  "is not a permutation");
  EXPECT_CONTAINS(error(node(Op::transpose, "t", {x}, attrs({{"perm", std::vector<int64_t>{0}}}))),
                  "is not a permutation");
}

TEST_F(ShapeInference, QkMatmulOfEventsIsACountPerHead) {
  ValueId q = in("q", {196, 256}, Domain::count, Timing::timed, 0.25);
  ValueId k = in("k", {196, 256}, Domain::spike, Timing::timed);
  ValueId kr = in("kr", {21, 256});
  auto out = infer(node(Op::qk_matmul, "qk", {q, k}, attrs({{"heads", I(8)}})));
  EXPECT_EQ(out.shape, (Shape{8, 196, 196}));
  EXPECT_EQ(out.domain, Domain::count);
  EXPECT_EQ(out.unit, 0.25);
  auto real = infer(node(Op::qk_matmul, "qk", {q, kr}, attrs({{"heads", I(1)}})));
  EXPECT_EQ(real.shape, (Shape{1, 196, 21}));
  EXPECT_EQ(real.domain, Domain::real);
  EXPECT_CONTAINS(error(node(Op::qk_matmul, "qk", {q, k}, attrs({{"heads", I(7)}}))),
                  "'heads' = 7 does not divide the 256 channels");
  ValueId narrow = in("narrow", {196, 128}, Domain::spike);
  EXPECT_CONTAINS(error(node(Op::qk_matmul, "qk", {q, narrow}, attrs({{"heads", I(8)}}))),
                  "differ in channels");
}

TEST_F(ShapeInference, SvMatmulUnitIsTheProductOfUnitsTimesFactor) {
  ValueId s = in("s", {8, 196, 196}, Domain::count, Timing::timed, 0.25);
  ValueId v = in("v", {196, 1024}, Domain::count, Timing::timed, 0.25);
  auto out = infer(node(Op::sv_matmul, "sv", {s, v}, attrs({{"heads", I(8)}, {"factor", 0.5}})));
  EXPECT_EQ(out.shape, (Shape{196, 1024}));
  EXPECT_EQ(out.domain, Domain::count);
  EXPECT_EQ(out.unit, 0.25 * 0.25 * 0.5);
  EXPECT_CONTAINS(error(node(Op::sv_matmul, "sv", {s, v}, attrs({{"heads", I(4)}}))),
                  "has 8 heads but attribute 'heads' = 4");
  ValueId v21 = in("v21", {21, 1024}, Domain::spike);
  EXPECT_CONTAINS(error(node(Op::sv_matmul, "sv", {s, v21}, attrs({{"heads", I(8)}}))),
                  "differ in keys");
}

TEST_F(ShapeInference, KeyMaskKeepsScoreDomainAndNeedsOneZeroOneEntryPerKey) {
  ValueId r = in("r", {12, 21, 21}, Domain::count, Timing::timed, 1.0);
  ValueId mask = in("attention_mask", {21});
  ValueId short_mask = in("short_mask", {20});
  ValueId count_mask = in("count_mask", {21}, Domain::count, Timing::fixed, 1.0);
  auto out = infer(node(Op::key_mask, "m", {r, mask}));
  EXPECT_EQ(out.domain, Domain::count);
  EXPECT_EQ(out.shape, (Shape{12, 21, 21}));
  EXPECT_CONTAINS(error(node(Op::key_mask, "m", {r, short_mask})), "must be [21]");
  EXPECT_CONTAINS(error(node(Op::key_mask, "m", {r, count_mask})), "spike or real domain");
}

TEST_F(ShapeInference, WtaTopkEmitsSpikesAndNeedsKAtLeastOne) {
  ValueId r = in("r", {1, 392, 21}, Domain::count, Timing::timed);
  ValueId mask = in("attention_mask", {21});
  auto out = infer(node(Op::wta_topk, "wta", {r, mask}, attrs({{"k", I(4)}})));
  EXPECT_EQ(out.domain, Domain::spike);
  EXPECT_EQ(out.shape, (Shape{1, 392, 21}));
  EXPECT_EQ(out.timing, Timing::timed);
  EXPECT_CONTAINS(error(node(Op::wta_topk, "wta", {r}, attrs({{"k", I(0)}}))), "'k' must be >= 1");
  ValueId wrong = in("wrong", {392});
  EXPECT_CONTAINS(error(node(Op::wta_topk, "wta", {r, wrong}, attrs({{"k", I(4)}}))),
                  "must be [21]");
}

TEST_F(ShapeInference, MeanTMakesAFixedRealAndRefusesFixedInputs) {
  ValueId timed = in("timed", {12, 7}, Domain::real, Timing::timed);
  ValueId fixed = in("fixed", {12, 7});
  auto out = infer(node(Op::mean_t, "mean", {timed}));
  EXPECT_EQ(out.timing, Timing::fixed);
  EXPECT_EQ(out.shape, (Shape{12, 7}));
  EXPECT_CONTAINS(error(node(Op::mean_t, "mean", {fixed})), "remove the mean_t");
}

TEST_F(ShapeInference, MeanAxisRemovesTheAxis) {
  ValueId x = in("x", {360, 196}, Domain::count, Timing::timed, 0.25);
  auto out = infer(node(Op::mean_axis, "pool", {x}, attrs({{"axis", I(-1)}})));
  EXPECT_EQ(out.shape, (Shape{360}));
  EXPECT_EQ(out.domain, Domain::real);
}

TEST_F(ShapeInference, ConstantTakesItsParameterShapeAndDeclaredDomain) {
  param("action_queries", {4, 32});
  auto out = infer(node(Op::constant, "qa", {}, attrs({{"domain", std::string("spike")}}),
                        {{"value", "action_queries"}}));
  EXPECT_EQ(out.shape, (Shape{4, 32}));
  EXPECT_EQ(out.domain, Domain::spike);
  EXPECT_EQ(out.timing, Timing::fixed);
  EXPECT_EQ(infer(node(Op::constant, "c", {}, {}, {{"value", "action_queries"}})).domain,
            Domain::real);
  EXPECT_CONTAINS(error(node(Op::constant, "c", {}, attrs({{"domain", std::string("bits")}}),
                             {{"value", "action_queries"}})),
                  "not one of spike, count, real, token");
  EXPECT_CONTAINS(error(node(Op::constant, "c", {}, attrs({{"unit", 0.5}}),
                             {{"value", "action_queries"}})),
                  "count domain only");
}

TEST_F(ShapeInference, UnknownParameterRoleAndMissingParameterAreErrors) {
  ValueId x = in("x", {4, 8});
  EXPECT_CONTAINS(error(node(Op::linear, "l", {x}, {},
                             {{"weight", param("w", {2, 8})}, {"wieght", "w"}})),
                  "role 'wieght' (key 'w') is not read by linear; its roles are weight, bias");
  EXPECT_CONTAINS(error(node(Op::linear, "l", {x}, {}, {{"weight", "absent.weight"}})),
                  "parameter 'absent.weight' (role 'weight') is not in the graph's params");
}

TEST_F(ShapeInference, AttributeOfWrongTypeIsNamed) {
  ValueId x = in("x", {4});
  EXPECT_CONTAINS(error(node(Op::multispike, "ms", {x}, attrs({{"D", 4.0}}))),
                  "attribute 'D' is not of type int");
}

TEST_F(ShapeInference, InputReferringToMissingValueIsNamed) {
  std::string msg = error(node(Op::tanh, "t", {7}));
  EXPECT_CONTAINS(msg, "node 0 't' (tanh)");
  EXPECT_CONTAINS(msg, "refers to value %7, which does not exist");
}

TEST_F(ShapeInference, AddOpAppendsTheInferredValueAndTheNode) {
  ValueId x = in("x", {4, 8}, Domain::spike, Timing::timed);
  ValueId y = ir::add_op(g, node(Op::scale, "half", {x}, attrs({{"factor", 0.5}})), "x_half");
  ASSERT_EQ(g.nodes.size(), 2u);
  EXPECT_EQ(g.value(y).name, "x_half");
  EXPECT_EQ(g.value(y).domain, Domain::count);
  EXPECT_EQ(g.value(y).unit, 0.5);
  EXPECT_EQ(g.value(y).timing, Timing::timed);
  EXPECT_EQ(g.value(y).producer_node, 1);
  EXPECT_EQ(g.nodes[1].outputs, (std::vector<ValueId>{y}));
}

TEST_F(ShapeInference, AddOpLeavesTheGraphUnchangedOnError) {
  ValueId x = in("x", {4, 8});
  std::string msg = message_of([&] {
    ir::add_op(g, node(Op::multispike, "bad", {x}, attrs({{"D", I(0)}})), "y");
  });
  EXPECT_CONTAINS(msg, "node 1 'bad' (multispike)");
  EXPECT_EQ(g.nodes.size(), 1u);
  EXPECT_EQ(g.values.size(), 1u);
  EXPECT_CONTAINS(message_of([&] { ir::add_op(g, node(Op::tanh, "t", {x}), "x"); }),
                  "value name 'x' is already used");
  EXPECT_CONTAINS(message_of([&] { ir::add_op(g, node(Op::input, "i", {}), "i"); }),
                  "create it with add_input");
}

TEST_F(ShapeInference, AddInputRegistersAGraphInput) {
  ValueId x = in("state", {8});
  EXPECT_EQ(g.inputs, (std::vector<ValueId>{x}));
  EXPECT_EQ(g.nodes[0].op, Op::input);
  EXPECT_EQ(infer(g.nodes[0]).shape, (Shape{8}));
  EXPECT_CONTAINS(message_of([&] { in("bad", {0, 3}); }), "has an axis < 1");
  EXPECT_CONTAINS(message_of([&] { in("bad", {3}, Domain::real, Timing::fixed, 0.5); }),
                  "only count values");
}

}  // namespace
