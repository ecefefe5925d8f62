#include "tools/sweep/point_shares.h"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

namespace sweep {
namespace {

std::vector<int64_t> points(int64_t count, int64_t first = 0) {
  std::vector<int64_t> todo(static_cast<size_t>(count));
  std::iota(todo.begin(), todo.end(), first);
  return todo;
}

// Everything `worker` is handed until none is left.
std::vector<int64_t> drain(PointShares& shares, int worker) {
  std::vector<int64_t> got;
  while (const std::optional<int64_t> point = shares.next(worker)) got.push_back(*point);
  return got;
}

TEST(PointShares, OneWorkerRunsThePointsInTheirOrder) {
  PointShares shares({7, 3, 9, 1}, 1);
  EXPECT_EQ(drain(shares, 0), (std::vector<int64_t>{7, 3, 9, 1}));
  EXPECT_EQ(shares.left(), 0u);
}

TEST(PointShares, NoPointsHandsOutNone) {
  PointShares shares({}, 3);
  EXPECT_FALSE(shares.next(2).has_value());
}

TEST(PointShares, AWorkerRunsItsOwnShareThenTheLaterHalfOfTheLargestLeft) {
  PointShares shares(points(10), 2);  // shares 0-4 and 5-9
  for (int64_t i = 0; i < 5; ++i) EXPECT_EQ(shares.next(0), i);
  EXPECT_EQ(shares.next(0), 7);  // worker 1 has not asked yet: 5-9 splits into 5-6 and 7-9
  EXPECT_EQ(shares.next(1), 5);
  EXPECT_EQ(shares.next(0), 8);
  EXPECT_EQ(shares.next(1), 6);
  EXPECT_EQ(shares.next(1), 9);  // its own used up, it takes the one point left
  EXPECT_FALSE(shares.next(0).has_value());
}

TEST(PointShares, AWorkerHeldByASlowPointLeavesEveryOtherPointToTheRest) {
  PointShares shares(points(10), 2);
  EXPECT_EQ(shares.next(0), 0);  // worker 0 stays on point 0
  EXPECT_EQ(drain(shares, 1), (std::vector<int64_t>{5, 6, 7, 8, 9, 3, 4, 2, 1}));
  EXPECT_FALSE(shares.next(0).has_value());
}

TEST(PointShares, EveryPointIsHandedOutOnceWhateverOrderTheWorkersAskIn) {
  for (const int workers : {1, 2, 3, 7, 40}) {
    PointShares shares(points(37, 100), workers);
    std::vector<int64_t> handed;
    uint64_t state = 12345;
    while (shares.left() > 0) {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      const int worker = static_cast<int>((state >> 33) % static_cast<uint64_t>(workers));
      if (const std::optional<int64_t> point = shares.next(worker)) handed.push_back(*point);
    }
    std::sort(handed.begin(), handed.end());
    EXPECT_EQ(handed, points(37, 100)) << workers << " workers";
  }
}

}  // namespace
}  // namespace sweep
