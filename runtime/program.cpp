#include "runtime/program.h"

#include <cstring>
#include <map>

#include "ir/error.h"
#include "ir/verifier.h"
#include "runtime/binary_layout.h"
#include "runtime/checksum.h"
#include "runtime/program_check.h"
#include "runtime/program_decode.h"
#include "runtime/tensor_storage.h"

namespace runtime {
namespace {

namespace fbs = ::neurotile::schema;

std::string num(uint64_t v) { return std::to_string(v); }

// The header checks; returns the header of a file whose flatbuffer lies inside it intact.
BinaryHeader check_header(std::string_view bytes) {
  if (bytes.size() < kHeaderBytes)
    throw ir::Error("the file is " + num(bytes.size()) + " bytes, shorter than the " +
                    num(kHeaderBytes) + "-byte header: it is truncated or not a neurotile binary");
  if (std::memcmp(bytes.data(), kBinaryMagic, sizeof kBinaryMagic) != 0)
    throw ir::Error("the file does not start with the magic 'NTBF': it is not a neurotile binary "
                    "(.ntb); write one with `neurotile compile`");
  const BinaryHeader header = decode_header(bytes);
  if (header.format_version != kBinaryFormatVersion)
    throw ir::Error("the file has format version " + num(header.format_version) +
                    ", but this build reads version " + num(kBinaryFormatVersion) +
                    " only; compile the model again with this neurotile");
  if (header.reserved != 0)
    throw ir::Error("header bytes 24 to 32 are reserved and must be zero; the file is corrupt "
                    "or from a newer format");
  if (header.flatbuffer_bytes < 8 || header.flatbuffer_bytes > kMaxFlatbufferBytes)
    throw ir::Error("the header gives the flatbuffer " + num(header.flatbuffer_bytes) +
                    " bytes; a flatbuffer has 8 bytes to 2 GiB");
  if (header.flatbuffer_bytes > bytes.size() - kHeaderBytes)
    throw ir::Error("the flatbuffer ends at byte " + num(kHeaderBytes + header.flatbuffer_bytes) +
                    " past the end of the file (" + num(bytes.size()) +
                    " bytes): the file is truncated");
  const uint64_t checksum =
      fnv1a64(bytes.substr(kHeaderBytes, static_cast<size_t>(header.flatbuffer_bytes)));
  if (checksum != header.flatbuffer_checksum)
    throw ir::Error("the flatbuffer (bytes " + num(kHeaderBytes) + " to " +
                    num(kHeaderBytes + header.flatbuffer_bytes) + ") has checksum " +
                    num(checksum) + ", but the header records " + num(header.flatbuffer_checksum) +
                    ": the file is corrupt");
  return header;
}

// The root table of a flatbuffer that passes flatbuffers' Verifier with the "NTB1" identifier.
// `aligned` holds a copy of the flatbuffer on an 8-byte boundary, as flatbuffers reads it.
const fbs::Program& verified_root(const std::vector<uint64_t>& aligned, uint64_t size) {
  const auto* data = reinterpret_cast<const uint8_t*>(aligned.data());
  if (!flatbuffers::BufferHasIdentifier(data, kFlatbufferIdentifier))
    throw ir::Error("the flatbuffer's identifier is '" +
                    std::string(flatbuffers::GetBufferIdentifier(data), 4) + "', not '" +
                    kFlatbufferIdentifier + "': it holds something other than a neurotile program");
  // A table takes at least 4 bytes, so size / 4 tables bounds any valid buffer.
  flatbuffers::Verifier verifier(data, static_cast<size_t>(size), 64,
                                 static_cast<flatbuffers::uoffset_t>(size / 4 + 16));
  if (!fbs::VerifyProgramBuffer(verifier))
    throw ir::Error("the flatbuffer (" + num(size) + " bytes) fails flatbuffers verification: "
                    "an offset, size or string inside it is out of bounds; the file is corrupt");
  return *fbs::GetProgram(data);
}

// check_graph_references and the IR verifier on the decoded graph.
void check_graph(const ir::Graph& g) {
  check_graph_references(g);
  try {
    ir::verify(g);
  } catch (const ir::Error& e) {
    throw ir::Error(std::string("the decoded graph fails the IR verifier: ") + e.what());
  }
}

// check_graph on a program whose synaptic weights stayed stored. Of a conv2d or linear weight
// the checks read only its shape (shape inference), besides its element count and finiteness,
// which the segment checks and the integer dtype already guarantee; so the graph is checked with
// stand-ins: one zero tensor per distinct stored shape, the stored keys' readers pointing at it.
// On a failure the weights are decoded and the graph checked as it is, so the error is the one a
// full load gives.
void check_graph_with_stand_ins(Program& p) {
  ir::Graph v;
  v.model = p.graph.model;
  v.timesteps = p.graph.timesteps;
  v.values = p.graph.values;
  v.nodes = p.graph.nodes;
  v.inputs = p.graph.inputs;
  v.outputs = p.graph.outputs;
  std::map<std::string, std::string> stand_in;  // stored key -> stand-in key
  std::map<std::string, ir::Tensor> stand_ins;
  for (const auto& [key, t] : p.stored_weights) {
    const std::string name = "stored weight " + ir::shape_string(t.shape) + " " +
                             ir::dtype_name(t.dtype);
    stand_in[key] = name;
    if (!stand_ins.count(name))
      stand_ins[name] = ir::make_tensor(t.shape, 0.0, t.dtype);
  }
  for (ir::Node& n : v.nodes)
    for (auto& [role, key] : n.params) {
      auto it = stand_in.find(key);
      if (it != stand_in.end()) key = it->second;
    }
  v.params = std::move(p.graph.params);
  const auto restore = [&] {
    for (const auto& [name, t] : stand_ins) v.params.erase(name);
    p.graph.params = std::move(v.params);
  };
  for (auto& [name, t] : stand_ins) v.params.emplace(name, std::move(t));
  try {
    check_graph(v);
  } catch (const ir::Error&) {
    restore();
    decode_stored_weights(p);
    check_graph(p.graph);
    throw;
  }
  restore();
}

Program decode_and_check(std::string_view bytes, bool keep_stored) {
  const BinaryHeader header = check_header(bytes);
  std::vector<uint64_t> aligned(static_cast<size_t>((header.flatbuffer_bytes + 7) / 8));
  std::memcpy(aligned.data(), bytes.data() + kHeaderBytes,
              static_cast<size_t>(header.flatbuffer_bytes));
  const fbs::Program& root = verified_root(aligned, header.flatbuffer_bytes);
  if (root.format_version() != header.format_version)
    throw ir::Error("the flatbuffer says format version " + num(root.format_version()) +
                    " but the header says " + num(header.format_version) + "; the file is corrupt");
  decode::FileView file{bytes, kHeaderBytes + header.flatbuffer_bytes,
                        segments_start(header.flatbuffer_bytes)};
  Program p;
  p.format_version = root.format_version();
  p.graph = decode::graph(root, file, keep_stored ? &p.stored_weights : nullptr);
  p.profile = decode::hardware_profile(root.profile());
  p.map = decode::core_map(root.map());
  p.inputs = decode::bindings(root.inputs(), "input");
  p.outputs = decode::bindings(root.outputs(), "output");
  p.schedule = decode::schedule(root.schedule());
  if (p.stored_weights.empty()) check_graph(p.graph);
  else check_graph_with_stand_ins(p);
  check_fixed_point_attributes(p.graph);
  check_hardware_profile(p.profile);
  check_core_map(p.map, p.graph, p.profile);
  check_bindings(p.inputs, p.outputs, p.graph);
  check_schedule(p.schedule, p.map);
  return p;
}

}  // namespace

std::vector<ScheduleStep> schedule_of(const mapping::CoreMap& map) {
  std::vector<ScheduleStep> steps;
  for (size_t l = 0; l < map.layers.size(); ++l)
    steps.push_back({static_cast<int32_t>(l), map.layers[l].executions});
  return steps;
}

void decode_stored_weights(Program& program) {
  for (auto& [key, stored] : program.stored_weights) {
    ir::Tensor t;
    t.shape = stored.shape;
    t.dtype = stored.dtype;
    t.data = decode_elements(stored.bytes, stored.dtype, static_cast<uint64_t>(stored.numel()), key);
    program.graph.params[key] = std::move(t);
  }
  program.stored_weights.clear();
  program.image.reset();
}

Program load_program(const std::string& path, const LoadOptions& options) {
  auto image = std::make_shared<const BinaryImage>(path);
  Program p;
  try {
    p = decode_and_check(image->bytes(), options.keep_synaptic_weights_stored);
  } catch (const ir::Error& e) {
    throw ir::Error(path + ": " + e.what());
  }
  if (!p.stored_weights.empty()) p.image = std::move(image);
  return p;
}

Program load_program_bytes(std::string_view bytes, const std::string& origin,
                           const LoadOptions& options) {
  try {
    return decode_and_check(bytes, options.keep_synaptic_weights_stored);
  } catch (const ir::Error& e) {
    throw ir::Error(origin + ": " + e.what());
  }
}

}  // namespace runtime
