// The safetensors container: an 8-byte little-endian header length N, N bytes of JSON header
// {key: {"dtype", "shape", "data_offsets": [begin, end]}, "__metadata__": {str: str}}, then the
// tensors' bytes, back to back. Nothing from the file is trusted before it is checked, and no
// allocation is sized from the file before that size is checked against the file's own size.
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <cstring>
#include <fstream>
#include <future>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/safetensors_element_codec.h"
#include "ir/atomic_file.h"
#include "ir/error.h"
#include "ir/kernels/parallel.h"

namespace frontend {
namespace {

using nlohmann::json;

// The reference implementation refuses headers above 100 MB; 100 MiB is as generous and keeps the
// header read bounded even when the length field is garbage.
constexpr uint64_t kMaxHeaderBytes = uint64_t{100} << 20;
// Tensor data is converted through a buffer of this size, so reading needs no more than the
// resulting doubles plus this much.
constexpr uint64_t kChunkBytes = uint64_t{1} << 20;

const char* const kDamagedHint =
    "; the file is damaged or not a safetensors file - re-export it (models/torch/export.py)";

struct TensorLayout {
  std::string key;
  ir::DType dtype = ir::DType::f32;
  ir::Shape shape;
  uint64_t begin = 0;  // byte offsets into the data section
  uint64_t end = 0;
};

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw ir::Error("cannot read safetensors file '" + path + "': " + what);
}

uint64_t load_u64_le(const unsigned char* bytes) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | bytes[i];
  return v;
}

// A JSON number that is a non-negative integer fitting int64, else nothing. nlohmann stores every
// non-negative integer literal as unsigned, negative ones as signed, and 2.0 as a float.
std::optional<uint64_t> as_count(const json& j) {
  if (!j.is_number_unsigned()) return std::nullopt;
  const auto v = j.get<uint64_t>();
  if (v > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) return std::nullopt;
  return v;
}

TensorLayout parse_tensor_entry(const std::string& path, const std::string& key, const json& entry) {
  const std::string where = "tensor '" + key + "'";
  if (!entry.is_object())
    fail(path, where + ": header entry is " + entry.dump() + ", expected an object with dtype, "
                        "shape and data_offsets" + kDamagedHint);
  for (const char* field : {"dtype", "shape", "data_offsets"})
    if (!entry.contains(field)) fail(path, where + ": header entry has no \"" + field + "\"" + kDamagedHint);

  TensorLayout layout;
  layout.key = key;
  const json& dtype = entry["dtype"];
  if (!dtype.is_string())
    fail(path, where + ": dtype " + dtype.dump() + " is not a string" + kDamagedHint);
  const std::optional<ir::DType> parsed = dtype_from_safetensors_name(dtype.get<std::string>());
  if (!parsed)
    fail(path, where + " has dtype '" + dtype.get<std::string>() +
                   "', which neurotile does not read; supported: F32, F16, BF16, F64, I8, U8, I32, "
                   "I64 - convert the tensor (e.g. to F32) before exporting");
  layout.dtype = *parsed;

  const json& shape = entry["shape"];
  if (!shape.is_array())
    fail(path, where + ": shape " + shape.dump() + " is not a list" + kDamagedHint);
  for (const json& dim : shape) {
    const std::optional<uint64_t> d = as_count(dim);
    if (!d)
      fail(path, where + ": shape " + shape.dump() +
                     " must be a list of non-negative integers" + kDamagedHint);
    layout.shape.push_back(static_cast<int64_t>(*d));
  }

  const json& offsets = entry["data_offsets"];
  std::optional<uint64_t> begin, end;
  if (offsets.is_array() && offsets.size() == 2) {
    begin = as_count(offsets[0]);
    end = as_count(offsets[1]);
  }
  if (!begin || !end || *begin > *end)
    fail(path, where + ": data_offsets " + offsets.dump() +
                   " must be [begin, end] with 0 <= begin <= end" + kDamagedHint);
  layout.begin = *begin;
  layout.end = *end;

  // numel x element size, checked for overflow: a forged shape must not wrap around to match.
  uint64_t bytes = static_cast<uint64_t>(ir::dtype_bytes(layout.dtype));
  for (int64_t d : layout.shape)
    if (__builtin_mul_overflow(bytes, static_cast<uint64_t>(d), &bytes))
      fail(path, where + ": shape " + ir::shape_string(layout.shape) + " is too large" + kDamagedHint);
  if (layout.end - layout.begin != bytes)
    fail(path, fmt::format("{}: shape {} of dtype {} needs {} bytes, but data_offsets [{}, {}] hold "
                           "{}{}",
                           where, ir::shape_string(layout.shape), ir::dtype_name(layout.dtype),
                           bytes, layout.begin, layout.end, layout.end - layout.begin,
                           kDamagedHint));
  return layout;
}

// The parsed header: tensor layouts sorted by their position in the data section.
struct Header {
  std::vector<TensorLayout> tensors;
  std::map<std::string, std::string> metadata;
};

Header parse_header(const std::string& path, const std::string& text) {
  // Duplicate keys would silently shadow each other in the parsed object; catch them on the way.
  std::set<std::string> seen;
  std::string duplicate;
  const json::parser_callback_t note_duplicates = [&](int depth, json::parse_event_t event,
                                                      json& parsed) {
    if (depth == 1 && event == json::parse_event_t::key && duplicate.empty() &&
        !seen.insert(parsed.get<std::string>()).second)
      duplicate = parsed.get<std::string>();
    return true;
  };
  json root;
  try {
    root = json::parse(text, note_duplicates);
  } catch (const json::exception& e) {
    fail(path, std::string("the header is not valid JSON (") + e.what() + ")" + kDamagedHint);
  }
  if (!root.is_object())
    fail(path, std::string("the header is JSON but not an object {...}") + kDamagedHint);
  if (!duplicate.empty())
    fail(path, "the header names '" + duplicate + "' twice" + kDamagedHint);

  Header header;
  for (const auto& [key, value] : root.items()) {
    if (key == "__metadata__") {
      if (value.is_null()) continue;  // the reference reader accepts null for "no metadata"
      if (!value.is_object())
        fail(path, "\"__metadata__\" is " + value.dump() + ", expected an object of strings" +
                       kDamagedHint);
      for (const auto& [name, text_value] : value.items()) {
        if (!text_value.is_string())
          fail(path, "metadata '" + name + "' is " + text_value.dump() +
                         "; safetensors metadata values must be strings" + kDamagedHint);
        header.metadata[name] = text_value.get<std::string>();
      }
      continue;
    }
    header.tensors.push_back(parse_tensor_entry(path, key, value));
  }
  std::sort(header.tensors.begin(), header.tensors.end(),
            [](const TensorLayout& a, const TensorLayout& b) {
              return a.begin != b.begin ? a.begin < b.begin : a.end < b.end;
            });
  return header;
}

// The tensors must tile the data section exactly: first at 0, each where the previous ended,
// the last ending at the end of the file.
void check_tiling(const std::string& path, const Header& header, uint64_t data_bytes) {
  uint64_t expected_begin = 0;
  const TensorLayout* previous = nullptr;
  for (const TensorLayout& t : header.tensors) {
    if (t.end > data_bytes)
      fail(path, fmt::format("tensor '{}': data_offsets [{}, {}] run past the end of the data "
                             "section ({} bytes); the file is truncated - copy or export it again",
                             t.key, t.begin, t.end, data_bytes));
    if (t.begin < expected_begin)
      fail(path, fmt::format("tensor '{}' (bytes [{}, {})) overlaps tensor '{}' (bytes [{}, {})){}",
                             t.key, t.begin, t.end, previous->key, previous->begin, previous->end,
                             kDamagedHint));
    if (t.begin > expected_begin)
      fail(path, fmt::format("bytes [{}, {}) of the data section belong to no tensor ({} starts at "
                             "{}){}",
                             expected_begin, t.begin, t.key, t.begin, kDamagedHint));
    expected_begin = t.end;
    previous = &t;
  }
  if (expected_begin != data_bytes)
    fail(path, fmt::format("the data section has {} bytes but the tensors end at byte {}; the "
                           "remaining {} bytes belong to no tensor{}",
                           data_bytes, expected_begin, data_bytes - expected_begin, kDamagedHint));
}

ir::Tensor read_tensor_data(const std::string& path, std::ifstream& in, const TensorLayout& t) {
  ir::Tensor tensor;
  tensor.shape = t.shape;
  tensor.dtype = t.dtype;
  const auto element_bytes = static_cast<uint64_t>(ir::dtype_bytes(t.dtype));
  const uint64_t count = (t.end - t.begin) / element_bytes;
  tensor.data.reserve(count);
  std::vector<unsigned char> chunk(static_cast<size_t>(std::min(kChunkBytes, t.end - t.begin)));
  for (uint64_t done = 0; done < t.end - t.begin;) {
    const uint64_t n = std::min<uint64_t>(chunk.size(), t.end - t.begin - done);
    in.read(reinterpret_cast<char*>(chunk.data()), static_cast<std::streamsize>(n));
    if (!in)
      fail(path, "reading tensor '" + t.key + "' failed (was the file changed while being read?)");
    for (uint64_t at = 0; at < n; at += element_bytes) {
      const std::optional<double> v = decode_element(t.dtype, chunk.data() + at);
      if (!v)
        fail(path, fmt::format("tensor '{}' (I64) holds a value at flat index {} beyond +-2^53 "
                               "that a double cannot represent exactly; store it as F64 or "
                               "leave it out of the checkpoint",
                               t.key, tensor.data.size()));
      tensor.data.push_back(*v);
    }
    done += n;
  }
  return tensor;
}

void check_utf8(const std::string& path, const std::string& what, const std::string& text) {
  try {
    (void)json(text).dump();
  } catch (const json::exception&) {
    throw ir::Error("cannot write safetensors file '" + path + "': " + what +
                    " is not valid UTF-8, which the JSON header requires; rename it");
  }
}

// One piece of a tensor's data, at most kChunkBytes once encoded.
struct Segment {
  const std::string* key;
  const ir::Tensor* tensor;
  size_t first;
  size_t count;
  size_t at;  // byte offset in its batch
};

// Encodes one segment; throws naming the first value the dtype cannot hold.
void encode_segment(const std::string& prefix, const Segment& s, unsigned char* out) {
  const ir::DType dtype = s.tensor->dtype;
  const double* values = s.tensor->data.data() + s.first;
  if (dtype == ir::DType::f32) {
    // The common case inline: float32 bits, little-endian like every x86-64 and ARM host we
    // build for; encode_element is only asked about a value that overflows.
    bool overflow = false;
    for (size_t i = 0; i < s.count; ++i) {
      const auto f = static_cast<float>(values[i]);
      overflow |= std::isinf(f) && std::isfinite(values[i]);
      uint32_t bits;
      std::memcpy(&bits, &f, sizeof bits);
      for (int b = 0; b < 4; ++b) out[4 * i + b] = static_cast<unsigned char>(bits >> (8 * b));
    }
    if (!overflow) return;
  }
  const auto element_bytes = static_cast<size_t>(ir::dtype_bytes(dtype));
  for (size_t i = 0; i < s.count; ++i) {
    const std::string problem = encode_element(dtype, values[i], out + i * element_bytes);
    if (!problem.empty())
      throw ir::Error(fmt::format("{}tensor '{}' ({}): value {} at flat index {} {}", prefix,
                                  *s.key, ir::dtype_name(dtype), values[i], s.first + i, problem));
  }
}

// The tensors' bytes in key order. Batches of segments are encoded on every core into one of two
// buffers while a second thread writes the other, so encoding overlaps the copy into the file;
// the bytes are the same as encoding element by element in order, and the error reported is the
// first bad value in file order.
void write_data_section(const std::string& prefix, const std::map<std::string, ir::Tensor>& tensors,
                        std::ostream& out) {
  constexpr size_t kBatchBytes = size_t{32} << 20;
  std::vector<std::vector<Segment>> batches(1);
  size_t batch_bytes = 0;
  for (const auto& [key, tensor] : tensors) {
    const auto element_bytes = static_cast<size_t>(ir::dtype_bytes(tensor.dtype));
    const size_t per_chunk = static_cast<size_t>(kChunkBytes) / element_bytes;
    for (size_t first = 0; first < tensor.data.size(); first += per_chunk) {
      const size_t n = std::min(per_chunk, tensor.data.size() - first);
      if (batch_bytes + n * element_bytes > kBatchBytes && !batches.back().empty()) {
        batches.emplace_back();
        batch_bytes = 0;
      }
      batches.back().push_back({&key, &tensor, first, n, batch_bytes});
      batch_bytes += n * element_bytes;
    }
  }
  std::vector<unsigned char> buffers[2];
  std::future<void> writing;
  const auto finish_writing = [&] {
    if (writing.valid()) writing.get();
  };
  try {
    for (size_t b = 0; b < batches.size(); ++b) {
      const std::vector<Segment>& batch = batches[b];
      if (batch.empty()) continue;
      std::vector<unsigned char>& buffer = buffers[b % 2];
      const Segment& last = batch.back();
      buffer.resize(last.at + last.count * static_cast<size_t>(ir::dtype_bytes(last.tensor->dtype)));
      ir::kernels::parallel_tasks(static_cast<int64_t>(batch.size()),
                                  static_cast<double>(buffer.size()),
                                  ir::kernels::parallel_workers(), [&](int64_t i, int) {
        const Segment& s = batch[static_cast<size_t>(i)];
        encode_segment(prefix, s, buffer.data() + s.at);
      });
      finish_writing();  // the previous batch, from the other buffer
      writing = std::async(std::launch::async, [&out, &buffer] {
        out.write(reinterpret_cast<const char*>(buffer.data()),
                  static_cast<std::streamsize>(buffer.size()));
      });
    }
  } catch (...) {
    finish_writing();
    throw;
  }
  finish_writing();
}

}  // namespace

Checkpoint read_safetensors(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) fail(path, "no such file; check the path");
  if (!fs::is_regular_file(status)) fail(path, "not a regular file");
  const uint64_t file_bytes = fs::file_size(path, ec);
  if (ec) fail(path, "cannot get its size (" + ec.message() + ")");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open it for reading; check its permissions");

  if (file_bytes < 8)
    fail(path, fmt::format("it has {} bytes, fewer than the 8-byte header length{}", file_bytes,
                           kDamagedHint));
  unsigned char length_bytes[8];
  in.read(reinterpret_cast<char*>(length_bytes), 8);
  if (!in) fail(path, "reading the header length failed");
  const uint64_t header_bytes = load_u64_le(length_bytes);
  if (header_bytes > file_bytes - 8)
    fail(path, fmt::format("the header length field says {} bytes, but only {} bytes follow it{}",
                           header_bytes, file_bytes - 8, kDamagedHint));
  if (header_bytes > kMaxHeaderBytes)
    fail(path, fmt::format("the header length field says {} bytes, more than the 100 MiB limit "
                           "for safetensors headers{}",
                           header_bytes, kDamagedHint));

  std::string text(static_cast<size_t>(header_bytes), '\0');
  in.read(text.data(), static_cast<std::streamsize>(header_bytes));
  if (!in) fail(path, "reading the header failed (was the file changed while being read?)");
  Header header = parse_header(path, text);
  check_tiling(path, header, file_bytes - 8 - header_bytes);

  Checkpoint checkpoint;
  checkpoint.path = path;
  checkpoint.format = "safetensors";
  checkpoint.metadata = std::move(header.metadata);
  // The data section is read front to back: the tiling check made the tensors contiguous.
  for (const TensorLayout& t : header.tensors)
    checkpoint.tensors.emplace(t.key, read_tensor_data(path, in, t));
  return checkpoint;
}

void write_safetensors(const std::string& path, const std::map<std::string, ir::Tensor>& tensors,
                       const std::map<std::string, std::string>& metadata) {
  const std::string prefix = "cannot write safetensors file '" + path + "': ";
  // Field order and compact separators as the reference writer emits them; the data is laid out
  // in key order, so the same tensors always give the same bytes.
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!metadata.empty()) {
    nlohmann::ordered_json meta = nlohmann::ordered_json::object();
    for (const auto& [name, value] : metadata) {
      check_utf8(path, "metadata name '" + name + "'", name);
      check_utf8(path, "the value of metadata '" + name + "'", value);
      meta[name] = value;
    }
    header["__metadata__"] = std::move(meta);
  }
  uint64_t offset = 0;
  for (const auto& [key, tensor] : tensors) {
    if (key == "__metadata__")
      throw ir::Error(prefix + "'__metadata__' is reserved for the metadata; rename the tensor");
    check_utf8(path, "tensor name '" + key + "'", key);
    for (int64_t d : tensor.shape)
      if (d < 0)
        throw ir::Error(prefix + "tensor '" + key + "' has a negative dimension in shape " +
                        ir::shape_string(tensor.shape));
    if (static_cast<int64_t>(tensor.data.size()) != tensor.numel())
      throw ir::Error(fmt::format("{}tensor '{}' has shape {} ({} values) but holds {} values",
                                  prefix, key, ir::shape_string(tensor.shape), tensor.numel(),
                                  tensor.data.size()));
    const auto bytes = static_cast<uint64_t>(tensor.numel() * ir::dtype_bytes(tensor.dtype));
    header[key] = {{"dtype", ir::dtype_name(tensor.dtype)},
                   {"shape", tensor.shape},
                   {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');  // the reference pads so data starts 8-aligned

  ir::write_file_atomically(path, [&](std::ostream& out) {
    unsigned char length_bytes[8];
    for (int i = 0; i < 8; ++i) length_bytes[i] = static_cast<unsigned char>(text.size() >> (8 * i));
    out.write(reinterpret_cast<const char*>(length_bytes), 8);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    write_data_section(prefix, tensors, out);
  });
}

}  // namespace frontend
