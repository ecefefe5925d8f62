#include "compiler/passes/fold_orthogonal.h"

#include <Eigen/Dense>
#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "compiler/passes/fold_edit.h"
#include "compiler/passes/graph_edit.h"
#include "ir/interpreter.h"
#include "ir/kernels/parallel.h"

namespace passes {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowMap = Eigen::Map<RowMatrix>;

// The blocks M_j of an orthogonal node's transform, each [m, m], in float64.
struct Transform {
  std::vector<RowMatrix> blocks;
  int64_t block_size = 0;
};

Transform transform_of(const ir::Graph& graph, const ir::Node& node) {
  const ir::Tensor& raw = graph.param(node.params.at("matrix"));
  const ir::Tensor h = node.attrs.get_bool("msign") ? ir::msign(raw) : raw;
  const bool stacked = h.shape.size() == 3;
  const int64_t count = stacked ? h.shape[0] : 1, m = h.shape.back();
  Transform t;
  t.block_size = m;
  for (int64_t j = 0; j < count; ++j) {
    RowMatrix block = RowMap(const_cast<double*>(h.data.data()) + j * m * m, m, m);
    if (node.attrs.get_bool("transpose")) block.transposeInPlace();
    t.blocks.push_back(std::move(block));
  }
  return t;
}

// W [out, in] <- Mᵀ W (row block j <- M_jᵀ W[jb, :]); b <- Mᵀ b.
void fold_after(const Transform& t, RowMatrix& w, std::vector<double>& b) {
  const int64_t m = t.block_size;
  for (size_t j = 0; j < t.blocks.size(); ++j) {
    const int64_t r0 = static_cast<int64_t>(j) * m;
    const RowMatrix rows = t.blocks[j].transpose() * w.middleRows(r0, m);
    w.middleRows(r0, m) = rows;
    Eigen::Map<Eigen::VectorXd> bj(b.data() + r0, m);
    const Eigen::VectorXd folded = t.blocks[j].transpose() * bj;
    bj = folded;
  }
}

// W [out, in] <- W Mᵀ (column block j <- W[:, jb] M_jᵀ).
void fold_before(const Transform& t, RowMatrix& w) {
  const int64_t m = t.block_size;
  for (size_t j = 0; j < t.blocks.size(); ++j) {
    const int64_t c0 = static_cast<int64_t>(j) * m;
    const RowMatrix cols = w.middleCols(c0, m) * t.blocks[j].transpose();
    w.middleCols(c0, m) = cols;
  }
}

}  // namespace

ir::Graph fold_orthogonal(ir::Graph graph) {
  const auto readers = readers_of(graph);
  auto producer_op = [&](ir::ValueId v) -> const ir::Node* {
    const int32_t p = graph.value(v).producer_node;
    return p < 0 ? nullptr : &graph.nodes[static_cast<size_t>(p)];
  };
  // Orthogonals that fold into the linear before them; they do not also fold forward.
  std::vector<int32_t> after_of(graph.nodes.size(), -1);  // linear -> orthogonal after it
  std::vector<bool> absorbed(graph.nodes.size(), false);
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const ir::Node& node = graph.nodes[i];
    if (node.op != ir::Op::linear || !single_reader(graph, readers, node.outputs[0])) continue;
    const int32_t r = readers[static_cast<size_t>(node.outputs[0])][0];
    if (graph.nodes[static_cast<size_t>(r)].op != ir::Op::orthogonal) continue;
    after_of[i] = r;
    absorbed[static_cast<size_t>(r)] = true;
  }

  struct Fold {
    int32_t linear;
    std::optional<int32_t> before, after;
  };
  std::vector<Fold> folds;
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const ir::Node& node = graph.nodes[i];
    if (node.op != ir::Op::linear) continue;
    Fold f{static_cast<int32_t>(i), std::nullopt, std::nullopt};
    const ir::Node* in = producer_op(node.inputs[0]);
    const int32_t p = graph.value(node.inputs[0]).producer_node;
    if (in && in->op == ir::Op::orthogonal && !absorbed[static_cast<size_t>(p)]) f.before = p;
    if (after_of[i] >= 0) f.after = after_of[i];
    if (f.before || f.after) folds.push_back(f);
  }

  // The folds are independent products (float64, Eigen on one thread each): they run as tasks
  // over the cores, each computing exactly what it would alone, and are applied in order.
  // Transforms still needing msign (which splits its own products over the cores) fold serially.
  bool any_msign = false;
  for (const Fold& f : folds)
    for (const std::optional<int32_t>& o : {f.before, f.after})
      any_msign = any_msign || (o && graph.nodes[static_cast<size_t>(*o)].attrs.get_bool("msign"));
  struct Folded {
    std::vector<double> weight, bias;
  };
  std::vector<Folded> folded(folds.size());
  auto fold_one = [&](int64_t i, int) {
    const Fold& f = folds[static_cast<size_t>(i)];
    const ir::Node& lin = graph.nodes[static_cast<size_t>(f.linear)];
    const ir::Tensor& w_tensor = graph.param(lin.params.at("weight"));
    const int64_t out = w_tensor.shape[0], in = w_tensor.shape[1];
    RowMatrix w = RowMap(const_cast<double*>(w_tensor.data.data()), out, in);
    std::vector<double> b = param_or_zeros(graph, lin, "bias", out);
    // The order of fuse.py: M_afterᵀ · W first, then times M_beforeᵀ.
    if (f.after) fold_after(transform_of(graph, graph.nodes[static_cast<size_t>(*f.after)]), w, b);
    if (f.before) fold_before(transform_of(graph, graph.nodes[static_cast<size_t>(*f.before)]), w);
    folded[static_cast<size_t>(i)] = {std::vector<double>(w.data(), w.data() + w.size()),
                                      std::move(b)};
  };
  const auto count = static_cast<int64_t>(folds.size());
  if (any_msign) {
    for (int64_t i = 0; i < count; ++i) fold_one(i, 0);
  } else {
    ir::kernels::parallel_tasks(count, ir::kernels::kParallelMacs * static_cast<double>(count),
                                ir::kernels::parallel_workers(), fold_one);
  }
  std::vector<ParamWrite> writes;
  for (size_t i = 0; i < folds.size(); ++i) {
    const Fold& f = folds[i];
    const ir::Node& lin = graph.nodes[static_cast<size_t>(f.linear)];
    const std::string& w_key = lin.params.at("weight");
    const ir::Tensor& w_tensor = graph.param(w_key);
    const int64_t out = w_tensor.shape[0];
    writes.push_back({{f.linear}, "weight", w_key,
                      folded_tensor(w_tensor.shape, std::move(folded[i].weight))});
    if (f.after) {
      const bool had_bias = lin.params.count("bias") != 0;
      writes.push_back({{f.linear}, "bias", had_bias ? lin.params.at("bias") : bias_key_for(w_key),
                        folded_tensor({out}, std::move(folded[i].bias))});
    }
  }

  // Rewire: a folded-before linear reads the orthogonal's input; a folded-after one produces the
  // orthogonal's output.
  std::vector<bool> keep(graph.nodes.size(), true);
  for (const Fold& f : folds) {
    ir::Node& lin = graph.nodes[static_cast<size_t>(f.linear)];
    if (f.before) lin.inputs[0] = graph.nodes[static_cast<size_t>(*f.before)].inputs[0];
    if (f.after) {
      adopt_output(graph, f.linear, graph.nodes[static_cast<size_t>(*f.after)].outputs[0]);
      keep[static_cast<size_t>(*f.after)] = false;
    }
  }
  apply_param_writes(graph, std::move(writes), ".fold_orthogonal");
  // Orthogonals whose every reader absorbed them go.
  const auto now_read = readers_of(graph);
  for (const Fold& f : folds) {
    if (!f.before) continue;
    const ir::Node& o = graph.nodes[static_cast<size_t>(*f.before)];
    const ir::ValueId v = o.outputs[0];
    if (now_read[static_cast<size_t>(v)].empty() &&
        std::find(graph.outputs.begin(), graph.outputs.end(), v) == graph.outputs.end())
      keep[static_cast<size_t>(*f.before)] = false;
  }
  graph = without_nodes(std::move(graph), keep);
  prune_unused_params(graph);
  return graph;
}

}  // namespace passes
