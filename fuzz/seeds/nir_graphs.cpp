#include "fuzz/seeds/nir_graphs.h"

#include "fuzz/seeds/nir_writer.h"

namespace fuzz {
namespace {

namespace nir = frontend::nir;

nir::Node named(const std::string& name, nir::Node node) {
  node.name = name;
  return node;
}

ir::Tensor ints(const ir::Shape& shape, std::vector<double> values) {
  ir::Tensor t;
  t.shape = shape;
  t.dtype = ir::DType::i64;
  t.data = std::move(values);
  return t;
}

ir::Tensor filled(const ir::Shape& shape, double first, double step) {
  ir::Tensor t;
  t.shape = shape;
  t.dtype = ir::DType::f32;
  for (int64_t i = 0; i < t.numel(); ++i)
    t.data.push_back(static_cast<double>(static_cast<float>(first + step * static_cast<double>(i))));
  return t;
}

nir::File file_of(nir::Node graph) {
  nir::File f;
  f.version = "1.0.7";
  f.graph = std::move(graph);
  return f;
}

nir::Node conv_net() {
  nir::Node conv;
  conv.type = "Conv2d";
  conv.params["input_shape"].tensor = ints({2}, {8, 8});
  conv.params["weight"].tensor = filled({4, 2, 3, 3}, -0.5, 0.0137);
  conv.params["stride"].tensor = ints({2}, {2, 2});
  conv.params["padding"].tensor = ints({2}, {1, 1});
  conv.params["dilation"].tensor = ints({2}, {1, 1});
  conv.params["groups"].tensor = ints({}, {1});
  conv.params["bias"].tensor = filled({4}, 0.0, 0.05);
  nir::Node integrate;
  integrate.type = "IF";
  integrate.params["r"].tensor = filled({4, 4, 4}, 40.0, 0.0);
  integrate.params["v_threshold"].tensor = filled({4, 4, 4}, 1.0, 0.01);
  integrate.params["v_reset"].tensor = filled({4, 4, 4}, 0.0, 0.0);
  nir::Node pool;
  pool.type = "SumPool2d";
  pool.params["kernel_size"].tensor = ints({2}, {2, 2});
  pool.params["stride"].tensor = ints({2}, {2, 2});
  pool.params["padding"].tensor = ints({2}, {0, 0});
  nir::Node flat;
  flat.type = "Flatten";
  flat.params["start_dim"].tensor = ints({}, {0});
  flat.params["end_dim"].tensor = ints({}, {-1});
  flat.params["input_type"].tensor = ints({3}, {4, 2, 2});
  return nir_chain({named("input", nir_input({2, 8, 8})), named("conv", conv),
                    named("if1", integrate), named("pool", pool), named("flatten", flat),
                    named("fc", nir_affine(5, 16, 11)), named("lif", nir_lif(5)),
                    named("output", nir_output({5}))});
}

nir::Node recurrent_net() {
  nir::Node g;
  g.type = "NIRGraph";
  g.nodes = {named("input", nir_input({6})), named("fc_in", nir_affine(8, 6, 12)),
             named("lif", nir_cuba_lif(8)), named("rec", nir_affine(8, 8, 13)),
             named("fc_out", nir_affine(3, 8, 14)), named("li", nir_li(3)),
             named("output", nir_output({3}))};
  g.edges = {{"input", "fc_in"}, {"fc_in", "lif"}, {"lif", "rec"}, {"rec", "lif"},
             {"lif", "fc_out"}, {"fc_out", "li"}, {"li", "output"}};
  return g;
}

nir::Node nested_net() {
  nir::Node g;
  g.type = "NIRGraph";
  g.nodes = {named("input", nir_input({4})), named("fc1", nir_affine(3, 4, 15)),
             named("sub", nir_chain({named("input", nir_input({3})), named("lif", nir_lif(3)),
                                     named("output", nir_output({3}))})),
             named("fc2", nir_affine(2, 3, 16)), named("output", nir_output({2}))};
  g.edges = {{"input", "fc1"}, {"fc1", "sub"}, {"sub", "fc2"}, {"fc2", "output"}};
  return g;
}

nir::Node fan_in_net() {
  nir::Node g;
  g.type = "NIRGraph";
  g.nodes = {named("input", nir_input({4})), named("fc_a", nir_affine(3, 4, 17)),
             named("fc_b", nir_affine(3, 4, 18)), named("lif", nir_lif(3)),
             named("output", nir_output({3}))};
  g.edges = {{"input", "fc_a"}, {"input", "fc_b"}, {"fc_a", "lif"}, {"fc_b", "lif"},
             {"lif", "output"}};
  return g;
}

}  // namespace

std::vector<std::pair<std::string, nir::File>> nir_seed_graphs() {
  nir::Node empty;
  empty.type = "NIRGraph";
  return {
      {"fc_lif_net", file_of(nir_chain({named("input", nir_input({16})),
                                        named("fc1", nir_affine(12, 16, 10)),
                                        named("lif1", nir_lif(12)),
                                        named("fc2", nir_affine(4, 12, 20)),
                                        named("li2", nir_li(4)), named("output", nir_output({4}))}))},
      {"recurrent_cubalif_net", file_of(recurrent_net())},
      {"nested_subgraph", file_of(nested_net())},
      {"conv_net", file_of(conv_net())},
      {"fan_in", file_of(fan_in_net())},
      {"empty_graph", file_of(empty)},
  };
}

}  // namespace fuzz
