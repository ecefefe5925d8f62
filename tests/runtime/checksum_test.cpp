#include "runtime/checksum.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

TEST(ChecksumTest, InterleavedHashesEqualOneChainPerPieceWhateverTheLengths) {
  std::vector<std::string> texts = {"", "a", std::string(1000, 'x'), "the bowl on the cabinet"};
  for (size_t i = 0; i < 3000; ++i) texts[2][i % 1000] = static_cast<char>(i * 37);
  for (size_t n = 0; n <= runtime::kFnvLanes; ++n) {
    std::vector<std::string_view> pieces(texts.begin(), texts.begin() + static_cast<long>(n));
    std::vector<uint64_t> sums(n);
    runtime::fnv1a64_each(pieces.data(), n, sums.data());
    for (size_t k = 0; k < n; ++k) EXPECT_EQ(sums[k], runtime::fnv1a64(pieces[k])) << n << " " << k;
  }
  // Equal lengths finish together.
  const std::string_view same[] = {"abc", "abd", "xyz", "abc"};
  uint64_t sums[4];
  runtime::fnv1a64_each(same, 4, sums);
  for (size_t k = 0; k < 4; ++k) EXPECT_EQ(sums[k], runtime::fnv1a64(same[k]));
  EXPECT_EQ(sums[0], sums[3]);
  EXPECT_NE(sums[0], sums[1]);
}

TEST(ChecksumTest, MoreThanFourPiecesIsRefusedByName) {
  const std::string_view pieces[5] = {"a", "b", "c", "d", "e"};
  uint64_t sums[5];
  EXPECT_THROW(runtime::fnv1a64_each(pieces, 5, sums), std::exception);
}

}  // namespace
