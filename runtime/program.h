// A compiled program: what a neurotile binary (.ntb) holds, loaded and verified. The simulator
// and the episode driver work on a Program only, never on the compiler's objects.
// docs/binary-format.md describes the file.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "ir/graph.h"
#include "runtime/binary_image.h"
#include "runtime/binding.h"
#include "runtime/core_map.h"
#include "runtime/hardware_profile.h"
#include "runtime/stored_tensor.h"

namespace runtime {

// One entry of the execution order: a layer of the core map and how often it runs per action
// chunk (1 for a static layer, T for a timed one).
struct ScheduleStep {
  int32_t layer = 0;        // index into CoreMap::layers
  int64_t executions = 1;
  bool operator==(const ScheduleStep&) const = default;
};

struct Program {
  uint32_t format_version = 0;  // of the file it came from
  ir::Graph graph;              // fixed-point form, parameters included (but see stored_weights)
  HardwareProfile profile;
  mapping::CoreMap map;
  std::vector<Binding> inputs;   // one per graph.inputs, same order
  std::vector<Binding> outputs;  // one per graph.outputs; outputs[0] is the action chunk
  std::vector<ScheduleStep> schedule;
  // Loaded with LoadOptions::keep_synaptic_weights_stored: the weights of the fixed-point conv2d
  // and linear nodes, by parameter key, in their stored form. They are then absent from
  // graph.params; `image` holds the bytes they point into. Empty otherwise.
  std::map<std::string, StoredTensor> stored_weights;
  std::shared_ptr<const BinaryImage> image;
};

struct LoadOptions {
  // Leave the integer weights of fixed-point conv2d and linear nodes in the file's storage
  // (Program::stored_weights) instead of decoding them into graph.params as doubles: what the
  // simulator reads, at an eighth of the memory for 8-bit codes. Everything else decodes as
  // usual. A program loaded so cannot be run by the interpreter (ir::run) or re-emitted until
  // decode_stored_weights has put the weights back.
  bool keep_synaptic_weights_stored = false;
};

// Decodes every stored weight of `program` into graph.params and empties stored_weights: the
// program is then what load_program without options returns.
void decode_stored_weights(Program& program);

// Makes `program` run `timesteps` steps instead of the T it was compiled for (docs/inputs.md,
// "Timesteps"): sets graph.timesteps, every layer's executions (T for a timed layer, 1 for a
// static one, from its nodes' timing) and the schedule's. The synapses, slices and routes do not
// depend on T. Throws ir::Error as ir::set_timesteps does (a timed constant runs only at its
// compiled T).
void set_timesteps(Program& program, int64_t timesteps);

// The layers of `map` in their order, each with its executions.
std::vector<ScheduleStep> schedule_of(const mapping::CoreMap& map);

// Reads and verifies the binary at `path`: load_program_bytes on its bytes (mapped, not copied:
// runtime/binary_image.h), with the path as origin. Throws ir::Error when the file cannot be
// read. With options.keep_synaptic_weights_stored the program keeps the mapping and points its
// stored_weights into it; the checks and the errors are the same.
Program load_program(const std::string& path, const LoadOptions& options = {});

// Decodes and verifies the bytes of a binary. Checks, in order: the header (magic, a supported
// format version, the flatbuffer inside the file, its checksum), the flatbuffer (flatbuffers'
// Verifier with the "NTB1" identifier), the segments (inside the file, 64-byte aligned, in
// order without overlap, size = count x dtype size, checksums), then the decoded contents:
// every index in range, shapes against element counts, op names, the IR verifier, the core map
// against the graph and the hardware (tiles inside the mesh, chips on the board, route links
// between neighbouring routers, destinations reached), bindings and schedule. Never reads
// outside `bytes`. Every failure throws ir::Error starting with `origin` and saying what is
// wrong and where. With options.keep_synaptic_weights_stored the program's stored_weights point
// into `bytes` (its `image` stays empty), so the bytes must outlive the program; the checks and
// the errors are the same.
Program load_program_bytes(std::string_view bytes, const std::string& origin,
                           const LoadOptions& options = {});

}  // namespace runtime
