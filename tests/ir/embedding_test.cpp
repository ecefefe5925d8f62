// embedding: rows of the table by token id; an id outside the table is an error naming it.
#include <gtest/gtest.h>

#include "ir/error.h"
#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Domain;
using ir::Op;

namespace {

TestGraph embedding_graph() {
  TestGraph g;
  const auto ids = g.input("tokens", {3}, Domain::token);
  g.param("word_embeddings.weight", {4, 2}, {0, 1, 10, 11, 20, 21, 30, 31});
  g.output(g.node(Op::embedding, "embed", {ids}, {{3, 2}}, {},
                  {{"weight", "word_embeddings.weight"}}));
  return g;
}

std::string error_of(const TestGraph& g, const std::vector<double>& ids) {
  try {
    run(g, {{"tokens", tensor({3}, ids)}});
  } catch (const ir::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Embedding, ReturnsTheTableRowOfEachTokenId) {
  const TestGraph g = embedding_graph();
  const ir::RunResult r = run(g, {{"tokens", tensor({3}, {2, 0, 3})}});
  EXPECT_EQ(r.values.at("embed").steps.at(0), (std::vector<double>{20, 21, 0, 1, 30, 31}));
}

TEST(Embedding, RejectsAnIdOutsideTheTableNamingTheNodeTheIdAndTheTable) {
  const std::string m = error_of(embedding_graph(), {1, 4, 0});
  EXPECT_NE(m.find("'embed' (embedding)"), std::string::npos) << m;
  EXPECT_NE(m.find("token id 4 "), std::string::npos) << m;
  EXPECT_NE(m.find("word_embeddings.weight"), std::string::npos) << m;
}

TEST(Embedding, RejectsNegativeAndFractionalIds) {
  EXPECT_NE(error_of(embedding_graph(), {-1, 0, 0}).find("token id -1 "), std::string::npos);
  EXPECT_NE(error_of(embedding_graph(), {0, 1.5, 0}).find("token id 1.5 "), std::string::npos);
}
