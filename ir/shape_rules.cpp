#include "ir/shape_rule.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include <fmt/format.h>

#include "ir/error.h"

namespace ir {
namespace {

// Rules throw plain messages; infer_output prefixes them with the node's label once.
[[noreturn]] void fail(const std::string& message) { throw Error(message); }

bool is_event_domain(Domain domain) { return domain == Domain::spike || domain == Domain::count; }

// The size of one event of a spike/count value: a spike is worth 1, a count n·unit.
double event_unit(const Value& value) { return value.domain == Domain::count ? value.unit : 1.0; }

std::string num(int64_t v) { return std::to_string(v); }
std::string num_real(double v) { return fmt::format("{}", v); }

}  // namespace

Rule::Rule(const Graph& graph, const Node& node) : graph_(graph), node_(node) {}

const char* Rule::op() const { return op_name(node_.op); }

void Rule::expect_inputs(size_t min_count, size_t max_count) const {
  const size_t n = node_.inputs.size();
  if (n >= min_count && n <= max_count) return;
  std::string want = min_count == max_count ? num(static_cast<int64_t>(min_count))
                     : max_count == kAnyInputs
                         ? "at least " + num(static_cast<int64_t>(min_count))
                         : num(static_cast<int64_t>(min_count)) + " or " +
                               num(static_cast<int64_t>(max_count));
  fail(std::string(op()) + " takes " + want + " input(s), got " +
       num(static_cast<int64_t>(n)));
}

const Value& Rule::input(size_t i) const {
  const ValueId id = node_.inputs.at(i);
  if (id < 0 || static_cast<size_t>(id) >= graph_.values.size())
    fail("input " + num(static_cast<int64_t>(i)) + " refers to value %" + num(id) +
         ", which does not exist (the graph has " +
         num(static_cast<int64_t>(graph_.values.size())) + " values)");
  return graph_.value(id);
}

std::string Rule::input_text(size_t i) const {
  const Value& v = input(i);
  return "input " + num(static_cast<int64_t>(i)) + " '" + v.name + "' " +
         domain_name(v.domain) + " " + shape_string(v.shape);
}

// An input that must hold numbers: token ids only feed `embedding` and layout ops.
const Value& Rule::numeric_input(size_t i) const {
  const Value& v = input(i);
  if (v.domain == Domain::token)
    fail(input_text(i) + " holds token ids; " + op() +
         " needs numbers (embed the ids with an embedding node first)");
  return v;
}

bool Rule::any_input_timed() const {
  for (size_t i = 0; i < node_.inputs.size(); ++i)
    if (input(i).timing == Timing::timed) return true;
  return false;
}

// Refuses parameter roles the op does not read: an unread weight is a silent bug.
void Rule::allow_params(const ParamRoles& roles) const {
  for (const auto& [role, key] : node_.params) {
    bool known = false;
    for (const char* r : roles) known = known || role == r;
    if (known) continue;
    std::string list;
    for (const char* r : roles) list += std::string(list.empty() ? "" : ", ") + r;
    fail("parameter role '" + role + "' (key '" + key + "') is not read by " + op() +
         (list.empty() ? std::string("; it takes no parameters") : "; its roles are " + list));
  }
}

// The parameter tensor of `role`, or nullptr when the role is absent and optional.
const Tensor* Rule::param(const std::string& role, bool required) const {
  auto it = node_.params.find(role);
  if (it == node_.params.end()) {
    if (required) fail(std::string(op()) + " needs parameter role '" + role + "'");
    return nullptr;
  }
  auto found = graph_.params.find(it->second);
  if (found == graph_.params.end())
    fail("parameter '" + it->second + "' (role '" + role +
         "') is not in the graph's params; load it or fix the key");
  return &found->second;
}

std::string Rule::param_text(const std::string& role) const {
  const std::string& key = node_.params.at(role);
  return role + " '" + key + "' " + shape_string(graph_.params.at(key).shape);
}

void Rule::require_attr(const std::string& key, const char* type) const {
  if (!node_.attrs.has(key))
    fail(std::string(op()) + " needs attribute '" + key + "' (" + type + ")");
}
int64_t Rule::int_attr(const std::string& key) const {
  require_attr(key, "int");
  return node_.attrs.get_int(key);
}
double Rule::float_attr(const std::string& key) const {
  require_attr(key, "float");
  return finite(key, node_.attrs.get_float(key));
}
bool Rule::bool_attr(const std::string& key) const {
  require_attr(key, "bool");
  return node_.attrs.get_bool(key);
}
const std::vector<int64_t>& Rule::ints_attr(const std::string& key) const {
  require_attr(key, "int list");
  return node_.attrs.get_ints(key);
}
double Rule::float_attr_or(const std::string& key, double fallback) const {
  return finite(key, node_.attrs.get_float(key, fallback));
}

int64_t Rule::int_at_least(const std::string& key, int64_t minimum) const {
  const int64_t v = int_attr(key);
  if (v < minimum)
    fail("attribute '" + key + "' must be >= " + num(minimum) + ", got " + num(v));
  return v;
}
double Rule::positive_float(const std::string& key) const {
  const double v = float_attr(key);
  if (!(v > 0)) fail("attribute '" + key + "' must be > 0, got " + num_real(v));
  return v;
}

// `axis` in [-rank, rank), made non-negative.
int64_t Rule::axis(const std::string& key, size_t rank) const {
  const int64_t a = int_attr(key);
  const auto r = static_cast<int64_t>(rank);
  if (a < -r || a >= r)
    fail("attribute '" + key + "' = " + num(a) + " is outside [" + num(-r) + ", " + num(r) +
         ") for an input of rank " + num(r));
  return a < 0 ? a + r : a;
}

double Rule::finite(const std::string& key, double v) {
  if (!std::isfinite(v)) fail("attribute '" + key + "' must be finite, got " + num_real(v));
  return v;
}

namespace {

void expect_rank(const Rule& r, size_t i, size_t rank, const char* layout) {
  const Value& v = r.input(i);
  if (v.shape.size() != rank)
    fail(r.input_text(i) + " must be " + layout + " (rank " + num(static_cast<int64_t>(rank)) +
         ")");
}

void expect_min_rank(const Rule& r, size_t i, size_t rank) {
  if (r.input(i).shape.size() < rank)
    fail(r.input_text(i) + " must have at least " + num(static_cast<int64_t>(rank)) + " axis");
}

// A role's tensor must be exactly `shape`.
void expect_param_shape(const Rule& r, const std::string& role, const Shape& shape,
                        const std::string& why) {
  const Tensor* t = r.param(role, false);
  if (t && t->shape != shape)
    fail("parameter " + r.param_text(role) + " must be " + shape_string(shape) + " (" + why +
         ")");
}

// Mask inputs of key_mask / wta_topk: a 0/1 vector over the keys.
void expect_key_mask(const Rule& r, size_t i, int64_t keys) {
  const Value& m = r.input(i);
  if (m.domain != Domain::spike && m.domain != Domain::real)
    fail(r.input_text(i) + " is the key mask: it must be a 0/1 vector in the spike or real domain");
  if (m.shape != Shape{keys})
    fail(r.input_text(i) + " is the key mask: it must be [" + num(keys) +
         "], one entry per key of the scores");
}

InferredValue same_as(const Value& x, Domain domain) {
  InferredValue out;
  out.shape = x.shape;
  out.domain = domain;
  out.unit = domain == Domain::count ? x.unit : 1.0;
  return out;
}

// The `heads` attribute, checked to divide `channels`.
int64_t heads_dividing(const Rule& r, int64_t channels, size_t input) {
  const int64_t h = r.int_at_least("heads", 1);
  if (channels % h != 0)
    fail("attribute 'heads' = " + num(h) + " does not divide the " + num(channels) +
         " channels of " + r.input_text(input));
  return h;
}

// A product of two attention operands: sums of products of events are integer counts, in the
// product of the operands' units times a positive factor; anything else is real.
InferredValue event_product(Shape shape, const Value& a, const Value& b, double factor) {
  InferredValue out;
  out.shape = std::move(shape);
  if (is_event_domain(a.domain) && is_event_domain(b.domain) && factor > 0) {
    out.domain = Domain::count;
    out.unit = event_unit(a) * event_unit(b) * factor;
  }
  return out;
}

}  // namespace

InferredValue infer_input(const Rule& r) {
  const Graph& graph = r.graph();
  if (r.node().outputs.size() != 1)
    fail("an input node declares exactly one value; create it with add_input");
  const ValueId id = r.node().outputs[0];
  if (id < 0 || static_cast<size_t>(id) >= graph.values.size())
    fail("output refers to value %" + num(id) + ", which does not exist");
  const Value& v = graph.value(id);
  for (int64_t d : v.shape)
    if (d < 1) fail("input value '" + v.name + "' has shape " + shape_string(v.shape) +
                    "; every axis must be >= 1");
  if (v.domain == Domain::count && !(v.unit > 0 && std::isfinite(v.unit)))
    fail("input value '" + v.name + "' is a count with unit " + num_real(v.unit) +
         "; the unit must be finite and > 0");
  return {v.shape, v.domain, v.timing, v.domain == Domain::count ? v.unit : 1.0};
}

InferredValue infer_constant(const Rule& r) {
  InferredValue out;
  out.shape = r.param("value", true)->shape;
  const Node& n = r.node();
  // A timed constant (a compile-time folded spike train) stores its T arrays on a leading axis.
  if (n.attrs.get_bool("timed", false)) {
    if (out.shape.empty() || out.shape[0] != r.timesteps())
      fail("a timed constant's parameter " + r.param_text("value") +
           " must have a leading axis of T = " + num(r.timesteps()) +
           " (one array per timestep); fix the parameter or remove attribute 'timed'");
    out.shape.erase(out.shape.begin());
  }
  if (n.attrs.has("domain")) {
    const std::string& d = n.attrs.get_string("domain");
    if (d == "spike") out.domain = Domain::spike;
    else if (d == "count") out.domain = Domain::count;
    else if (d == "real") out.domain = Domain::real;
    else if (d == "token") out.domain = Domain::token;
    else fail("attribute 'domain' = \"" + d + "\" is not one of spike, count, real, token");
  }
  if (n.attrs.has("unit")) {
    if (out.domain != Domain::count)
      fail("attribute 'unit' applies to the count domain only; remove it or set domain=\"count\"");
    out.unit = r.positive_float("unit");
  }
  return out;
}

InferredValue infer_conv2d(const Rule& r) {
  const Value& x = r.numeric_input(0);
  expect_rank(r, 0, 3, "[Ci, H, W]");
  const Tensor& w = *r.param("weight", true);
  if (w.shape.size() != 4)
    fail("parameter " + r.param_text("weight") + " must be 4-D [Co, Ci/groups, kh, kw]");
  const int64_t stride = r.int_at_least("stride", 1);
  const int64_t padding = r.int_at_least("padding", 0);
  const int64_t groups = r.node().attrs.get_int("groups", 1);
  if (groups < 1) fail("attribute 'groups' must be >= 1, got " + num(groups));
  const int64_t ci = x.shape[0], co = w.shape[0], kh = w.shape[2], kw = w.shape[3];
  if (ci % groups != 0)
    fail(r.input_text(0) + " has " + num(ci) + " channels, not divisible by groups = " +
         num(groups));
  if (co < 1 || co % groups != 0)
    fail("parameter " + r.param_text("weight") + " has " + num(co) +
         " output channels, not a positive multiple of groups = " + num(groups));
  if (w.shape[1] != ci / groups)
    fail("parameter " + r.param_text("weight") + " expects " + num(w.shape[1]) +
         " input channels per group, but " + r.input_text(0) + " with groups = " + num(groups) +
         " gives " + num(ci / groups) + "; fix the weight's second axis or groups");
  if (kh < 1 || kw < 1) fail("parameter " + r.param_text("weight") + " has an empty kernel");
  expect_param_shape(r, "bias", {co}, "one bias per output channel");
  if (r.node().attrs.has("pad_value")) {
    const std::vector<double>& pad = r.node().attrs.get_floats("pad_value");
    if (static_cast<int64_t>(pad.size()) != ci)
      fail("attribute 'pad_value' has " + num(static_cast<int64_t>(pad.size())) +
           " entries; it needs one per input channel (" + num(ci) + ")");
    for (double p : pad)
      if (!std::isfinite(p)) fail("attribute 'pad_value' has a non-finite entry");
  }
  // The padded sizes are computed only when they fit int64 (a value's dimensions are at most
  // 2^53, a padding attribute anything).
  if (padding > (INT64_MAX - std::max(x.shape[1], x.shape[2])) / 2)
    fail("attribute 'padding' = " + num(padding) + " pads " + r.input_text(0) +
         " beyond 2^63 elements a side");
  const int64_t h = x.shape[1] + 2 * padding, wd = x.shape[2] + 2 * padding;
  if (h < kh || wd < kw)
    fail("the " + num(kh) + "x" + num(kw) + " kernel is larger than " + r.input_text(0) +
         " padded by " + num(padding));
  InferredValue out;
  out.shape = {co, (h - kh) / stride + 1, (wd - kw) / stride + 1};
  return out;
}

InferredValue infer_linear(const Rule& r) {
  const Value& x = r.numeric_input(0);
  expect_min_rank(r, 0, 1);
  const Tensor& w = *r.param("weight", true);
  if (w.shape.size() != 2) fail("parameter " + r.param_text("weight") + " must be [out, in]");
  if (w.shape[1] != x.shape.back())
    fail("parameter " + r.param_text("weight") + " takes " + num(w.shape[1]) +
         " input features but " + r.input_text(0) + " has " + num(x.shape.back()) +
         " on its last axis");
  expect_param_shape(r, "bias", {w.shape[0]}, "one bias per output feature");
  InferredValue out;
  out.shape = x.shape;
  out.shape.back() = w.shape[0];
  return out;
}

InferredValue infer_batchnorm(const Rule& r) {
  const Value& x = r.numeric_input(0);
  expect_min_rank(r, 0, 1);
  const int64_t axis = r.axis("axis", x.shape.size());
  r.positive_float("eps");
  const int64_t c = x.shape[static_cast<size_t>(axis)];
  for (const char* role : {"weight", "bias", "running_mean", "running_var"}) {
    r.param(role, true);
    expect_param_shape(r, role, {c},
                       "the input has " + num(c) + " channels on axis " + num(axis));
  }
  return same_as(x, Domain::real);
}

InferredValue infer_normalize(const Rule& r) {
  const Value& x = r.numeric_input(0);
  expect_min_rank(r, 0, 1);
  const int64_t axis = r.axis("axis", x.shape.size());
  const int64_t c = x.shape[static_cast<size_t>(axis)];
  for (const char* key : {"mean", "std"}) {
    r.require_attr(key, "float list");
    const std::vector<double>& values = r.node().attrs.get_floats(key);
    if (static_cast<int64_t>(values.size()) != c)
      fail("attribute '" + std::string(key) + "' has " +
           num(static_cast<int64_t>(values.size())) + " entries; it needs one per channel (" +
           num(c) + " on axis " + num(axis) + " of " + r.input_text(0) + ")");
    for (double v : values)
      if (!std::isfinite(v) || (key == std::string("std") && !(v > 0)))
        fail("attribute '" + std::string(key) + "' has the entry " + num_real(v) +
             "; entries must be finite" + (key == std::string("std") ? " and > 0" : ""));
  }
  return same_as(x, Domain::real);
}

namespace {

// layernorm (weight, bias) and rmsnorm (weight) over the last axis.
InferredValue infer_norm(const Rule& r, bool with_bias) {
  const Value& x = r.numeric_input(0);
  expect_min_rank(r, 0, 1);
  r.positive_float("eps");
  const Shape c{x.shape.back()};
  r.param("weight", true);
  expect_param_shape(r, "weight", c, "one per element of the last axis");
  if (with_bias) {
    r.param("bias", true);
    expect_param_shape(r, "bias", c, "one per element of the last axis");
  }
  return same_as(x, Domain::real);
}

}  // namespace

InferredValue infer_layernorm(const Rule& r) { return infer_norm(r, true); }
InferredValue infer_rmsnorm(const Rule& r) { return infer_norm(r, false); }

InferredValue infer_embedding(const Rule& r) {
  const Value& ids = r.input(0);
  if (ids.domain != Domain::token)
    fail(r.input_text(0) + " must be token ids (token domain)");
  expect_rank(r, 0, 1, "[N]");
  const Tensor& w = *r.param("weight", true);
  if (w.shape.size() != 2) fail("parameter " + r.param_text("weight") + " must be [V, d]");
  InferredValue out;
  out.shape = {ids.shape[0], w.shape[1]};
  return out;
}

InferredValue infer_orthogonal(const Rule& r) {
  const Value& x = r.numeric_input(0);
  expect_min_rank(r, 0, 1);
  r.bool_attr("transpose");
  r.bool_attr("msign");
  const int64_t n = x.shape.back();
  const Tensor& m = *r.param("matrix", true);
  const bool square = m.shape.size() == 2 && m.shape[0] == n && m.shape[1] == n;
  const bool blocks = m.shape.size() == 3 && m.shape[0] >= 1 && m.shape[1] == m.shape[2] &&
                      m.shape[0] * m.shape[1] == n;
  if (!square && !blocks)
    fail("parameter " + r.param_text("matrix") + " must be [" + num(n) + ", " + num(n) +
         "] or block-diagonal [B, " + num(n) + "/B, " + num(n) + "/B] for " + r.input_text(0));
  return same_as(x, Domain::real);
}

InferredValue infer_lif(const Rule& r) {
  const Value& x = r.numeric_input(0);
  r.positive_float("tau");
  r.bool_attr("decay_input");
  r.positive_float("v_threshold");
  if (r.node().attrs.has("v_reset")) r.float_attr("v_reset");
  if (r.node().attrs.has("gain")) r.positive_float("gain");
  return same_as(x, Domain::spike);
}

InferredValue infer_multispike(const Rule& r) {
  const Value& x = r.numeric_input(0);
  const int64_t d = r.int_at_least("D", 1);
  if (r.node().attrs.has("gain")) r.positive_float("gain");
  // The value is n / norm; SDT-V3 uses norm = D, its classifier head norm = 1.
  const double norm = r.node().attrs.has("norm") ? r.positive_float("norm")
                                                 : static_cast<double>(d);
  InferredValue out = same_as(x, Domain::count);
  out.unit = 1.0 / norm;
  return out;
}

InferredValue infer_add(const Rule& r) {
  const Value& a = r.numeric_input(0);
  const Value& b = r.numeric_input(1);
  if (a.shape != b.shape)
    fail("operands differ in shape: " + r.input_text(0) + " vs " + r.input_text(1));
  return same_as(a, Domain::real);
}

InferredValue infer_scale(const Rule& r) {
  const Value& x = r.numeric_input(0);
  const double factor = r.float_attr_or("factor", 1.0);
  const bool per_channel = r.param("scale", false) != nullptr;
  if (per_channel) {
    expect_min_rank(r, 0, 1);
    expect_param_shape(r, "scale", {x.shape.back()}, "one per element of the last axis");
  }
  // A positive scalar keeps events events: the count just gets a larger unit.
  if (is_event_domain(x.domain) && !per_channel && factor > 0) {
    InferredValue out = same_as(x, Domain::count);
    out.unit = event_unit(x) * factor;
    return out;
  }
  return same_as(x, Domain::real);
}

InferredValue infer_concat(const Rule& r) {
  const Value& first = r.input(0);
  expect_min_rank(r, 0, 1);
  const auto axis = static_cast<size_t>(r.axis("axis", first.shape.size()));
  InferredValue out = same_as(first, first.domain);
  out.shape[axis] = 0;
  bool shared = true;
  for (size_t i = 0; i < r.node().inputs.size(); ++i) {
    const Value& v = r.input(i);
    if ((v.domain == Domain::token) != (first.domain == Domain::token))
      fail("cannot concatenate token ids with numbers: " + r.input_text(0) + " vs " +
           r.input_text(i));
    bool fits = v.shape.size() == first.shape.size();
    for (size_t a = 0; fits && a < v.shape.size(); ++a)
      fits = a == axis || v.shape[a] == first.shape[a];
    if (!fits)
      fail(r.input_text(i) + " does not match " + r.input_text(0) + " outside axis " +
           num(static_cast<int64_t>(axis)));
    out.shape[axis] += v.shape[axis];
    shared = shared && v.domain == first.domain &&
             (v.domain != Domain::count || v.unit == first.unit);
  }
  if (!shared) {
    out.domain = Domain::real;
    out.unit = 1.0;
  }
  return out;
}

InferredValue infer_slice(const Rule& r) {
  const Value& x = r.input(0);
  expect_min_rank(r, 0, 1);
  const auto axis = static_cast<size_t>(r.axis("axis", x.shape.size()));
  const int64_t start = r.int_at_least("start", 0);
  const int64_t length = r.int_at_least("length", 1);
  // length > size - start rather than start + length > size: the sum of two attributes could
  // overflow.
  if (length > x.shape[axis] - start)
    fail("slice [" + num(start) + ", " +
         (start > INT64_MAX - length ? std::string("beyond 2^63") : num(start + length)) +
         ") is outside axis " +
         num(static_cast<int64_t>(axis)) + " of " + r.input_text(0) + " (size " +
         num(x.shape[axis]) + ")");
  InferredValue out = same_as(x, x.domain);
  out.shape[axis] = length;
  return out;
}

InferredValue infer_reshape(const Rule& r) {
  const Value& x = r.input(0);
  const std::vector<int64_t>& shape = r.ints_attr("shape");
  for (int64_t d : shape)
    if (d < 1) fail("attribute 'shape' " + shape_string(shape) + " has an axis < 1");
  // The attribute's element count, multiplied only while it stays within the input's (which
  // fits int64): a larger product cannot match, and computing it could overflow.
  const int64_t elements = numel(x.shape);
  int64_t count = 1;
  for (int64_t d : shape) {
    if (count > elements / d)
      fail("attribute 'shape' " + shape_string(shape) + " has more elements than " +
           r.input_text(0) + " (" + num(elements) + ")");
    count *= d;
  }
  if (count != elements)
    fail("attribute 'shape' " + shape_string(shape) + " has " + num(count) +
         " elements but " + r.input_text(0) + " has " + num(elements));
  InferredValue out = same_as(x, x.domain);
  out.shape = shape;
  return out;
}

InferredValue infer_transpose(const Rule& r) {
  const Value& x = r.input(0);
  const std::vector<int64_t>& perm = r.ints_attr("perm");
  std::vector<int64_t> sorted = perm;
  std::sort(sorted.begin(), sorted.end());
  bool valid = perm.size() == x.shape.size();
  for (size_t i = 0; valid && i < sorted.size(); ++i) valid = sorted[i] == static_cast<int64_t>(i);
  if (!valid)
    fail("attribute 'perm' " + shape_string(perm) + " is not a permutation of the " +
         num(static_cast<int64_t>(x.shape.size())) + " axes of " + r.input_text(0));
  InferredValue out = same_as(x, x.domain);
  for (size_t i = 0; i < perm.size(); ++i) out.shape[i] = x.shape[static_cast<size_t>(perm[i])];
  return out;
}

InferredValue infer_qk_matmul(const Rule& r) {
  const Value& q = r.numeric_input(0);
  const Value& k = r.numeric_input(1);
  expect_rank(r, 0, 2, "[Nq, heads*c]");
  expect_rank(r, 1, 2, "[Nk, heads*c]");
  if (q.shape[1] != k.shape[1])
    fail("queries and keys differ in channels: " + r.input_text(0) + " vs " + r.input_text(1));
  const int64_t h = heads_dividing(r, q.shape[1], 0);
  return event_product({h, q.shape[0], k.shape[0]}, q, k, 1.0);
}

InferredValue infer_sv_matmul(const Rule& r) {
  const Value& s = r.numeric_input(0);
  const Value& v = r.numeric_input(1);
  expect_rank(r, 0, 3, "[heads, Nq, Nk]");
  expect_rank(r, 1, 2, "[Nk, heads*c]");
  const int64_t h = heads_dividing(r, v.shape[1], 1);
  if (s.shape[0] != h)
    fail(r.input_text(0) + " has " + num(s.shape[0]) + " heads but attribute 'heads' = " +
         num(h));
  if (s.shape[2] != v.shape[0])
    fail("scores and values differ in keys: " + r.input_text(0) + " has " + num(s.shape[2]) +
         ", " + r.input_text(1) + " has " + num(v.shape[0]));
  return event_product({s.shape[1], v.shape[1]}, s, v, r.float_attr_or("factor", 1.0));
}

// [Nk, h ck] keys, [Nk, h cv] values and an optional [Nk] key mask -> [ck, h cv].
InferredValue infer_kv_matmul(const Rule& r) {
  const Value& k = r.numeric_input(0);
  const Value& v = r.numeric_input(1);
  expect_rank(r, 0, 2, "[Nk, heads*ck]");
  expect_rank(r, 1, 2, "[Nk, heads*cv]");
  if (k.shape[0] != v.shape[0])
    fail("keys and values differ in keys: " + r.input_text(0) + " vs " + r.input_text(1));
  const int64_t h = heads_dividing(r, k.shape[1], 0);
  heads_dividing(r, v.shape[1], 1);
  if (r.node().inputs.size() == 3) expect_key_mask(r, 2, k.shape[0]);
  return event_product({k.shape[1] / h, v.shape[1]}, k, v, 1.0);
}

// [Nq, h ck] queries times [ck, h cv] key-values per head -> [Nq, h cv].
InferredValue infer_q_kv_matmul(const Rule& r) {
  const Value& q = r.numeric_input(0);
  const Value& kv = r.numeric_input(1);
  expect_rank(r, 0, 2, "[Nq, heads*ck]");
  expect_rank(r, 1, 2, "[ck, heads*cv]");
  const int64_t h = heads_dividing(r, q.shape[1], 0);
  heads_dividing(r, kv.shape[1], 1);
  if (q.shape[1] / h != kv.shape[0])
    fail("queries and key-values differ in channels per head: " + r.input_text(0) + " has " +
         num(q.shape[1] / h) + ", " + r.input_text(1) + " has " + num(kv.shape[0]) + " rows");
  return event_product({q.shape[0], kv.shape[1]}, q, kv, r.float_attr_or("factor", 1.0));
}

InferredValue infer_key_mask(const Rule& r) {
  const Value& scores = r.numeric_input(0);
  expect_rank(r, 0, 3, "[heads, Nq, Nk]");
  expect_key_mask(r, 1, scores.shape[2]);
  return same_as(scores, scores.domain);
}

InferredValue infer_wta_topk(const Rule& r) {
  const Value& scores = r.numeric_input(0);
  expect_rank(r, 0, 3, "[heads, Nq, Nk]");
  if (r.node().inputs.size() == 2) expect_key_mask(r, 1, scores.shape[2]);
  r.int_at_least("k", 1);
  return same_as(scores, Domain::spike);
}

InferredValue infer_mean_t(const Rule& r) {
  const Value& x = r.numeric_input(0);
  if (x.timing != Timing::timed)
    fail(r.input_text(0) + " is fixed, so it is its own mean over time; remove the mean_t");
  return same_as(x, Domain::real);
}

InferredValue infer_mean_axis(const Rule& r) {
  const Value& x = r.numeric_input(0);
  expect_min_rank(r, 0, 1);
  const int64_t axis = r.axis("axis", x.shape.size());
  InferredValue out = same_as(x, Domain::real);
  out.shape.erase(out.shape.begin() + axis);
  return out;
}

InferredValue infer_elementwise_real(const Rule& r) {
  return same_as(r.numeric_input(0), Domain::real);
}

}  // namespace ir

namespace ir {
namespace {

// A per-neuron parameter of `role`: the output's per-step shape, finite numbers.
const Tensor* neuron_param(const Rule& r, const std::string& role, bool required,
                           const Shape& shape) {
  const Tensor* t = r.param(role, required);
  if (!t) return nullptr;
  expect_param_shape(r, role, shape, "one per neuron; broadcast a scalar to the neuron shape");
  for (double v : t->data)
    if (!std::isfinite(v)) fail("parameter " + r.param_text(role) + " holds " + num_real(v));
  return t;
}

// A parameter a non-spiking cuba_lif would not read: refused, an unread parameter is a bug.
void refuse_unless_spiking(const Rule& r, bool spiking, const std::string& role) {
  if (!spiking && r.node().params.count(role))
    fail("parameter " + r.param_text(role) + " is read only by a spiking cuba_lif "
         "(attribute spiking = true)");
}

// alpha in [0, 1] (float form) or its code in [0, 2^decay_bits] (fixed-point form).
void expect_decays(const Rule& r, const Tensor* alpha, const std::string& role, bool fixed,
                   int64_t decay_bits) {
  if (!alpha) return;
  const double top = fixed ? std::ldexp(1.0, static_cast<int>(decay_bits)) : 1.0;
  for (double a : alpha->data)
    if (!(a >= 0 && a <= top) || (fixed && a != std::floor(a)))
      fail("parameter " + r.param_text(role) + " holds " + num_real(a) + "; a decay must be " +
           (fixed ? "an integer code in [0, 2^decay_bits]" : std::string("in [0, 1]")));
}

}  // namespace

InferredValue infer_cuba_lif(const Rule& r) {
  const Value& x = r.numeric_input(0);
  const bool spiking = r.bool_attr("spiking");
  const bool fixed = r.node().attrs.get_bool("fixed_point", false);
  int64_t decay_bits = 12;
  if (r.node().attrs.has("decay_bits")) {
    decay_bits = r.int_at_least("decay_bits", 1);
    if (decay_bits > 30) fail("attribute 'decay_bits' must be <= 30, got " + num(decay_bits));
  }
  expect_decays(r, neuron_param(r, "alpha_mem", true, x.shape), "alpha_mem", fixed, decay_bits);
  expect_decays(r, neuron_param(r, "alpha_syn", false, x.shape), "alpha_syn", fixed, decay_bits);
  neuron_param(r, "bias", false, x.shape);
  for (const char* role : {"v_threshold", "v_reset", "recurrent_weight"})
    refuse_unless_spiking(r, spiking, role);
  neuron_param(r, "v_threshold", spiking, x.shape);
  neuron_param(r, "v_reset", false, x.shape);
  const int64_t n = numel(x.shape);
  expect_param_shape(r, "recurrent_weight", {n, n},
                     "[target, source] over the " + num(n) + " neurons of the output");
  return same_as(x, spiking ? Domain::spike : Domain::real);
}

InferredValue infer_delay(const Rule& r) {
  const Value& x = r.numeric_input(0);
  const Tensor* steps = r.param("steps", true);
  expect_param_shape(r, "steps", x.shape, "one delay per element of the input");
  for (double d : steps->data)
    if (!(d >= 1) || d != std::floor(d) || d > 0x1p53)
      fail("parameter " + r.param_text("steps") + " holds " + num_real(d) +
           "; a delay is a whole number of timesteps, at least 1");
  return same_as(x, x.domain);
}

}  // namespace ir
