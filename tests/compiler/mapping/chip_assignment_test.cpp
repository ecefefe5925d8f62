#include "compiler/mapping/chip_assignment.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "ir/error.h"

namespace {

using mapping::TrafficEdge;

std::vector<int64_t> slices_per_chip(const std::vector<int32_t>& chip_of, int32_t chips) {
  std::vector<int64_t> held(static_cast<size_t>(chips), 0);
  for (const int32_t c : chip_of) {
    EXPECT_TRUE(c >= 0 && c < chips) << "chip " << c;
    if (c >= 0 && c < chips) ++held[static_cast<size_t>(c)];
  }
  return held;
}

// `clusters` groups of `size` consecutive slices; heavy traffic inside a group, light between.
std::vector<TrafficEdge> clustered_graph(int32_t clusters, int32_t size, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<TrafficEdge> edges;
  const int32_t slices = clusters * size;
  for (int32_t c = 0; c < clusters; ++c)
    for (int32_t a = 0; a < size; ++a)
      for (int32_t b = 0; b < size; ++b)
        if (a != b && rng() % 2 == 0) edges.push_back({c * size + a, c * size + b, 0, 0, 10.0});
  for (int32_t i = 0; i < slices; ++i)
    edges.push_back({i, static_cast<int32_t>(rng() % uint64_t(slices)), 0, 0, 1.0});
  return edges;
}

std::vector<TrafficEdge> random_graph(int32_t slices, int32_t edges, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<TrafficEdge> out;
  for (int32_t e = 0; e < edges; ++e)
    out.push_back({static_cast<int32_t>(rng() % uint64_t(slices)),
                   static_cast<int32_t>(rng() % uint64_t(slices)), 0, 0,
                   static_cast<double>(rng() % 100) / 7});
  return out;
}

TEST(MakeBoard, IsNearSquareWithThePartialRowLast) {
  const mapping::Board one = mapping::make_board(1, 12, 13);
  EXPECT_EQ(one.board_width, 1);
  EXPECT_EQ(one.board_height, 1);
  EXPECT_EQ(one.mesh_width, 12);
  EXPECT_EQ(one.mesh_height, 13);
  const mapping::Board five = mapping::make_board(5, 12, 13);
  EXPECT_EQ(five.chips, 5);
  EXPECT_EQ(five.board_width, 3);
  EXPECT_EQ(five.board_height, 2);
  const mapping::Board sixteen = mapping::make_board(16, 4, 4);
  EXPECT_EQ(sixteen.board_width, 4);
  EXPECT_EQ(sixteen.board_height, 4);
  const mapping::Board seventeen = mapping::make_board(17, 4, 4);
  EXPECT_EQ(seventeen.board_width, 5);
  EXPECT_EQ(seventeen.board_height, 4);
  EXPECT_THROW(mapping::make_board(0, 12, 13), ir::Error);
  EXPECT_THROW(mapping::make_board(2, 0, 13), ir::Error);
}

TEST(AssignChips, OneChipHoldsEverySlice) {
  const std::vector<int32_t> chip_of =
      mapping::assign_chips(50, random_graph(50, 200, 1), 1, 156, 1);
  EXPECT_EQ(chip_of, std::vector<int32_t>(50, 0));
}

TEST(AssignChips, MoreSlicesThanTilesIsAnErrorSayingHowManyChipsItTakes) {
  try {
    mapping::assign_chips(400, {}, 2, 156, 1);
    FAIL() << "no error";
  } catch (const ir::Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("400 slices"), std::string::npos) << message;
    EXPECT_NE(message.find("at least 3 chips"), std::string::npos) << message;
    EXPECT_NE(message.find("fold"), std::string::npos) << message;
  }
}

TEST(AssignChips, AnEdgeToAMissingSliceIsAnError) {
  EXPECT_THROW(mapping::assign_chips(4, {{0, 4, 0, 0, 1.0}}, 2, 2, 1), ir::Error);
}

// The kept assignment is the best of its trials: never more inter-chip flits than the first
// trial alone, and on full boards (where the capacity repair reshapes METIS's cut) often fewer.
TEST(AssignChips, MoreMetisTrialsNeverCutMoreFlitsAndOftenFewer) {
  int fewer = 0, cases = 0;
  for (uint64_t seed = 1; seed <= 6; ++seed)
    for (const int32_t chips : {3, 5, 9}) {
      const int32_t tiles = 16, slices = chips * tiles;
      const std::vector<TrafficEdge> edges = random_graph(slices, 6 * slices, seed);
      const double one = mapping::interchip_traffic(
          edges, mapping::assign_chips(slices, edges, chips, tiles, seed, 1));
      const double four = mapping::interchip_traffic(
          edges, mapping::assign_chips(slices, edges, chips, tiles, seed, 4));
      EXPECT_LE(four, one) << chips << " chips, seed " << seed;
      fewer += four < one;
      ++cases;
    }
  EXPECT_GT(fewer, cases / 3) << "four trials should beat one on a good share of full boards";
  EXPECT_THROW(mapping::assign_chips(32, random_graph(32, 100, 1), 2, 16, 1, 0), ir::Error);
}

TEST(AssignChips, NoChipHoldsMoreSlicesThanTilesEvenWhenFull) {
  for (uint64_t seed = 1; seed <= 8; ++seed)
    for (const int32_t chips : {2, 3, 5, 9, 12}) {
      const int32_t tiles = 16;
      const int32_t slices = chips * tiles - static_cast<int32_t>(seed % 3);  // full or nearly
      const std::vector<int32_t> chip_of =
          mapping::assign_chips(slices, random_graph(slices, 6 * slices, seed), chips, tiles, seed);
      ASSERT_EQ(chip_of.size(), static_cast<size_t>(slices));
      for (const int64_t held : slices_per_chip(chip_of, chips))
        EXPECT_LE(held, tiles) << chips << " chips, seed " << seed;
    }
}

TEST(AssignChips, IsDeterministicForASeed) {
  const std::vector<TrafficEdge> edges = random_graph(300, 3000, 5);
  EXPECT_EQ(mapping::assign_chips(300, edges, 4, 80, 11),
            mapping::assign_chips(300, edges, 4, 80, 11));
  EXPECT_EQ(mapping::assign_chips(300, edges, 12, 30, 11),
            mapping::assign_chips(300, edges, 12, 30, 11));
}

TEST(AssignChips, CutsLessTrafficThanRoundRobinOnAClusteredGraph) {
  for (const int32_t chips : {4, 10}) {
    const int32_t size = 16;
    const std::vector<TrafficEdge> edges = clustered_graph(chips, size, 3);
    const int32_t slices = chips * size;
    const std::vector<int32_t> metis = mapping::assign_chips(slices, edges, chips, size, 1);
    std::vector<int32_t> round_robin(static_cast<size_t>(slices));
    for (int32_t s = 0; s < slices; ++s) round_robin[static_cast<size_t>(s)] = s % chips;
    double between_clusters = 0;
    for (const TrafficEdge& e : edges)
      if (e.src / size != e.dst / size) between_clusters += e.flits;
    const double cut = mapping::interchip_traffic(edges, metis);
    EXPECT_LT(cut, mapping::interchip_traffic(edges, round_robin)) << chips << " chips";
    // The clusters fit a chip each, so a good cut keeps all their heavy traffic on chip.
    EXPECT_LE(cut, between_clusters) << chips << " chips";
  }
}

TEST(AssignChips, PutsChipsThatTalkToEachOtherSideBySideOnTheBoard) {
  // Four dense clusters of 8 slices in a chain (cluster i talks to cluster i + 1 only), on four
  // chips of 8 tiles: a 2 x 2 board, where the chain fits with every link between neighbours.
  const int32_t size = 8, clusters = 4;
  std::vector<TrafficEdge> edges;
  for (int32_t c = 0; c < clusters; ++c)
    for (int32_t a = 0; a < size; ++a) {
      for (int32_t b = 0; b < size; ++b)
        if (a != b) edges.push_back({c * size + a, c * size + b, 0, 0, 10.0});
      if (c + 1 < clusters) edges.push_back({c * size + a, (c + 1) * size + a, 0, 0, 1.0});
    }
  for (const uint64_t seed : {1, 2, 3, 4}) {
    const std::vector<int32_t> chip_of = mapping::assign_chips(clusters * size, edges, 4, size, seed);
    for (int32_t c = 0; c + 1 < clusters; ++c) {
      const int32_t a = chip_of[static_cast<size_t>(c * size)];
      const int32_t b = chip_of[static_cast<size_t>((c + 1) * size)];
      EXPECT_EQ(std::abs(a % 2 - b % 2) + std::abs(a / 2 - b / 2), 1)
          << "clusters " << c << " and " << c + 1 << " on chips " << a << " and " << b
          << ", seed " << seed;
    }
  }
}

TEST(AssignChips, WithoutTrafficFillsChipsWithContiguousBlocks) {
  const std::vector<int32_t> chip_of = mapping::assign_chips(10, {}, 3, 4, 1);
  EXPECT_EQ(chip_of, (std::vector<int32_t>{0, 0, 0, 0, 1, 1, 1, 2, 2, 2}));
}

TEST(InterchipTraffic, SumsTheFlitsOfEdgesBetweenChips) {
  const std::vector<TrafficEdge> edges = {{0, 1, 0, 0, 2.0}, {1, 2, 0, 0, 3.0}, {2, 0, 0, 0, 5.0}};
  EXPECT_EQ(mapping::interchip_traffic(edges, {0, 0, 1}), 8.0);
}

}  // namespace
