#include "tools/sweep/sweep_spec.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/core.h>

#include "compiler/mapping/partition.h"
#include "compiler/mapping/placer.h"
#include "ir/error.h"

namespace sweep {
namespace {

// A grid or sample larger than this is refused: a sweep of more points is a typing error.
constexpr int64_t kMostPoints = 1000000;
// An axis of more values than this (a range with a tiny step) is refused.
constexpr int64_t kMostAxisValues = 10000;

const std::set<std::string> kTopKeys = {"checkpoint", "model", "hw", "nir", "observation",
                                        "axes", "sample", "partition", "placement_seed"};

std::string known_keys(const std::set<std::string>& keys) {
  std::string out;
  for (const std::string& k : keys) out += (out.empty() ? "" : ", ") + k;
  return out;
}

std::string figure_keys() {
  std::string out;
  for (const runtime::ProfileField& f : runtime::profile_fields())
    if (f.kind != runtime::ProfileFieldKind::bit_widths)
      out += (out.empty() ? "" : ", ") + std::string(f.key);
  return out;
}

const runtime::ProfileField* field_of(const std::string& key) {
  for (const runtime::ProfileField& f : runtime::profile_fields())
    if (key == f.key) return &f;
  return nullptr;
}

std::string resolved(const std::string& path, const std::string& dir) {
  namespace fs = std::filesystem;
  if (path.empty() || fs::path(path).is_absolute() || dir.empty()) return path;
  return (fs::path(dir) / path).lexically_normal().string();
}

// A profile given by path (it names a file) is read relative to the spec; a name is looked up.
bool names_a_file(const std::string& hw) {
  return hw.find('/') != std::string::npos || hw.ends_with(".json");
}

bool is_count(const nlohmann::json& v) {
  return v.is_number_unsigned() || (v.is_number_integer() && v.get<int64_t>() >= 0);
}

double number_of(const nlohmann::json& v, const std::string& what) {
  if (!v.is_number())
    throw ir::Error(fmt::format("{} must be a number, not {}", what, v.dump()));
  return v.get<double>();
}

// The values of a range {"from", "to", "step" | "log_step"}.
std::vector<double> range_values(const nlohmann::json& r, const std::string& axis) {
  for (const auto& [k, v] : r.items())
    if (k != "from" && k != "to" && k != "step" && k != "log_step")
      throw ir::Error(fmt::format("axis '{}': the range has the unknown key '{}'; a range is "
                                  "{{\"from\": A, \"to\": B, \"step\": S}} or {{\"from\": A, "
                                  "\"to\": B, \"log_step\": F}}", axis, k));
  if (!r.contains("from") || !r.contains("to"))
    throw ir::Error(fmt::format("axis '{}': a range needs \"from\" and \"to\"", axis));
  const bool linear = r.contains("step"), log = r.contains("log_step");
  if (linear == log)
    throw ir::Error(fmt::format("axis '{}': a range needs exactly one of \"step\" (added) and "
                                "\"log_step\" (multiplied)", axis));
  const double from = number_of(r["from"], "axis '" + axis + "': \"from\"");
  const double to = number_of(r["to"], "axis '" + axis + "': \"to\"");
  if (to < from)
    throw ir::Error(fmt::format("axis '{}': the range from {} to {} is empty: \"to\" must be at "
                                "least \"from\"", axis, from, to));
  std::vector<double> out;
  if (linear) {
    const double step = number_of(r["step"], "axis '" + axis + "': \"step\"");
    if (!(step > 0) || !std::isfinite(step))
      throw ir::Error(fmt::format("axis '{}': \"step\" is {}; it must be a positive number",
                                  axis, step));
    for (int64_t k = 0;; ++k) {
      const double v = from + static_cast<double>(k) * step;
      if (v > to + 1e-9 * step) break;
      if (static_cast<int64_t>(out.size()) >= kMostAxisValues)
        throw ir::Error(fmt::format("axis '{}': the range has more than {} values; take a larger "
                                    "step", axis, kMostAxisValues));
      out.push_back(v);
    }
  } else {
    const double factor = number_of(r["log_step"], "axis '" + axis + "': \"log_step\"");
    if (!(factor > 1) || !std::isfinite(factor))
      throw ir::Error(fmt::format("axis '{}': \"log_step\" is {}; it must be a factor above 1 "
                                  "(each value is the one before times it)", axis, factor));
    if (!(from > 0))
      throw ir::Error(fmt::format("axis '{}': a \"log_step\" range must start above 0, not at {}",
                                  axis, from));
    for (double v = from; v <= to * (1 + 1e-12); v *= factor) {
      if (static_cast<int64_t>(out.size()) >= kMostAxisValues)
        throw ir::Error(fmt::format("axis '{}': the range has more than {} values", axis,
                                    kMostAxisValues));
      out.push_back(v);
    }
  }
  return out;
}

// An integer axis's value: integral numbers only; a range's values are rounded to the nearest.
int64_t integer_of(double v, bool from_range, const std::string& axis) {
  const double r = std::round(v);
  if (!(std::fabs(r) < 0x1.0p62))
    throw ir::Error(fmt::format("axis '{}': {} is not an integer this sweep can take", axis, v));
  if (!from_range && r != v)
    throw ir::Error(fmt::format("axis '{}': {} is not an integer", axis, v));
  return static_cast<int64_t>(r);
}

// The axis's values as given: a list, or a range's values (numbers).
std::vector<nlohmann::json> raw_values(const nlohmann::json& given, const std::string& axis,
                                       bool& from_range) {
  from_range = given.is_object();
  if (given.is_array()) {
    if (given.empty())
      throw ir::Error(fmt::format("axis '{}' has no values; give at least one", axis));
    return std::vector<nlohmann::json>(given.begin(), given.end());
  }
  if (given.is_object()) {
    std::vector<nlohmann::json> out;
    for (double v : range_values(given, axis)) out.emplace_back(v);
    return out;
  }
  throw ir::Error(fmt::format("axis '{}' must be a list of values or a range {{\"from\", \"to\", "
                              "\"step\" | \"log_step\"}}, not {}", axis, given.dump()));
}

void check_unique(const std::vector<nlohmann::json>& values, const std::string& axis) {
  for (size_t i = 0; i < values.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (values[i] == values[j])
        throw ir::Error(fmt::format("axis '{}' holds {} twice", axis, values[i].dump()));
}

Axis figure_axis(const std::string& key, const nlohmann::json& given) {
  const runtime::ProfileField* f = field_of(key);
  if (f == nullptr)
    throw ir::Error(fmt::format("axis '{}' is not a figure of a hardware profile (nor chips, "
                                "weight_bits or placer); the figures are: {}", key, figure_keys()));
  if (f->kind == runtime::ProfileFieldKind::bit_widths)
    throw ir::Error(fmt::format("axis '{}': a list of widths cannot be an axis; sweep the width "
                                "used with the axis weight_bits", key));
  Axis axis{key, AxisKind::figure, *f, {}};
  bool from_range = false;
  for (const nlohmann::json& v : raw_values(given, key, from_range)) {
    if (f->kind == runtime::ProfileFieldKind::flag) {
      if (!v.is_boolean())
        throw ir::Error(fmt::format("axis '{}': {} is not true or false", key, v.dump()));
      axis.values.push_back(v);
      continue;
    }
    const double x = number_of(v, "axis '" + key + "': each value");
    nlohmann::json value = x;
    if (f->kind == runtime::ProfileFieldKind::integer) value = integer_of(x, from_range, key);
    if (!runtime::in_range(*f, value.get<double>()))
      throw ir::Error(fmt::format("axis '{}': the value {} is outside the figure's range: it must "
                                  "be {}", key, value.dump(), runtime::allowed_values(*f)));
    // A range of an integer figure rounded: a value twice is kept once.
    if (from_range && !axis.values.empty() && axis.values.back() == value) continue;
    axis.values.push_back(value);
  }
  check_unique(axis.values, key);
  return axis;
}

Axis chips_axis(const nlohmann::json& given, const runtime::HardwareProfile& base) {
  Axis axis{"chips", AxisKind::chips, {}, {}};
  bool from_range = false;
  for (const nlohmann::json& v : raw_values(given, "chips", from_range)) {
    const int64_t n = integer_of(number_of(v, "axis 'chips': each value"), from_range, "chips");
    if (n < 0)
      throw ir::Error(fmt::format("axis 'chips': {} chips is below 0 (0: the fewest that hold "
                                  "the weights)", n));
    if (n > base.max_chips)
      throw ir::Error(fmt::format("axis 'chips': {} chips is above the '{}' profile's max_chips "
                                  "= {}", n, base.name, base.max_chips));
    axis.values.emplace_back(n);
  }
  check_unique(axis.values, "chips");
  return axis;
}

Axis weight_bits_axis(const nlohmann::json& given, const runtime::HardwareProfile& base) {
  Axis axis{"weight_bits", AxisKind::weight_bits, {}, {}};
  bool from_range = false;
  std::string allowed;
  for (int32_t b : base.allowed_weight_bits) allowed += (allowed.empty() ? "" : ", ") + std::to_string(b);
  for (const nlohmann::json& v : raw_values(given, "weight_bits", from_range)) {
    const int64_t b =
        integer_of(number_of(v, "axis 'weight_bits': each value"), from_range, "weight_bits");
    if (std::find(base.allowed_weight_bits.begin(), base.allowed_weight_bits.end(), b) ==
        base.allowed_weight_bits.end())
      throw ir::Error(fmt::format("axis 'weight_bits': {} bits is not a width the '{}' profile "
                                  "allows: it allows {}", b, base.name, allowed));
    axis.values.emplace_back(b);
  }
  check_unique(axis.values, "weight_bits");
  return axis;
}

Axis placer_axis(const nlohmann::json& given) {
  Axis axis{"placer", AxisKind::placer, {}, {}};
  if (!given.is_array())
    throw ir::Error("axis 'placer' must be a list of placer names: " +
                    mapping::placer_names_joined(", "));
  bool from_range = false;
  const std::vector<std::string> names = mapping::placer_names();
  for (const nlohmann::json& v : raw_values(given, "placer", from_range)) {
    if (!v.is_string() ||
        std::find(names.begin(), names.end(), v.get<std::string>()) == names.end())
      throw ir::Error(fmt::format("axis 'placer': {} is not a placer; the placers are: {}",
                                  v.dump(), mapping::placer_names_joined(", ")));
    axis.values.push_back(v);
  }
  check_unique(axis.values, "placer");
  return axis;
}

void parse_nir(const nlohmann::json& nir, tools::LoweringArgs& l) {
  for (const auto& [k, v] : nir.items()) {
    if (k == "dt") l.dt = number_of(v, "nir.dt");
    else if (k == "timesteps") l.timesteps = integer_of(number_of(v, "nir.timesteps"), false, "nir.timesteps");
    else if (k == "input_domain" && v.is_string()) l.input_domain = v.get<std::string>();
    else if (k == "firing_rate") l.firing_rate = number_of(v, "nir.firing_rate");
    else
      throw ir::Error("nir: unknown or mistyped key '" + k + "'; the keys are dt, timesteps, "
                      "input_domain (a string), firing_rate");
  }
}

void parse_observation(const nlohmann::json& obs, tools::ObservationArgs& o) {
  o.synthetic = true;
  for (const auto& [k, v] : obs.items()) {
    if (k == "synthetic") {
      if (!v.is_boolean() || !v.get<bool>())
        throw ir::Error("observation.synthetic must be true: a sweep simulates a synthetic "
                        "observation (simulate --synthetic --seed)");
    } else if (k == "seed") {
      if (!is_count(v))
        throw ir::Error("observation.seed must be an integer of 0 or more");
      o.seed = v.get<uint64_t>();
    } else if (k == "poisson") {
      o.poisson = number_of(v, "observation.poisson");
      o.synthetic = false;
    } else if (k == "steps") {
      o.steps = integer_of(number_of(v, "observation.steps"), false, "observation.steps");
    } else {
      throw ir::Error("observation: unknown key '" + k + "'; the keys are synthetic, seed, and "
                      "for a graph without an observation poisson and steps");
    }
  }
}

void parse_sample(const nlohmann::json& s, SweepSpec& spec) {
  if (!s.is_object() || !s.contains("kind") || !s["kind"].is_string())
    throw ir::Error("sample must be {\"kind\": \"grid\"} or {\"kind\": \"random\" | "
                    "\"latin_hypercube\", \"count\": N, \"seed\": S}");
  const std::string kind = s["kind"].get<std::string>();
  if (kind == "grid") spec.sampling = Sampling::grid;
  else if (kind == "random") spec.sampling = Sampling::random;
  else if (kind == "latin_hypercube") spec.sampling = Sampling::latin_hypercube;
  else
    throw ir::Error("sample.kind '" + kind + "' is unknown: use grid, random or latin_hypercube");
  for (const auto& [k, v] : s.items())
    if (k != "kind" && k != "count" && k != "seed")
      throw ir::Error("sample: unknown key '" + k + "'; the keys are kind, count, seed");
  if (spec.sampling == Sampling::grid) {
    if (s.contains("count") || s.contains("seed"))
      throw ir::Error("sample: a grid takes every point; count and seed are for random and "
                      "latin_hypercube");
    return;
  }
  if (!s.contains("count") || !s["count"].is_number_integer())
    throw ir::Error("sample: a " + kind + " sample needs \"count\", the number of points");
  spec.count = s["count"].get<int64_t>();
  if (spec.count < 1 || spec.count > kMostPoints)
    throw ir::Error(fmt::format("sample.count is {}; it must be in [1, {}]", spec.count,
                                kMostPoints));
  if (s.contains("seed")) {
    if (!is_count(s["seed"]))
      throw ir::Error("sample.seed must be an integer of 0 or more");
    spec.seed = s["seed"].get<uint64_t>();
  }
}

// splitmix64 (Steele, Lea and Flood 2014): a sample's random numbers, the same on every
// platform and standard library.
struct SplitMix {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double unit() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  int64_t below(int64_t n) {
    return std::min(n - 1, static_cast<int64_t>(unit() * static_cast<double>(n)));
  }
};

void json_difference(const nlohmann::json& a, const nlohmann::json& b, const std::string& path,
                     const std::string& an, const std::string& bn, std::string& out) {
  if (!out.empty() || a == b) return;
  const std::string at = path.empty() ? "the top level" : path;
  if (a.is_object() && b.is_object()) {
    std::set<std::string> keys;
    for (const auto& [k, v] : a.items()) keys.insert(k);
    for (const auto& [k, v] : b.items()) keys.insert(k);
    for (const std::string& k : keys) {
      const std::string p = path.empty() ? k : path + "." + k;
      if (!a.contains(k)) out = fmt::format("{}: absent {}, {} {}", p, an, b[k].dump(), bn);
      else if (!b.contains(k)) out = fmt::format("{}: {} {}, absent {}", p, a[k].dump(), an, bn);
      else json_difference(a[k], b[k], p, an, bn, out);
      if (!out.empty()) return;
    }
    return;
  }
  if (a.is_array() && b.is_array()) {
    for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
      json_difference(a[i], b[i], fmt::format("{}[{}]", path, i), an, bn, out);
      if (!out.empty()) return;
    }
    out = fmt::format("{}: {} values {}, {} {}", at, a.size(), an, b.size(), bn);
    return;
  }
  out = fmt::format("{}: {} {}, {} {}", at, a.dump(), an, b.dump(), bn);
}

}  // namespace

SweepSpec parse_spec(const nlohmann::json& json, const std::string& spec_dir) {
  if (!json.is_object()) throw ir::Error("a sweep spec is a JSON object (docs/design-space.md)");
  for (const auto& [k, v] : json.items())
    if (!kTopKeys.count(k))
      throw ir::Error("the spec has the unknown key '" + k + "'; the keys are " +
                      known_keys(kTopKeys));
  SweepSpec spec;
  spec.source = json;
  if (!json.contains("checkpoint") || !json["checkpoint"].is_string())
    throw ir::Error("the spec needs \"checkpoint\": a .safetensors or .pt checkpoint or a NIR "
                    "file, relative to the spec's folder");
  tools::LoweringArgs& l = spec.lowering;
  l.checkpoint = resolved(json["checkpoint"].get<std::string>(), spec_dir);
  if (!std::filesystem::exists(l.checkpoint))
    throw ir::Error("checkpoint " + l.checkpoint + " does not exist (a spec's paths are relative "
                    "to its folder)");
  if (json.contains("model")) {
    if (!json["model"].is_string()) throw ir::Error("\"model\" must be a config name or path");
    const std::string m = json["model"].get<std::string>();
    l.model = names_a_file(m) ? resolved(m, spec_dir) : m;
  }
  if (json.contains("hw")) {
    if (!json["hw"].is_string())
      throw ir::Error("\"hw\" must be a profile name in models/hw or a path");
    const std::string hw = json["hw"].get<std::string>();
    l.hw = names_a_file(hw) ? resolved(hw, spec_dir) : hw;
  }
  spec.base = runtime::load_hardware_profile(l.hw);
  if (json.contains("nir")) parse_nir(json["nir"], l);
  spec.observation.synthetic = true;
  if (json.contains("observation")) parse_observation(json["observation"], spec.observation);
  if (json.contains("partition")) {
    if (!json["partition"].is_string())
      throw ir::Error("\"partition\" must be balanced or memory");
    spec.partition = json["partition"].get<std::string>();
    (void)mapping::fold_allocation_named(spec.partition, "partition");
  }
  if (json.contains("placement_seed")) {
    if (!is_count(json["placement_seed"]))
      throw ir::Error("\"placement_seed\" must be an integer of 0 or more");
    spec.placement_seed = json["placement_seed"].get<uint64_t>();
  }
  if (json.contains("axes")) {
    if (!json["axes"].is_object())
      throw ir::Error("\"axes\" must be an object: {\"figure key\": [values] | {range}, ...}");
    for (const auto& [key, given] : json["axes"].items()) {
      if (key == "chips") spec.axes.push_back(chips_axis(given, spec.base));
      else if (key == "weight_bits") spec.axes.push_back(weight_bits_axis(given, spec.base));
      else if (key == "placer") spec.axes.push_back(placer_axis(given));
      else spec.axes.push_back(figure_axis(key, given));
    }
  }
  if (json.contains("sample")) parse_sample(json["sample"], spec);
  if (spec.sampling == Sampling::grid) {
    int64_t total = 1;
    for (const Axis& a : spec.axes) {
      total *= static_cast<int64_t>(a.values.size());
      if (total > kMostPoints)
        throw ir::Error(fmt::format("the grid has more than {} points; sample it (\"sample\": "
                                    "{{\"kind\": \"latin_hypercube\", \"count\": N}})",
                                    kMostPoints));
    }
  }
  return spec;
}

SweepSpec load_spec(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ir::Error("cannot read the sweep spec " + path);
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw ir::Error("the sweep spec " + path + " is not JSON: " + e.what());
  }
  try {
    return parse_spec(json, std::filesystem::path(path).parent_path().string());
  } catch (const ir::Error& e) {
    throw ir::Error("sweep spec " + path + ": " + e.what());
  }
}

std::vector<PointCoords> sweep_points(const SweepSpec& spec) {
  const size_t n_axes = spec.axes.size();
  std::vector<PointCoords> points;
  if (spec.sampling == Sampling::grid) {
    int64_t total = 1;
    for (const Axis& a : spec.axes) total *= static_cast<int64_t>(a.values.size());
    for (int64_t i = 0; i < total; ++i) {
      PointCoords p(n_axes);
      int64_t rest = i;
      for (size_t k = n_axes; k-- > 0;) {
        const int64_t size = static_cast<int64_t>(spec.axes[k].values.size());
        p[k] = rest % size;
        rest /= size;
      }
      points.push_back(std::move(p));
    }
    return points;
  }
  SplitMix rng{spec.seed};
  points.assign(static_cast<size_t>(spec.count), PointCoords(n_axes));
  const int64_t n = spec.count;
  for (size_t k = 0; k < n_axes; ++k) {
    const int64_t size = static_cast<int64_t>(spec.axes[k].values.size());
    if (spec.sampling == Sampling::random) {
      for (int64_t i = 0; i < n; ++i) points[static_cast<size_t>(i)][k] = rng.below(size);
      continue;
    }
    // Latin hypercube (McKay, Beckman and Conover 1979): the unit interval cut into n strata,
    // each point in its own stratum of every axis (a shuffled order), at a random place in it;
    // the place maps onto the axis's values, so each value is taken n / size times, +-1.
    std::vector<int64_t> strata(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) strata[static_cast<size_t>(i)] = i;
    for (int64_t i = n - 1; i > 0; --i)
      std::swap(strata[static_cast<size_t>(i)], strata[static_cast<size_t>(rng.below(i + 1))]);
    for (int64_t i = 0; i < n; ++i) {
      const double u =
          (static_cast<double>(strata[static_cast<size_t>(i)]) + rng.unit()) / static_cast<double>(n);
      points[static_cast<size_t>(i)][k] =
          std::min(size - 1, static_cast<int64_t>(u * static_cast<double>(size)));
    }
  }
  return points;
}

nlohmann::json point_values(const SweepSpec& spec, const PointCoords& point) {
  nlohmann::json out = nlohmann::json::object();
  for (size_t k = 0; k < spec.axes.size(); ++k)
    out[spec.axes[k].key] = spec.axes[k].values[static_cast<size_t>(point[k])];
  return out;
}

std::string first_difference(const nlohmann::json& a, const nlohmann::json& b,
                             const std::string& a_name, const std::string& b_name) {
  std::string out;
  json_difference(a, b, "", a_name, b_name, out);
  return out;
}

}  // namespace sweep
