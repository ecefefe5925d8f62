// decode::graph of runtime/program_decode.h: values, nodes and the parameters from their segments.
#include <algorithm>
#include <exception>
#include <map>
#include <set>
#include <string>

#include "ir/kernels/parallel.h"
#include "runtime/binary_layout.h"
#include "runtime/checksum.h"
#include "runtime/program_check.h"
#include "runtime/program_decode.h"
#include "runtime/schema_enums.h"
#include "runtime/tensor_storage.h"

namespace runtime::decode {
namespace {

std::string num(uint64_t v) { return std::to_string(v); }

ir::AttrValue attr_value(const fbs::Attr& a, const std::string& where) {
  const auto kind = enum_value<int, fbs::AttrKind>(a.kind(), where);
  const auto missing = [&](const char* what) {
    return ir::Error(where + " is of kind " + fbs::EnumNameAttrKind(a.kind()) + " but holds no " +
                     what);
  };
  switch (kind) {
    case 0: return a.bool_value();
    case 1: return a.int_value();
    case 2: return a.float_value();
    case 3:
      if (!a.string_value()) throw missing("string");
      return a.string_value()->str();
    case 4:
      if (!a.ints_value()) throw missing("list");
      return list(a.ints_value(), where);
    default:
      if (!a.floats_value()) throw missing("list");
      return list(a.floats_value(), where);
  }
}

ir::Node node_of(const fbs::Node& n, size_t index) {
  ir::Node node;
  node.name = text(n.name());
  const std::string where = "node " + num(index) + " '" + node.name + "'";
  const std::string op = text(n.op());
  const std::optional<ir::Op> known = ir::op_from_name(op);
  if (!known)
    throw ir::Error(where + " has op '" + op + "', which this build of neurotile does not know; "
                    "the binary comes from a newer compiler or is corrupt");
  node.op = *known;
  node.inputs = list(n.inputs(), where + " inputs");
  node.outputs = list(n.outputs(), where + " outputs");
  node.module = text(n.module_());
  if (n.attrs())
    for (const fbs::Attr* a : *n.attrs()) {
      const std::string key = text(a->key());
      if (node.attrs.has(key))
        throw ir::Error(where + " has attribute '" + key + "' twice");
      node.attrs.set(key, attr_value(*a, where + " attribute '" + key + "'"));
    }
  if (n.params())
    for (const fbs::ParamRef* p : *n.params()) {
      const std::string role = text(p->role());
      if (!node.params.emplace(role, text(p->key())).second)
        throw ir::Error(where + " has parameter role '" + role + "' twice");
    }
  return node;
}

ir::Value value_of(const fbs::Value& v, size_t id) {
  ir::Value value;
  value.name = text(v.name());
  const std::string where = "value " + num(id) + " '" + value.name + "'";
  value.shape = list(v.shape(), where + " shape");
  value.domain = enum_value<ir::Domain>(v.domain(), where + " domain");
  value.timing = enum_value<ir::Timing>(v.timing(), where + " timing");
  value.unit = v.unit();
  value.producer_node = v.producer_node();
  return value;
}

// What the segment table says, checked against the file: every segment inside the file after
// the flatbuffer, 64-byte aligned, its size count x dtype size, in order without overlap.
// Returns the byte where the last segment ends.
uint64_t check_segments(const flatbuffers::Vector<const fbs::Segment*>& segments,
                        const std::vector<std::string>& owner, const FileView& file) {
  const uint64_t file_bytes = file.bytes.size();
  uint64_t end_of_previous = file.segments_begin;
  uint64_t last_end = file.flatbuffer_end;
  for (uint32_t i = 0; i < segments.size(); ++i) {
    const fbs::Segment& s = *segments.Get(i);
    const std::string where =
        "segment " + num(i) + (owner[i].empty() ? "" : " (param '" + owner[i] + "')");
    const auto dtype = enum_value<ir::DType>(s.dtype(), where + " dtype");
    const auto element_bytes = static_cast<uint64_t>(ir::dtype_bytes(dtype));
    if (s.element_count() > UINT64_MAX / element_bytes ||
        s.size_bytes() != s.element_count() * element_bytes)
      throw ir::Error(where + " is " + num(s.size_bytes()) + " bytes for " +
                      num(s.element_count()) + " " + ir::dtype_name(dtype) + " elements of " +
                      num(element_bytes) + " bytes each");
    if (s.offset() % kSegmentAlignment != 0)
      throw ir::Error(where + " starts at byte " + num(s.offset()) + ", which is not a multiple "
                      "of " + num(kSegmentAlignment));
    if (s.offset() < file.segments_begin)
      throw ir::Error(where + " starts at byte " + num(s.offset()) + ", inside the header and "
                      "flatbuffer (segments start at byte " + num(file.segments_begin) + ")");
    if (s.offset() > file_bytes || s.size_bytes() > file_bytes - s.offset())
      throw ir::Error(where + " ends at byte " +
                      (s.offset() > UINT64_MAX - s.size_bytes()
                           ? std::string("beyond 2^64")
                           : num(s.offset() + s.size_bytes())) +
                      " past the end of the file (" + num(file_bytes) +
                      " bytes): the file is truncated");
    if (s.offset() < end_of_previous)
      throw ir::Error(where + " starts at byte " + num(s.offset()) + ", before segment " +
                      num(i - 1) + " ends (byte " + num(end_of_previous) +
                      "): segments lie in file order without overlap");
    end_of_previous = last_end = s.offset() + s.size_bytes();
  }
  return last_end;
}

// The bytes of a segment that check_segments found inside the file.
std::string_view segment_bytes(const FileView& file, const fbs::Segment& s) {
  return file.bytes.substr(static_cast<size_t>(s.offset()), static_cast<size_t>(s.size_bytes()));
}

// The keys of the parameters that may stay stored: the weight of a fixed-point conv2d or linear
// node that no other node or role reads.
std::set<std::string> synaptic_weight_keys(const fbs::Graph& g) {
  std::map<std::string, int> uses;
  std::set<std::string> weights;
  if (!g.nodes()) return weights;
  for (const fbs::Node* n : *g.nodes()) {
    if (!n->params()) continue;
    const std::string op = text(n->op());
    bool fixed_point = false;
    if (n->attrs())
      for (const fbs::Attr* a : *n->attrs())
        if (text(a->key()) == "fixed_point" && a->kind() == fbs::AttrKind::bool_value)
          fixed_point = a->bool_value();
    for (const fbs::ParamRef* r : *n->params()) {
      const std::string key = text(r->key());
      ++uses[key];
      if (fixed_point && (op == "conv2d" || op == "linear") && text(r->role()) == "weight")
        weights.insert(key);
    }
  }
  std::set<std::string> keys;
  for (const std::string& key : weights)
    if (uses[key] == 1) keys.insert(key);
  return keys;
}

void read_params(const fbs::Graph& g, const fbs::Program& program, const FileView& file,
                 ir::Graph& graph, std::map<std::string, StoredTensor>* stored) {
  const flatbuffers::Vector<const fbs::Segment*>* segments =
      structs(program.segments(), "the segment table");
  const uint32_t segment_count = segments ? segments->size() : 0;
  std::vector<std::string> owner(segment_count);
  const auto* params = g.params();
  const uint32_t param_count = params ? params->size() : 0;
  for (uint32_t p = 0; p < param_count; ++p) {
    const fbs::Param& param = *params->Get(p);
    const std::string key = text(param.key());
    if (param.segment() >= segment_count)
      throw ir::Error("param '" + key + "' is in segment " + num(param.segment()) +
                      ", but the file has " + num(segment_count) + " segments");
    std::string& slot = owner[param.segment()];
    if (!slot.empty())
      throw ir::Error("params '" + slot + "' and '" + key + "' share segment " +
                      num(param.segment()) + "; each param has its own");
    slot = key.empty() ? std::string("?") : key;
  }
  const uint64_t end = segments ? check_segments(*segments, owner, file) : file.flatbuffer_end;
  if (end != file.bytes.size())
    throw ir::Error("the file is " + num(file.bytes.size()) + " bytes, but its contents end at "
                    "byte " + num(end) + ": " + num(file.bytes.size() - end) +
                    " trailing bytes; the file was appended to or is not one binary");
  for (uint32_t i = 0; i < segment_count; ++i)
    if (owner[i].empty())
      throw ir::Error("segment " + num(i) + " belongs to no param");
  // The segments' checksums, on the worker threads: each task hashes four segments of similar
  // size side by side (runtime/checksum.h), the largest first; hashing the file's bytes is most
  // of a load's work. check_segments has put every segment inside the file.
  std::vector<uint64_t> checksums(segment_count);
  std::vector<uint32_t> by_size(segment_count);
  double bytes = 0;
  for (uint32_t i = 0; i < segment_count; ++i) {
    by_size[i] = i;
    bytes += static_cast<double>(segments->Get(i)->size_bytes());
  }
  std::stable_sort(by_size.begin(), by_size.end(), [&](uint32_t a, uint32_t b) {
    return segments->Get(a)->size_bytes() > segments->Get(b)->size_bytes();
  });
  const auto lanes = static_cast<int64_t>(kFnvLanes);
  ir::kernels::parallel_tasks(
      (static_cast<int64_t>(segment_count) + lanes - 1) / lanes, bytes,
      ir::kernels::parallel_workers(), [&](int64_t task, int) {
        const auto first = static_cast<size_t>(task * lanes);
        const size_t n = std::min<size_t>(kFnvLanes, segment_count - first);
        std::string_view pieces[kFnvLanes];
        uint64_t sums[kFnvLanes];
        for (size_t k = 0; k < n; ++k)
          pieces[k] = segment_bytes(file, *segments->Get(by_size[first + k]));
        fnv1a64_each(pieces, n, sums);
        for (size_t k = 0; k < n; ++k) checksums[by_size[first + k]] = sums[k];
      });
  // Every segment's metadata and checksum before any decoding, so a damaged file fails fast.
  std::vector<ir::Tensor> tensors(param_count);
  for (uint32_t p = 0; p < param_count; ++p) {
    const fbs::Param& param = *params->Get(p);
    const std::string key = text(param.key());
    const fbs::Segment& s = *segments->Get(param.segment());
    const std::string where = "param '" + key + "' (segment " + num(param.segment()) + ")";
    ir::Tensor& t = tensors[p];
    t.shape = list(param.shape(), where + " shape");
    t.dtype = enum_value<ir::DType>(param.dtype(), where + " dtype");
    const int64_t count = checked_numel(t.shape);
    if (count < 0)
      throw ir::Error(where + " has shape " + ir::shape_string(t.shape) +
                      ": dimensions must be non-negative with at most 2^53 elements in all");
    if (static_cast<int>(s.dtype()) != static_cast<int>(t.dtype) ||
        s.element_count() != static_cast<uint64_t>(count))
      throw ir::Error(where + " is a " + ir::dtype_name(t.dtype) + " tensor of shape " +
                      ir::shape_string(t.shape) + " (" + num(static_cast<uint64_t>(count)) +
                      " elements), but its segment holds " + num(s.element_count()) + " " +
                      fbs::EnumNameDType(s.dtype()) + " elements");
    const uint64_t checksum = checksums[param.segment()];
    if (checksum != s.checksum())
      throw ir::Error(where + ", bytes " + num(s.offset()) + " to " +
                      num(s.offset() + s.size_bytes()) + ": checksum " + num(checksum) +
                      " differs from the recorded " + num(s.checksum()) + "; the file is corrupt");
  }
  const std::set<std::string> keep = stored ? synaptic_weight_keys(g) : std::set<std::string>();
  // The params decoded into doubles, on the worker threads (each its own params); a decoding
  // error is raised below, in param order, as a one-by-one decode would.
  std::vector<uint8_t> kept(param_count, 0);
  for (uint32_t p = 0; p < param_count; ++p)
    kept[p] = keep.count(text(params->Get(p)->key())) && is_storable_integer(tensors[p].dtype);
  std::vector<std::exception_ptr> failed(param_count);
  ir::kernels::parallel_tasks(static_cast<int64_t>(param_count), bytes,
                              ir::kernels::parallel_workers(), [&](int64_t i, int) {
                                const auto p = static_cast<uint32_t>(i);
                                if (kept[p]) return;
                                const fbs::Param& param = *params->Get(p);
                                const fbs::Segment& s = *segments->Get(param.segment());
                                try {
                                  tensors[p].data =
                                      decode_elements(segment_bytes(file, s), tensors[p].dtype,
                                                      s.element_count(), text(param.key()));
                                } catch (...) {
                                  failed[p] = std::current_exception();
                                }
                              });
  for (uint32_t p = 0; p < param_count; ++p) {
    const fbs::Param& param = *params->Get(p);
    const std::string key = text(param.key());
    const fbs::Segment& s = *segments->Get(param.segment());
    ir::Tensor& t = tensors[p];
    if (graph.params.count(key) || (stored && stored->count(key)))
      throw ir::Error("param '" + key + "' appears twice");
    if (kept[p]) {
      stored->emplace(key, StoredTensor{std::move(t.shape), t.dtype, segment_bytes(file, s)});
      continue;
    }
    if (failed[p]) std::rethrow_exception(failed[p]);
    graph.params.emplace(key, std::move(t));
  }
}

}  // namespace

ir::Graph graph(const fbs::Program& program, const FileView& file,
                std::map<std::string, StoredTensor>* stored) {
  const fbs::Graph* g = program.graph();
  if (!g) throw ir::Error("the flatbuffer holds no graph table");
  ir::Graph graph;
  graph.model = text(g->model());
  graph.timesteps = g->timesteps();
  read_params(*g, program, file, graph, stored);  // first: the frame checks fail fastest
  if (g->values())
    for (uint32_t id = 0; id < g->values()->size(); ++id)
      graph.values.push_back(value_of(*g->values()->Get(id), id));
  if (g->nodes())
    for (uint32_t n = 0; n < g->nodes()->size(); ++n)
      graph.nodes.push_back(node_of(*g->nodes()->Get(n), n));
  graph.inputs = list(g->inputs(), "the graph inputs");
  graph.outputs = list(g->outputs(), "the graph outputs");
  return graph;
}

}  // namespace runtime::decode
