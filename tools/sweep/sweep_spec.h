// A design-space sweep's spec (docs/design-space.md): the model to compile, the base hardware
// profile, the observation simulated, and the axes varied (profile figures by their key in a
// profile file, chip budgets, weight widths, placers), swept as the full grid or as a seeded
// random or Latin-hypercube sample. Everything about the spec is checked here, before any point
// runs: an unknown figure (the known ones listed), a value outside its figure's range, an empty
// axis, a zero sample size, a non-positive step, an unknown placer.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "runtime/hardware_profile.h"
#include "runtime/hardware_profile_fields.h"
#include "tools/lowering.h"
#include "tools/observation_input.h"

namespace sweep {

// What an axis varies: a figure of the profile, the chips mapped onto (compile --chips; 0 the
// fewest that hold the weights), the quantization width (compile --weight-bits) or the placer
// (compile --strategy).
enum class AxisKind { figure, chips, weight_bits, placer };

struct Axis {
  std::string key;                      // "energy.hop_pj", "chips", "weight_bits", "placer"
  AxisKind kind = AxisKind::figure;
  runtime::ProfileField field{};        // a figure's row of the field table
  std::vector<nlohmann::json> values;   // expanded from a list or a range, in order
};

enum class Sampling { grid, random, latin_hypercube };

struct SweepSpec {
  nlohmann::json source;       // the spec as given; its dump() is the canonical text
  tools::LoweringArgs lowering;  // the checkpoint (resolved against the spec's folder), model, hw
  tools::ObservationArgs observation;
  runtime::HardwareProfile base;  // the base profile, loaded
  std::string partition = "balanced";  // compile --partition
  uint64_t placement_seed = 1;         // compile --seed
  std::vector<Axis> axes;      // in the order of their keys
  Sampling sampling = Sampling::grid;
  int64_t count = 0;           // a sample's size
  uint64_t seed = 0;           // a sample's seed
};

// The spec of `json`, paths resolved against `spec_dir`. Throws ir::Error naming the key, the
// limit and the fix for every bad entry.
SweepSpec parse_spec(const nlohmann::json& json, const std::string& spec_dir);
// The spec file at `path` (JSON), parsed.
SweepSpec load_spec(const std::string& path);

// A point: one value index per axis, in the order of spec.axes.
using PointCoords = std::vector<int64_t>;

// Every point of the sweep, by index: the grid in mixed radix (the first axis slowest), or the
// sample, the same for the same seed.
std::vector<PointCoords> sweep_points(const SweepSpec& spec);

// {"axis key": value} of a point.
nlohmann::json point_values(const SweepSpec& spec, const PointCoords& point);

// Where `a` and `b` first differ, as "axes.mesh_width[1]: 8 here, 4 there" (labels `a_name`,
// `b_name`); "" when they are equal.
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b,
                             const std::string& a_name, const std::string& b_name);

}  // namespace sweep
