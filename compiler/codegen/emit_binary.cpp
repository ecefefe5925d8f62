#include "compiler/codegen/emit_binary.h"

#include <cstring>
#include <functional>
#include <utility>

#include "compiler/codegen/flatbuffer_bound.h"
#include "compiler/codegen/program_tables.h"
#include "ir/atomic_file.h"
#include "ir/error.h"
#include "ir/verifier.h"
#include "runtime/binary_layout.h"
#include "runtime/checksum.h"
#include "runtime/program_check.h"
#include "runtime/tensor_storage.h"

namespace codegen {
namespace {

std::string num(uint64_t v) { return std::to_string(v); }

// The inputs as the loader will check them, so that every written binary loads.
void check_inputs(const ir::Graph& graph, const runtime::HardwareProfile& profile,
                  const mapping::CoreMap& map) {
  runtime::check_graph_references(graph);
  ir::verify(graph);
  runtime::check_fixed_point_attributes(graph);
  runtime::check_hardware_profile(profile);
  runtime::check_core_map(map, graph, profile);
}

// Segment offsets relative to the start of the segment area, each 64-byte aligned, in key order.
// Returns the area's size.
uint64_t plan_segments(const ir::Graph& graph, std::vector<SegmentPlan>& plan) {
  const uint64_t limit = std::string().max_size() / 2;
  uint64_t cursor = 0;
  for (const auto& [key, t] : graph.params) {
    SegmentPlan s;
    s.dtype = t.dtype;
    s.element_count = t.data.size();
    s.size_bytes = s.element_count * static_cast<uint64_t>(ir::dtype_bytes(t.dtype));
    cursor = runtime::align_up(cursor, runtime::kSegmentAlignment);
    s.offset = cursor;
    if (s.size_bytes > limit - cursor)
      throw ir::Error("the parameters up to '" + key + "' take more than " + num(limit) +
                      " bytes, more than one binary file can hold in memory on this platform");
    cursor += s.size_bytes;
    plan.push_back(s);
  }
  return cursor;
}

std::string flatbuffer_bytes(const ir::Graph& graph, const runtime::HardwareProfile& profile,
                             const mapping::CoreMap& map, const std::vector<SegmentPlan>& plan) {
  flatbuffers::FlatBufferBuilder builder(1 << 16);
  build_program_table(builder, graph, profile, map, runtime::input_bindings(graph),
                      runtime::output_bindings(graph), runtime::schedule_of(map), plan);
  return std::string(reinterpret_cast<const char*>(builder.GetBufferPointer()), builder.GetSize());
}

void check_flatbuffer_bound(const ir::Graph& graph, const runtime::HardwareProfile& profile,
                            const mapping::CoreMap& map) {
  const uint64_t bound = flatbuffer_bytes_bound(graph, profile, map);
  if (bound > runtime::kMaxFlatbufferBytes)
    throw ir::Error("cannot emit the binary: its flatbuffer part (graph, map and routes, tensors "
                    "excluded) could take up to " + num(bound) + " bytes, more than the 2 GiB "
                    "flatbuffers can address; map onto fewer slices or split the model");
}

// Encodes every parameter of `graph` at its planned offset from `area` and sets its checksum.
void encode_segments(const ir::Graph& graph, char* area, std::vector<SegmentPlan>& plan) {
  size_t index = 0;
  for (const auto& [key, t] : graph.params) {
    SegmentPlan& s = plan[index++];
    char* at = area + s.offset;
    runtime::encode_elements(t, key, at);
    s.checksum = runtime::fnv1a64(std::string_view(at, static_cast<size_t>(s.size_bytes)));
  }
}

// The binary with the segment area planned by `plan` (offsets relative to the area, `area_size`
// bytes), which `fill` writes at the pointer it is given and whose checksums it sets.
std::string emit(const ir::Graph& graph, const runtime::HardwareProfile& profile,
                 const mapping::CoreMap& map, std::vector<SegmentPlan> plan, uint64_t area_size,
                 const std::function<void(char*, std::vector<SegmentPlan>&)>& fill) {
  // The flatbuffer's size does not depend on the segment figures (they are fixed-size structs),
  // so a first build with relative offsets tells where the segment area starts.
  const uint64_t fb_size = flatbuffer_bytes(graph, profile, map, plan).size();
  const uint64_t start = runtime::segments_start(fb_size);
  const uint64_t total = plan.empty() ? runtime::kHeaderBytes + fb_size : start + area_size;
  if (total > std::string().max_size() / 2)
    throw ir::Error("cannot emit the binary: it would be " + num(total) +
                    " bytes, more than this platform can hold in memory");
  std::string file(static_cast<size_t>(total), '\0');
  if (!plan.empty()) fill(file.data() + start, plan);
  for (SegmentPlan& s : plan) s.offset += start;
  const std::string fb = flatbuffer_bytes(graph, profile, map, plan);
  if (fb.size() != fb_size)
    throw ir::Error("internal error: the flatbuffer changed size from " + num(fb_size) + " to " +
                    num(fb.size()) + " bytes when its segment offsets were filled in");
  runtime::BinaryHeader header;
  header.flatbuffer_bytes = fb.size();
  header.flatbuffer_checksum = runtime::fnv1a64(fb);
  const std::string head = runtime::encode_header(header);
  std::memcpy(file.data(), head.data(), head.size());
  std::memcpy(file.data() + runtime::kHeaderBytes, fb.data(), fb.size());
  return file;
}

// The binary, its parameters encoded straight into the file.
std::string emit(const ir::Graph& graph, const runtime::HardwareProfile& profile,
                 const mapping::CoreMap& map) {
  check_flatbuffer_bound(graph, profile, map);
  std::vector<SegmentPlan> plan;
  const uint64_t area_size = plan_segments(graph, plan);
  return emit(graph, profile, map, std::move(plan), area_size,
              [&graph](char* area, std::vector<SegmentPlan>& p) { encode_segments(graph, area, p); });
}

}  // namespace

std::string emit_binary(const ir::Graph& graph, const runtime::HardwareProfile& profile,
                        const mapping::CoreMap& map) {
  try {
    check_inputs(graph, profile, map);
  } catch (const ir::Error& e) {
    throw ir::Error(std::string("cannot emit the binary: ") + e.what());
  }
  return emit(graph, profile, map);
}

namespace {

void check_references_and_profile(const ir::Graph& graph, const runtime::HardwareProfile& profile) {
  try {
    runtime::check_graph_references(graph);
    runtime::check_hardware_profile(profile);
  } catch (const ir::Error& e) {
    throw ir::Error(std::string("cannot emit the binary: ") + e.what());
  }
}

}  // namespace

std::string emit_checked_binary(const ir::Graph& graph, const runtime::HardwareProfile& profile,
                                const mapping::CoreMap& map) {
  check_references_and_profile(graph, profile);
  return emit(graph, profile, map);
}

EncodedParameters encode_parameters(const ir::Graph& graph) {
  EncodedParameters out;
  const uint64_t area_size = plan_segments(graph, out.plan);
  out.area.assign(static_cast<size_t>(area_size), '\0');
  encode_segments(graph, out.area.data(), out.plan);
  return out;
}

std::string emit_checked_binary(const ir::Graph& graph, const runtime::HardwareProfile& profile,
                                const mapping::CoreMap& map, const EncodedParameters& parameters) {
  check_references_and_profile(graph, profile);
  check_flatbuffer_bound(graph, profile, map);
  if (parameters.plan.size() != graph.params.size())
    throw ir::Error("cannot emit the binary: the encoded parameters hold " +
                    num(parameters.plan.size()) + " segments but the graph has " +
                    num(graph.params.size()) + " parameters; encode this graph's parameters");
  return emit(graph, profile, map, parameters.plan, parameters.area.size(),
              [&parameters](char* area, std::vector<SegmentPlan>& plan) {
                std::memcpy(area, parameters.area.data(), parameters.area.size());
                (void)plan;  // the checksums were set when the parameters were encoded
              });
}

void write_binary(const std::string& path, const ir::Graph& graph,
                  const runtime::HardwareProfile& profile, const mapping::CoreMap& map) {
  ir::write_file_atomically(path, emit_binary(graph, profile, map));
}

}  // namespace codegen
