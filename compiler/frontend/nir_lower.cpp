#include "compiler/frontend/nir_lower.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "compiler/frontend/nir_lowering.h"
#include "ir/error.h"
#include "ir/shape_inference.h"
#include "ir/verifier.h"

namespace frontend::nir {

std::string num(double x) {
  std::ostringstream s;
  s.precision(9);
  s << x;
  return s.str();
}

namespace {

// NumPy broadcasting of `from` to `to`.
bool broadcasts(const ir::Shape& from, const ir::Shape& to) {
  if (from.size() > to.size()) return false;
  for (size_t i = 0; i < from.size(); ++i) {
    const int64_t a = from[from.size() - 1 - i], b = to[to.size() - 1 - i];
    if (a != b && a != 1) return false;
  }
  return true;
}

}  // namespace

void Lowering::fail(const std::string& why) const {
  throw ir::Error(node_text(node_->name, node_->node->type) + why);
}

bool Lowering::has(const std::string& key) const { return node_->node->params.count(key) != 0; }

const ir::Tensor* Lowering::numeric(const std::string& key, bool required) const {
  auto it = node_->node->params.find(key);
  if (it == node_->node->params.end()) {
    if (required) fail("parameter '" + key + "' is missing; the NIR " + node_->node->type +
                       " node needs it");
    return nullptr;
  }
  if (it->second.text)
    fail("parameter '" + key + "' is the string \"" + *it->second.text + "\", not a number");
  const ir::Tensor& t = it->second.tensor;
  if (static_cast<int64_t>(t.data.size()) != t.numel())
    fail("parameter '" + key + "' holds " + std::to_string(t.data.size()) +
         " numbers for its shape " + ir::shape_string(t.shape));
  for (size_t i = 0; i < t.data.size(); ++i)
    if (!std::isfinite(t.data[i]))
      fail("parameter '" + key + "' has the non-finite value " + num(t.data[i]) +
           " at element " + std::to_string(i) + "; NaN and infinity cannot be lowered");
  return &t;
}

const ir::Tensor& Lowering::check_per_element(const std::string& key,
                                              const ir::Shape& shape) const {
  const ir::Tensor& t = *numeric(key, true);
  if (t.numel() != ir::numel(shape) && !broadcasts(t.shape, shape))
    fail("parameter '" + key + "' has shape " + ir::shape_string(t.shape) +
         ", which does not fit the node's " + ir::shape_string(shape) +
         " neurons (give one value, or one per neuron)");
  return t;
}

ir::Tensor Lowering::per_element(const std::string& key, const ir::Shape& shape) const {
  const ir::Tensor& t = check_per_element(key, shape);  // before the tensor of every neuron
  ir::Tensor out = ir::make_tensor(shape, 0.0, ir::DType::f64);
  const int64_t n = ir::numel(shape);
  if (t.numel() == n) {
    out.data = t.data;
    return out;
  }
  // Broadcast: the source index of each output element, axis by axis from the last.
  const size_t offset = shape.size() - t.shape.size();
  for (int64_t i = 0; i < n; ++i) {
    int64_t rest = i, src = 0, stride = 1;
    for (size_t a = shape.size(); a-- > 0;) {
      const int64_t coord = rest % shape[a];
      rest /= shape[a];
      if (a >= offset) {
        const int64_t dim = t.shape[a - offset];
        src += (dim == 1 ? 0 : coord) * stride;
        stride *= dim;
      }
    }
    out.data[static_cast<size_t>(i)] = t.data[static_cast<size_t>(src)];
  }
  return out;
}

int64_t Lowering::whole(double x, const std::string& key) const {
  if (x != std::floor(x) || std::fabs(x) > static_cast<double>(kMaxIntegerParameter))
    fail("parameter '" + key + "' holds " + num(x) + "; it must be a whole number within +-" +
         std::to_string(kMaxIntegerParameter));
  return static_cast<int64_t>(x);
}

void Lowering::require_elements(const ir::Shape& shape, const std::string& what) const {
  const auto limit = static_cast<int64_t>(kMaxDatasetElements);
  int64_t count = 1;
  for (const int64_t d : shape) {
    if (d < 0 || (d > 0 && count > limit / d))
      fail(what + " would be a tensor of shape " + ir::shape_string(shape) + ", more than the " +
           "reader's limit of " + std::to_string(limit) + " elements per tensor");
    count *= d;
  }
}

int64_t Lowering::integer(const std::string& key, int64_t fallback) const {
  const ir::Tensor* t = numeric(key, false);
  if (!t) return fallback;
  if (t->numel() != 1)
    fail("parameter '" + key + "' must be one integer, got shape " + ir::shape_string(t->shape));
  return whole(t->data[0], key);
}

std::vector<int64_t> Lowering::pair(const std::string& key, int64_t fallback) const {
  const ir::Tensor* t = numeric(key, false);
  if (!t) return {fallback, fallback};
  if (t->numel() != 1 && t->numel() != 2)
    fail("parameter '" + key + "' must be an int or a pair of ints, got shape " +
         ir::shape_string(t->shape));
  std::vector<int64_t> out;
  for (double x : t->data) out.push_back(whole(x, key));
  if (out.size() == 1) out.push_back(out[0]);
  return out;
}

double Lowering::dt() const {
  if (!options_.dt)
    fail("a " + node_->node->type +
         " node is discretised with the step dt: pass --dt (seconds per step)");
  return *options_.dt;
}

ir::ValueId Lowering::input() {
  const std::vector<size_t>& in = node_->inputs;
  if (in.empty()) fail("nothing feeds this node; add an edge into it");
  ir::ValueId sum = values_.at(in[0]);
  for (size_t k = 1; k < in.size(); ++k) {
    const ir::ValueId next = values_.at(in[k]);
    if (shape(next) != shape(sum))
      throw ir::Error("NIR edges into '" + node_->name + "' (" + node_->node->type +
                      ") disagree in shape: '" + flat_.nodes[in[0]].name + "' gives " +
                      ir::shape_string(shape(values_.at(in[0]))) + " but '" +
                      flat_.nodes[in[k]].name + "' gives " + ir::shape_string(shape(next)) +
                      "; inputs summed into one node must have one shape");
    sum = emit(ir::Op::add, {sum, next}, {}, {}, node_->name + ".sum" + std::to_string(k));
  }
  return sum;
}

void Lowering::edge_mismatch(const ir::Shape& expected, const std::string& because) const {
  const size_t from = node_->inputs.at(0);
  throw ir::Error("NIR edge '" + flat_.nodes[from].name + "' -> '" + node_->name +
                  "': the source gives shape " + ir::shape_string(shape(values_.at(from))) +
                  " but " + node_->node->type + " '" + node_->name + "' takes " +
                  ir::shape_string(expected) + " (" + because + ")");
}

const std::string& Lowering::param(const std::string& role, ir::Tensor tensor) {
  return store(node_->name + "." + role, std::move(tensor));
}

const std::string& Lowering::store(const std::string& key, ir::Tensor tensor) {
  tensor.dtype = ir::DType::f64;
  return graph_.params.insert_or_assign(key, std::move(tensor)).first->first;
}

ir::ValueId Lowering::emit(ir::Op op, std::vector<ir::ValueId> inputs, ir::Attrs attrs,
                           std::map<std::string, std::string> params, const std::string& name) {
  ir::Node n;
  n.op = op;
  n.name = name;
  n.inputs = std::move(inputs);
  n.attrs = std::move(attrs);
  n.params = std::move(params);
  n.module = "nir";
  return ir::add_op(graph_, std::move(n), name);
}

ir::ValueId Lowering::reshape(ir::ValueId x, const ir::Shape& to, const std::string& name) {
  ir::Attrs a;
  a.set("shape", std::vector<int64_t>(to));
  return emit(ir::Op::reshape, {x}, std::move(a), {}, name);
}

ir::ValueId Lowering::scale_each(ir::ValueId x, const ir::Tensor& gain, const std::string& name) {
  bool uniform = true;
  for (double g : gain.data) uniform = uniform && g == gain.data[0];
  if (uniform && gain.data.at(0) == 1.0) return x;
  if (uniform) {
    ir::Attrs a;
    a.set("factor", gain.data[0]);
    return emit(ir::Op::scale, {x}, std::move(a), {}, name);
  }
  // A per-element gain is a per-channel scale of the flattened value (scale's parameter runs
  // along the last axis only).
  const ir::Shape s = shape(x);
  ir::Tensor g = gain;
  g.shape = {ir::numel(s)};
  const ir::ValueId flat = s.size() == 1 ? x : reshape(x, g.shape, name + ".flat");
  const ir::ValueId y =
      emit(ir::Op::scale, {flat}, {}, {{"scale", store(name + ".scale", std::move(g))}},
           s.size() == 1 ? name : name + ".scaled");
  return s.size() == 1 ? y : reshape(y, s, name);
}

void Lowering::lower(size_t index) {
  node_ = &flat_.nodes.at(index);
  const std::string& type = node_->type;
  ir::ValueId v = -1;
  if (type == "Input") {
    const ir::Tensor* s = numeric("shape", true);
    ir::Shape shape_v;
    for (double d : s->data) {
      if (d < 1 || d != std::floor(d)) fail("parameter 'shape' has the axis " + num(d) +
                                            "; every axis must be a positive integer");
      shape_v.push_back(whole(d, "shape"));
    }
    if (shape_v.empty()) fail("parameter 'shape' is empty");
    v = ir::add_input(graph_, node_->name, shape_v, options_.input_domain, ir::Timing::timed);
    graph_.nodes.back().module = "input";
  } else if (type == "Output" || type == "port") {
    v = input();
    if (const ir::Tensor* s = numeric("shape", false)) {
      ir::Shape want;
      for (double d : s->data) want.push_back(whole(d, "shape"));
      if (ir::numel(want) != ir::numel(shape(v)))
        edge_mismatch(want, "its parameter 'shape'");
    }
    if (type == "Output") {
      // The output carries the Output node's name: a one-to-one reshape when the value has a
      // name of its own to keep (a graph input, another output), else the value is renamed.
      const bool keep = graph_.value(v).producer_node < 0 ||
                        graph_.nodes[static_cast<size_t>(graph_.value(v).producer_node)].op ==
                            ir::Op::input ||
                        std::find(graph_.outputs.begin(), graph_.outputs.end(), v) !=
                            graph_.outputs.end();
      if (keep) v = reshape(v, shape(v), node_->name);
      else graph_.value(v).name = node_->name;
      graph_.outputs.push_back(v);
    }
  } else if (is_dense_type(type)) {
    v = lower_dense(*this);
  } else if (is_conv_type(type)) {
    v = lower_conv(*this);
  } else if (is_neuron_type(type)) {
    v = lower_neuron(*this);
  } else {
    fail("neurotile does not lower NIR nodes of type '" + type +
         "' (it lowers Input, Output, Affine, Linear, Scale, Flatten, Conv1d, Conv2d, SumPool2d, "
         "AvgPool2d, Threshold, IF, I, LIF, LI, CubaLIF, CubaLI, Delay and nested NIRGraph)");
  }
  values_[index] = v;
}

}  // namespace frontend::nir

namespace frontend {

ir::Graph lower_nir(const nir::File& file, const NirLowerOptions& options) {
  if (options.timesteps < 1)
    throw ir::Error("--timesteps must be >= 1, got " + std::to_string(options.timesteps));
  if (options.dt && !(*options.dt > 0 && std::isfinite(*options.dt)))
    throw ir::Error("--dt must be a positive number of seconds, got " + nir::num(*options.dt));
  if (options.input_domain != ir::Domain::spike && options.input_domain != ir::Domain::real)
    throw ir::Error("the input domain of a NIR graph is spike or real");
  const nir::FlatGraph flat = nir::order_graph(file.graph);
  ir::Graph graph;
  std::string stem = file.path.substr(file.path.find_last_of('/') + 1);
  if (stem.size() > 4 && stem.compare(stem.size() - 4, 4, ".nir") == 0)
    stem.resize(stem.size() - 4);
  graph.model = stem.empty() ? "nir" : stem;
  graph.timesteps = options.timesteps;
  nir::Lowering lowering(graph, options, flat);
  for (size_t index : flat.order) lowering.lower(index);
  if (graph.outputs.empty())
    throw ir::Error("the NIR graph has no Output node; add one so the network has a result");
  ir::verify(graph);
  return graph;
}

}  // namespace frontend
