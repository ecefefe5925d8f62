// Reads a NIR file with the HDF5 C library. Nothing from the file is trusted before it is
// checked: every object is checked to be the kind expected (group or dataset, hard link), every
// dataset's type class and declared size are checked before it is read, so no allocation is
// sized from the file unchecked. HDF5's own error printing is off while reading; its failures
// become ir::Error with HDF5's most specific message.
#include "compiler/frontend/nir_file.h"

#include <hdf5.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "compiler/frontend/nir_sandbox.h"
#include "ir/error.h"

#if defined(__SANITIZE_ADDRESS__)
#define NEUROTILE_NIR_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define NEUROTILE_NIR_ASAN 1
#endif
#endif
#ifndef NEUROTILE_NIR_ASAN
#define NEUROTILE_NIR_ASAN 0
#endif

namespace frontend::nir {
namespace {

// deflate's largest compression ratio (RFC 1951: 258 bytes from a 2-bit code is 1032:1); a
// compressed dataset declaring more bytes than this times the file's size cannot be in it.
constexpr uint64_t kMaxCompressionRatio = 1032;

// Nodes read in all (a group hard-linked into several graphs is read once per link, so a small
// file could otherwise make the reader build an exponentially large tree).
constexpr uint64_t kMaxNodes = uint64_t{1} << 20;

const char* const kNotHdf5 =
    "not an HDF5 file (no HDF5 signature); a NIR file is the HDF5 file nir.write writes";

// HDF5's superblock signature, which H5Fis_hdf5 looks for at byte 0 and at every power of two
// from 512 on (the file may start with a user block).
bool has_hdf5_signature(std::string_view bytes) {
  static constexpr char kSignature[] = "\x89HDF\r\n\x1a\n";
  constexpr size_t kLength = sizeof kSignature - 1;
  for (size_t at = 0; at < bytes.size() && bytes.size() - at >= kLength; at = at ? 2 * at : 512)
    if (bytes.compare(at, kLength, kSignature, kLength) == 0) return true;
  return false;
}

const char* const kReexportHint = "; the file is damaged or not a NIR file - export it again "
                                  "(nir.write)";

// One HDF5 identifier, closed when it goes out of scope.
class Handle {
 public:
  using Close = herr_t (*)(hid_t);
  Handle(hid_t id, Close close) : id_(id), close_(close) {}
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, -1)), close_(other.close_) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle& operator=(Handle&&) = delete;
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_;
  Close close_;
};

// Turns HDF5's automatic error printing off for the guard's life and restores it after.
class SilenceHdf5 {
 public:
  SilenceHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  SilenceHdf5(const SilenceHdf5&) = delete;
  SilenceHdf5& operator=(const SilenceHdf5&) = delete;
  ~SilenceHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

herr_t keep_innermost(unsigned n, const H5E_error2_t* error, void* out) {
  if (n == 0 && error->desc) *static_cast<std::string*>(out) = error->desc;
  return 0;
}

// HDF5's most specific message for its last failure (then cleared), or "" when it has none.
std::string hdf5_message() {
  std::string message;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, keep_innermost, &message);
  H5Eclear2(H5E_DEFAULT);
  return message;
}

const char* class_name(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER: return "integer";
    case H5T_FLOAT: return "float";
    case H5T_STRING: return "string";
    case H5T_TIME: return "time";
    case H5T_BITFIELD: return "bitfield";
    case H5T_OPAQUE: return "opaque";
    case H5T_COMPOUND: return "compound";
    case H5T_REFERENCE: return "reference";
    case H5T_ENUM: return "enum (numpy writes bool as one)";
    case H5T_VLEN: return "variable-length sequence";
    case H5T_ARRAY: return "array";
    default: return "unknown";
  }
}

// The nearest ir::DType of an integer or float HDF5 type.
ir::DType nearest_dtype(hid_t type, H5T_class_t c) {
  const size_t size = H5Tget_size(type);
  if (c == H5T_FLOAT) {
    if (size <= 2) {
      size_t spos = 0, epos = 0, esize = 0, mpos = 0, msize = 0;
      H5Tget_fields(type, &spos, &epos, &esize, &mpos, &msize);
      return msize == 7 ? ir::DType::bf16 : ir::DType::f16;
    }
    return size == 4 ? ir::DType::f32 : ir::DType::f64;
  }
  const bool is_signed = H5Tget_sign(type) != H5T_SGN_NONE;
  if (size == 1) return is_signed ? ir::DType::i8 : ir::DType::u8;
  if (size <= 2 || (is_signed && size <= 4)) return ir::DType::i32;
  return ir::DType::i64;
}

// A dataset's type and extent, checked before anything of it is read.
struct Extent {
  H5T_class_t type_class = H5T_NO_CLASS;
  ir::Shape shape;     // {} for a scalar
  uint64_t count = 0;  // elements
};

class Reader {
 public:
  Reader(std::string path, uint64_t file_bytes) : path_(std::move(path)), file_bytes_(file_bytes) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw ir::Error("cannot read NIR file '" + path_ + "': " + what);
  }
  [[noreturn]] void fail(const std::string& node, const std::string& dataset,
                         const std::string& what) const {
    std::string where = node.empty() ? "" : "node '" + node + "'";
    if (!dataset.empty()) where += (where.empty() ? "" : ", ") + ("dataset '" + dataset + "'");
    fail(where.empty() ? what : where + ": " + what);
  }
  [[noreturn]] void fail_hdf5(const std::string& node, const std::string& dataset,
                              const std::string& action) const {
    const std::string message = hdf5_message();
    fail(node, dataset, "HDF5 cannot " + action + (message.empty() ? "" : ": " + message) +
                            kReexportHint);
  }

  File read(hid_t file) const {
    File result;
    result.path = path_;
    {
      const Handle version = open_dataset(file, "", "version", "the NIR version, e.g. \"1.0.7\"");
      result.version = read_single_string(version.get(), "", "version");
    }
    const Handle root = open_group(file, "", "node", "the top NIRGraph");
    result.graph = read_node(root.get(), "node", "", 1);
    if (result.graph.type != "NIRGraph")
      fail("node", "type", "the top node is a '" + result.graph.type + "'; a NIR file's 'node' is a NIRGraph");
    return result;
  }

 private:
  enum class Kind { missing, group, dataset, other };

  // What `name` in `loc` is; refuses links other than hard ones.
  Kind kind_of(hid_t loc, const std::string& node, const std::string& name) const {
    const htri_t exists = H5Lexists(loc, name.c_str(), H5P_DEFAULT);
    if (exists < 0) fail_hdf5(node, name, "look it up");
    if (exists == 0) return Kind::missing;
    H5L_info_t link;
    if (H5Lget_info(loc, name.c_str(), &link, H5P_DEFAULT) < 0) fail_hdf5(node, name, "read its link");
    if (link.type != H5L_TYPE_HARD)
      fail(node, name, std::string("is a ") + (link.type == H5L_TYPE_SOFT ? "soft" : "external") +
                           " link; a NIR file holds its groups and datasets themselves");
    const Handle object(H5Oopen(loc, name.c_str(), H5P_DEFAULT), H5Oclose);
    if (!object.valid()) fail_hdf5(node, name, "open it");
    switch (H5Iget_type(object.get())) {
      case H5I_GROUP: return Kind::group;
      case H5I_DATASET: return Kind::dataset;
      default: return Kind::other;
    }
  }

  Handle open_dataset(hid_t loc, const std::string& node, const std::string& name,
                      const std::string& role) const {
    const Kind kind = kind_of(loc, node, name);
    if (kind == Kind::missing) fail(node, "", "no dataset '" + name + "' (" + role + ")" + kReexportHint);
    if (kind != Kind::dataset) fail(node, name, "is not a dataset (" + role + ")" + kReexportHint);
    Handle dataset(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!dataset.valid()) fail_hdf5(node, name, "open the dataset");
    return dataset;
  }

  Handle open_group(hid_t loc, const std::string& node, const std::string& name,
                    const std::string& role) const {
    const Kind kind = kind_of(loc, node, name);
    if (kind == Kind::missing) fail(node, "", "no group '" + name + "' (" + role + ")" + kReexportHint);
    if (kind != Kind::group) fail(node, name, "is not a group (" + role + ")" + kReexportHint);
    Handle group(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), H5Gclose);
    if (!group.valid()) fail_hdf5(node, name, "open the group");
    return group;
  }

  // The names of a group's members, in HDF5's name order (the order h5py lists them in).
  std::vector<std::string> members(hid_t group, const std::string& node) const {
    H5G_info_t info;
    if (H5Gget_info(group, &info) < 0) fail_hdf5(node, "", "list the group");
    std::vector<std::string> names;
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      const ssize_t size = H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
      if (size < 0) fail_hdf5(node, "", "read the name of member " + std::to_string(i));
      std::string name(static_cast<size_t>(size) + 1, '\0');
      if (H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT) < 0)
        fail_hdf5(node, "", "read the name of member " + std::to_string(i));
      name.resize(static_cast<size_t>(size));
      names.push_back(std::move(name));
    }
    return names;
  }

  // The dataset's type class and shape; refuses an unsupported type class and a declared size
  // beyond kMaxDatasetElements or beyond what the file's bytes can hold.
  Extent extent(hid_t dataset, const std::string& node, const std::string& name) const {
    Extent e;
    const Handle type(H5Dget_type(dataset), H5Tclose);
    if (!type.valid()) fail_hdf5(node, name, "read its type");
    e.type_class = H5Tget_class(type.get());
    if (e.type_class != H5T_INTEGER && e.type_class != H5T_FLOAT && e.type_class != H5T_STRING)
      fail(node, name, std::string("has HDF5 type class ") + class_name(e.type_class) +
                           "; NIR parameters are integer, float or string datasets" + kReexportHint);
    // numpy's integers are 1, 2, 4 or 8 bytes and its floats 2, 4 or 8. A damaged datatype message
    // can declare another size, which HDF5 reads without checking it against the chunk layout's
    // own element size: an integer of 1032 bytes in chunks of 8-byte elements makes H5Dread copy
    // 1032 bytes out of an 8-byte chunk buffer (fuzz/regressions/nir_hdf5/chunk_over_read.nir).
    if (e.type_class != H5T_STRING) {
      const size_t size = H5Tget_size(type.get());
      const bool numpy_size = size == 1 || size == 2 || size == 4 || size == 8;
      if (!numpy_size || (e.type_class == H5T_FLOAT && size == 1))
        fail(node, name, std::string("has ") + (e.type_class == H5T_FLOAT ? "a float" : "an integer") +
                             " type of " + std::to_string(size) + " bytes; NIR " +
                             (e.type_class == H5T_FLOAT ? "floats are 2, 4 or 8" : "integers are 1, 2, 4 or 8") +
                             " bytes (numpy's)" + kReexportHint);
    }
    const Handle space(H5Dget_space(dataset), H5Sclose);
    if (!space.valid()) fail_hdf5(node, name, "read its shape");
    const H5S_class_t space_class = H5Sget_simple_extent_type(space.get());
    if (space_class == H5S_NULL) fail(node, name, "has no value (an empty HDF5 dataspace)" + std::string(kReexportHint));
    if (space_class != H5S_SCALAR && space_class != H5S_SIMPLE) fail_hdf5(node, name, "read its shape");
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank < 0) fail_hdf5(node, name, "read its rank");
    std::vector<hsize_t> dims(static_cast<size_t>(rank));
    if (rank > 0 && H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0)
      fail_hdf5(node, name, "read its shape");

    // Every dimension and every partial product stays within the limit (so no overflow, and
    // every dimension fits ir::Shape's int64), an empty dataset's dimensions included.
    const auto limit = static_cast<uint64_t>(kMaxDatasetElements);
    uint64_t count = 1;
    bool over = false;
    std::string declared;
    for (const hsize_t d : dims) {
      declared += (declared.empty() ? "" : " x ") + std::to_string(d);
      if (d > limit || (d != 0 && count > limit / d)) over = true;
      else count *= d;
    }
    if (over)
      fail(node, name, "declares " + declared + " elements, more than the reader's limit of " +
                           std::to_string(limit) + " per dataset" + kReexportHint);
    const uint64_t bytes = count * H5Tget_size(type.get());
    const Handle plist(H5Dget_create_plist(dataset), H5Pclose);
    const bool compressed = plist.valid() && H5Pget_nfilters(plist.get()) > 0;
    const uint64_t capacity = compressed ? file_bytes_ * kMaxCompressionRatio : file_bytes_;
    // A variable-length string's element is a pointer; its bytes lie in the file's heap.
    if (H5Tis_variable_str(type.get()) <= 0 && bytes > capacity)
      fail(node, name, "declares " + declared + " elements (" + std::to_string(bytes) +
                           " bytes) but the file has only " + std::to_string(file_bytes_) +
                           " bytes" + (compressed ? " (compressed at most 1032:1)" : "") +
                           kReexportHint);
    for (const hsize_t d : dims) e.shape.push_back(static_cast<int64_t>(d));
    e.count = count;
    return e;
  }

  std::vector<std::string> read_strings(hid_t dataset, const std::string& node,
                                        const std::string& name, uint64_t count) const {
    const Handle type(H5Dget_type(dataset), H5Tclose);
    if (!type.valid()) fail_hdf5(node, name, "read its type");
    std::vector<std::string> out;
    out.reserve(count);
    if (H5Tis_variable_str(type.get()) > 0) {
      const Handle memory(H5Tcopy(H5T_C_S1), H5Tclose);
      if (H5Tset_size(memory.get(), H5T_VARIABLE) < 0 ||
          H5Tset_cset(memory.get(), H5Tget_cset(type.get())) < 0)
        fail_hdf5(node, name, "make its string type");
      std::vector<char*> strings(count, nullptr);
      if (H5Dread(dataset, memory.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, strings.data()) < 0)
        fail_hdf5(node, name, "read its strings");
      for (const char* s : strings) out.emplace_back(s ? s : "");
      const Handle space(H5Dget_space(dataset), H5Sclose);
#if H5_VERSION_GE(1, 12, 0)
      H5Treclaim(memory.get(), space.get(), H5P_DEFAULT, strings.data());
#else
      H5Dvlen_reclaim(memory.get(), space.get(), H5P_DEFAULT, strings.data());
#endif
      return out;
    }
    const size_t size = H5Tget_size(type.get());
    if (size == 0) fail_hdf5(node, name, "read its string length");
    const Handle memory(H5Tcopy(type.get()), H5Tclose);
    std::vector<char> buffer(size * count);
    if (H5Dread(dataset, memory.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()) < 0)
      fail_hdf5(node, name, "read its strings");
    const bool space_padded = H5Tget_strpad(type.get()) == H5T_STR_SPACEPAD;
    for (uint64_t i = 0; i < count; ++i) {
      const char* s = buffer.data() + i * size;
      std::string text(s, strnlen(s, size));
      if (space_padded) text.erase(text.find_last_not_of(' ') + 1);
      out.push_back(std::move(text));
    }
    return out;
  }

  std::string read_single_string(hid_t dataset, const std::string& node, const std::string& name) const {
    const Extent e = extent(dataset, node, name);
    if (e.type_class != H5T_STRING || e.count != 1)
      fail(node, name, std::string("is ") + (e.type_class == H5T_STRING ? "" : "a ") +
                           class_name(e.type_class) + " dataset of shape " + ir::shape_string(e.shape) +
                           "; expected one string" + kReexportHint);
    return read_strings(dataset, node, name, 1).front();
  }

  Param read_param(hid_t dataset, const std::string& node, const std::string& name) const {
    const Extent e = extent(dataset, node, name);
    Param param;
    if (e.type_class == H5T_STRING) {
      if (e.count != 1)
        fail(node, name, "holds " + std::to_string(e.count) + " strings (shape " +
                             ir::shape_string(e.shape) + "); a NIR string parameter is one string" +
                             kReexportHint);
      param.text = read_strings(dataset, node, name, 1).front();
      return param;
    }
    const Handle type(H5Dget_type(dataset), H5Tclose);
    if (!type.valid()) fail_hdf5(node, name, "read its type");
    param.tensor.shape = e.shape;
    param.tensor.dtype = nearest_dtype(type.get(), e.type_class);
    param.tensor.data.assign(e.count, 0.0);
    if (e.count > 0 &&
        H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, param.tensor.data.data()) < 0)
      fail_hdf5(node, name, "read its values");
    return param;
  }

  std::vector<std::pair<std::string, std::string>> read_edges(hid_t dataset, const std::string& node) const {
    const Extent e = extent(dataset, node, "edges");
    if (e.count == 0) return {};  // h5py writes an empty edge list as a float64 array of shape (0,)
    if (e.type_class != H5T_STRING || e.shape.size() != 2 || e.shape[1] != 2)
      fail(node, "edges", std::string("is a ") + class_name(e.type_class) + " dataset of shape " +
                              ir::shape_string(e.shape) +
                              "; expected an N x 2 array of strings (source, target)" + kReexportHint);
    const std::vector<std::string> names = read_strings(dataset, node, "edges", e.count);
    std::vector<std::pair<std::string, std::string>> edges;
    for (size_t i = 0; i + 1 < names.size(); i += 2) edges.emplace_back(names[i], names[i + 1]);
    return edges;
  }

  // `depth`: the NIRGraphs around the node, plus one (the root is 1).
  Node read_node(hid_t group, const std::string& path, const std::string& name, int depth) const {
    if (++nodes_read_ > kMaxNodes)
      fail(path, "", "more than " + std::to_string(kMaxNodes) + " nodes in the file, the reader's limit" +
                         kReexportHint);
    Node result;
    result.name = name;
    {
      const Handle type = open_dataset(group, path, "type", "the node's type, e.g. \"LIF\"");
      result.type = read_single_string(type.get(), path, "type");
    }
    const bool is_graph = result.type == "NIRGraph";
    if (is_graph && depth > kMaxNesting)
      fail(path, "", "NIRGraphs nested deeper than " + std::to_string(kMaxNesting) +
                         " levels, the reader's limit" + kReexportHint);
    bool has_nodes = false, has_edges = false;
    for (const std::string& member : members(group, path)) {
      if (member == "type") continue;
      const Kind kind = kind_of(group, path, member);
      if (kind == Kind::group && member == "metadata") continue;  // free-form, not used
      if (kind == Kind::group && member == "nodes" && is_graph) {
        has_nodes = true;
        const Handle nodes(H5Gopen2(group, "nodes", H5P_DEFAULT), H5Gclose);
        if (!nodes.valid()) fail_hdf5(path, "nodes", "open the group");
        const std::string nodes_path = path + "/nodes";
        for (const std::string& child : members(nodes.get(), nodes_path)) {
          const Handle sub = open_group(nodes.get(), nodes_path, child, "a node of the graph");
          result.nodes.push_back(read_node(sub.get(), nodes_path + "/" + child, child, depth + 1));
        }
        continue;
      }
      if (kind != Kind::dataset)
        fail(path, "", "member '" + member + "' is " +
                           (kind == Kind::group ? "a group" : "neither a group nor a dataset") +
                           "; a node holds datasets" +
                           (is_graph ? ", a group 'nodes' and" : " and") + " a group 'metadata'" +
                           kReexportHint);
      const Handle dataset(H5Dopen2(group, member.c_str(), H5P_DEFAULT), H5Dclose);
      if (!dataset.valid()) fail_hdf5(path, member, "open the dataset");
      if (member == "edges" && is_graph) {
        has_edges = true;
        result.edges = read_edges(dataset.get(), path);
      } else {
        result.params.emplace(member, read_param(dataset.get(), path, member));
      }
    }
    if (is_graph && !has_nodes)
      fail(path, "", "a NIRGraph without the group 'nodes' (its nodes)" + std::string(kReexportHint));
    if (is_graph && !has_edges)
      fail(path, "", "a NIRGraph without the dataset 'edges' (N x 2 strings)" + std::string(kReexportHint));
    return result;
  }

  std::string path_;
  uint64_t file_bytes_;
  mutable uint64_t nodes_read_ = 0;  // a group linked from several places is read each time
};

}  // namespace

File read_nir_in_process(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw ir::Error("cannot read NIR file '" + path + "': " +
                    (fs::exists(path, ec) ? "not a regular file" : "no such file"));
  const uint64_t file_bytes = fs::file_size(path, ec);
  if (ec) throw ir::Error("cannot read NIR file '" + path + "': " + ec.message());
  const Reader reader(path, file_bytes);

  const SilenceHdf5 silence;
  const htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
  H5Eclear2(H5E_DEFAULT);
  if (is_hdf5 <= 0) reader.fail(kNotHdf5);
  // Reading needs no file lock, and HDF5's lock fails on file systems without locks.
  const Handle access(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
#if H5_VERSION_GE(1, 10, 7)
  if (access.valid()) H5Pset_file_locking(access.get(), false, true);
#endif
  const Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, access.valid() ? access.get() : H5P_DEFAULT),
                    H5Fclose);
  if (!file.valid()) reader.fail_hdf5("", "", "open it (truncated or damaged)");
  return reader.read(file.get());
}

File read_nir(const std::string& path) {
  int seconds = kChildSeconds;
  if (const char* text = std::getenv("NEUROTILE_NIR_READ_SECONDS"); text && *text) {
    char* end = nullptr;
    errno = 0;
    const long value = std::strtol(text, &end, 10);
    if (errno != 0 || end == text || *end != '\0' || value < 1 || value > 86400)
      throw ir::Error("NEUROTILE_NIR_READ_SECONDS='" + std::string(text) +
                      "' is not a whole number of seconds from 1 to 86400 (the NIR reader's time "
                      "limit); set one or unset it for " + std::to_string(kChildSeconds) + " s");
    seconds = static_cast<int>(value);
  }
#if NEUROTILE_NIR_ASAN
  const uint64_t memory = 0;  // AddressSanitizer reserves terabytes of address space
#else
  std::error_code ec;
  const uint64_t file_bytes = std::filesystem::file_size(path, ec);
  const uint64_t memory = child_memory_limit(ec ? 0 : file_bytes);
#endif
  return read_in_child(path, [&path] { return read_nir_in_process(path); }, seconds, memory);
}

File read_nir_image(std::string_view bytes, const std::string& name) {
  const Reader reader(name, bytes.size());
  if (!has_hdf5_signature(bytes)) reader.fail(kNotHdf5);
  const SilenceHdf5 silence;
  // The core driver holds the file in memory; without a backing store it never touches the
  // disk. H5Pset_file_image copies the bytes.
  const Handle access(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (!access.valid() || H5Pset_fapl_core(access.get(), 1 << 16, false) < 0 ||
      H5Pset_file_image(access.get(), const_cast<char*>(bytes.data()), bytes.size()) < 0)
    reader.fail_hdf5("", "", "take the file's bytes as a file image");
  // HDF5 tells open files apart by name, so each image gets one of its own.
  static uint64_t images_opened = 0;
  const std::string image_name = "neurotile-nir-image-" + std::to_string(++images_opened);
  const Handle file(H5Fopen(image_name.c_str(), H5F_ACC_RDONLY, access.get()), H5Fclose);
  if (!file.valid()) reader.fail_hdf5("", "", "open it (truncated or damaged)");
  return reader.read(file.get());
}

}  // namespace frontend::nir
