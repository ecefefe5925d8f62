// Codegen (docs/architecture.md): the fixed-point graph, the hardware profile and the
// core map -> a neurotile binary (.ntb). docs/binary-format.md describes the file;
// runtime::load_program reads it back.
#pragma once

#include <string>
#include <vector>

#include "compiler/codegen/program_tables.h"

#include "ir/graph.h"
#include "runtime/core_map.h"
#include "runtime/hardware_profile.h"

namespace codegen {

// The bytes of the binary holding `fixed_graph` (the output of passes::quantize), `profile`
// and `map`, with the input/output bindings and the schedule derived from them: a 32-byte header,
// the flatbuffer, then one 64-byte aligned segment per parameter in key order, each in its
// dtype's storage. Deterministic: the same inputs give the same bytes. Refuses (ir::Error
// naming the element and the rule) a graph the IR verifier refuses or that is not in fixed-point
// form, a profile or map that runtime/program_check.h refuses, a parameter element its dtype
// cannot hold exactly, and a program whose flatbuffer would exceed 2 GiB or whose file would
// not fit in memory.
std::string emit_binary(const ir::Graph& fixed_graph, const runtime::HardwareProfile& profile,
                        const mapping::CoreMap& map);

// emit_binary for a caller that has checked the graph (ir::verify,
// runtime::check_fixed_point_attributes) and the map (runtime::check_core_map) itself and changed
// neither since. The compile driver's codegen stage calls it: its quantize and route stages
// verified exactly these, and the loader checks the emitted binary again, so a compile verifies
// its graph and its map once each before the loader does instead of twice. The cheap checks stay:
// the graph's references (runtime::check_graph_references, no element read) and the profile
// (runtime::check_hardware_profile).
std::string emit_checked_binary(const ir::Graph& fixed_graph,
                                const runtime::HardwareProfile& profile,
                                const mapping::CoreMap& map);

// The parameter segments of a binary of `fixed_graph`, encoded once: each segment's plan
// (offset from the start of the segment area, size, count, checksum, dtype) and the area's bytes.
// They do not depend on the profile or the map, so one graph emitted with several maps (compare's
// strategies) needs them encoded only once. Throws what emit_binary throws for a parameter its
// dtype cannot hold.
struct EncodedParameters {
  std::vector<SegmentPlan> plan;
  std::string area;
};
EncodedParameters encode_parameters(const ir::Graph& fixed_graph);

// emit_checked_binary with the parameters already encoded by encode_parameters(fixed_graph): the
// same bytes, the segment area copied instead of encoded. ir::Error when `parameters` does not
// have one segment per parameter of the graph.
std::string emit_checked_binary(const ir::Graph& fixed_graph,
                                const runtime::HardwareProfile& profile,
                                const mapping::CoreMap& map, const EncodedParameters& parameters);

// emit_binary written to `path` atomically (ir/atomic_file.h): the file appears whole or
// not at all. Throws ir::Error naming the file when it cannot be written.
void write_binary(const std::string& path, const ir::Graph& fixed_graph,
                  const runtime::HardwareProfile& profile, const mapping::CoreMap& map);

}  // namespace codegen
