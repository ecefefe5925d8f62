#include <gtest/gtest.h>

#include <vector>

#include "compiler/frontend/synthetic_weights.h"
#include "ir/error.h"

namespace {

using frontend::ParamRole;
using frontend::Random;
using frontend::SyntheticParams;

TEST(Random, FillNormalOverSeveralBatchesGivesTheDrawsOfOneByOneCallsAndLeavesTheSameStream) {
  // 2.5 of fill_normal's batches of 2^19 draws, so the engine runs ahead twice.
  const int64_t n = (int64_t{5} << 19) / 2 + 3;
  Random bulk(42), one_by_one(42);
  std::vector<double> filled(static_cast<size_t>(n));
  bulk.fill_normal(0.5, filled.data(), n);
  for (int64_t i = 0; i < n; ++i)
    if (filled[static_cast<size_t>(i)] != 0.5 * one_by_one.normal()) FAIL() << "draw " << i;
  EXPECT_EQ(bulk.uniform(), one_by_one.uniform());
}

TEST(SyntheticParams, AKeyTakenTwiceGivesTheSameFloat32ValuesAndIsListedOnceWithoutData) {
  SyntheticParams params(3, false);
  const ir::Tensor first = params.take("layer.weight", {64, 48}, ParamRole::linear_weight);
  params.take("other.weight", {8, 8}, ParamRole::linear_weight);
  const ir::Tensor again = params.take("layer.weight", {64, 48}, ParamRole::linear_weight);
  EXPECT_EQ(first.data, again.data);
  for (double v : first.data) ASSERT_EQ(v, static_cast<double>(static_cast<float>(v)));
  ASSERT_EQ(params.made().size(), 2u);
  const ir::Tensor& made = params.made().at("layer.weight");
  EXPECT_EQ(made.shape, (ir::Shape{64, 48}));
  EXPECT_TRUE(made.data.empty());
}

TEST(SyntheticParams, AKeyTakenAgainInAnotherShapeIsRefused) {
  SyntheticParams params(3, false);
  params.take("layer.weight", {64, 48}, ParamRole::linear_weight);
  EXPECT_THROW(params.take("layer.weight", {48, 64}, ParamRole::linear_weight), ir::Error);
}

}  // namespace
