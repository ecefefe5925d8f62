// What the binary tests share: the tiny VLA in fixed-point form, a hardware profile with a
// distinct value in every field, a hand-made core map consistent with a graph (a layer per
// node, fan-in slices, a board two chips wide, XY multicast routes), a small fixed-point graph,
// a graph holding a parameter of every dtype, and functions to patch a binary's flatbuffer in
// place and compare programs field by field.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "ir/graph.h"
#include "ir/interpreter.h"
#include "runtime/core_map.h"
#include "runtime/hardware_profile.h"
#include "runtime/program.h"
#include "runtime/schema/neurotile_generated.h"
#include "tests/tiny_model.h"

namespace binary_testing {

namespace fbs = ::neurotile::schema;

// tiny in fixed-point form and one observation of it (tests/tiny_model.h).
using tiny_model::tiny_fixed_graph;
using tiny_model::tiny_observation;
// A 4 x 3 mesh per chip, 16 chips at most, every other field off its default.
runtime::HardwareProfile test_profile();
// The core map of `graph` on `profile` described above, at most `slices_per_chip` slices on a
// chip (0: as many as it has tiles), placed in row-major order.
mapping::CoreMap hand_made_map(const ir::Graph& graph, const runtime::HardwareProfile& profile,
                               int32_t slices_per_chip = 0);
// emit_binary of the three above (made once).
const std::string& tiny_binary();

// A small fixed-point graph (state -> linear -> lif -> linear -> lif -> linear, quantized),
// its map with 3 slices a chip (so routes cross chips) and its binary: small enough to corrupt
// at every byte.
const ir::Graph& small_fixed_graph();
mapping::CoreMap small_map();
const std::string& small_binary();

// A graph of one input and one constant per dtype (f16, bf16, f32, f64, u8, i8, i32, i64) with
// values at the edges of each dtype's range, and its empty map on test_profile().
const ir::Graph& every_dtype_graph();
mapping::CoreMap empty_map(const runtime::HardwareProfile& profile);
const std::string& every_dtype_binary();

// The flatbuffer of `file` copied to an aligned buffer, and where its objects sit in the file.
class FlatbufferView {
 public:
  explicit FlatbufferView(const std::string& file);
  const fbs::Program& root() const { return *fbs::GetProgram(data()); }
  // The file offset of `p`, which points into this view's copy.
  size_t file_offset(const void* p) const;

 private:
  const uint8_t* data() const { return reinterpret_cast<const uint8_t*>(copy_.data()); }
  std::vector<uint64_t> copy_;
};

// Writes `bytes` little-endian at file offset `at`.
void patch(std::string& file, size_t at, uint64_t value, int bytes);
// Recomputes the header's flatbuffer checksum, so a patched flatbuffer passes the frame checks
// and reaches the verifier and the semantic checks.
void reseal(std::string& file);

// `good` with its flatbuffer rebuilt from these objects by the generated builder API, without
// the emitter's checks: the segments stay as they are. Every field is written, so scalar changes
// keep the flatbuffer's size; a change that alters it is a test error.
std::string rebuild_flatbuffer(const std::string& good, const ir::Graph& graph,
                               const runtime::HardwareProfile& profile, const mapping::CoreMap& map,
                               const std::vector<runtime::Binding>& inputs,
                               const std::vector<runtime::Binding>& outputs,
                               const std::vector<runtime::ScheduleStep>& schedule);

// The message of the ir::Error that load_program_bytes throws on `file`, or "" when it loads.
std::string load_error(std::string_view file);

// Field-by-field equality with gtest failures naming the field; doubles compare bit for bit.
void expect_graph_equal(const ir::Graph& want, const ir::Graph& got);
void expect_profile_equal(const runtime::HardwareProfile& want, const runtime::HardwareProfile& got);
void expect_map_equal(const mapping::CoreMap& want, const mapping::CoreMap& got);

}  // namespace binary_testing
