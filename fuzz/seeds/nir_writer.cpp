#include "fuzz/seeds/nir_writer.h"

#include <hdf5.h>

#include <utility>
#include <vector>

#include "ir/error.h"

namespace fuzz {
namespace {

namespace nir = frontend::nir;

class Id {
 public:
  using Close = herr_t (*)(hid_t);
  Id(hid_t id, Close close, const std::string& what) : id_(id), close_(close) {
    if (id_ < 0) throw ir::Error("cannot write the NIR seed: HDF5 cannot " + what);
  }
  Id(Id&& other) noexcept : id_(std::exchange(other.id_, -1)), close_(other.close_) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id& operator=(Id&&) = delete;
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }

 private:
  hid_t id_;
  Close close_;
};

void check(herr_t status, const std::string& what) {
  if (status < 0) throw ir::Error("cannot write the NIR seed: HDF5 cannot " + what);
}

Id string_type() {
  Id type(H5Tcopy(H5T_C_S1), H5Tclose, "copy the string type");
  check(H5Tset_size(type.get(), H5T_VARIABLE), "make a variable-length string type");
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "set UTF-8");
  return type;
}

void write_string(hid_t loc, const std::string& name, const std::string& text) {
  const Id type = string_type();
  const Id space(H5Screate(H5S_SCALAR), H5Sclose, "make a scalar dataspace");
  const Id set(H5Dcreate2(loc, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT,
                          H5P_DEFAULT),
               H5Dclose, "create dataset " + name);
  const char* data = text.c_str();
  check(H5Dwrite(set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &data), "write " + name);
}

hid_t file_type(ir::DType dtype) {
  switch (dtype) {
    case ir::DType::f16:
    case ir::DType::bf16:
    case ir::DType::f32: return H5T_IEEE_F32LE;
    case ir::DType::u8: return H5T_STD_U8LE;
    case ir::DType::i8: return H5T_STD_I8LE;
    case ir::DType::i32: return H5T_STD_I32LE;
    case ir::DType::i64: return H5T_STD_I64LE;
    default: return H5T_IEEE_F64LE;
  }
}

void write_tensor(hid_t loc, const std::string& name, const ir::Tensor& t, bool compress) {
  std::vector<hsize_t> dims(t.shape.begin(), t.shape.end());
  const Id space(dims.empty() ? H5Screate(H5S_SCALAR)
                              : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                 H5Sclose, "make the dataspace of " + name);
  const Id create(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "make a dataset property list");
  if (compress && !dims.empty() && t.numel() > 0) {
    check(H5Pset_chunk(create.get(), static_cast<int>(dims.size()), dims.data()), "chunk " + name);
    check(H5Pset_deflate(create.get(), 4), "compress " + name);
  }
  const Id set(H5Dcreate2(loc, name.c_str(), file_type(t.dtype), space.get(), H5P_DEFAULT,
                          create.get(), H5P_DEFAULT),
               H5Dclose, "create dataset " + name);
  if (!t.data.empty())
    check(H5Dwrite(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data.data()),
          "write " + name);
}

void write_edges(hid_t loc, const std::vector<std::pair<std::string, std::string>>& edges) {
  if (edges.empty()) {
    ir::Tensor none;
    none.shape = {0};
    none.dtype = ir::DType::f64;
    write_tensor(loc, "edges", none, false);
    return;
  }
  std::vector<const char*> names;
  for (const auto& [from, to] : edges) {
    names.push_back(from.c_str());
    names.push_back(to.c_str());
  }
  const hsize_t dims[2] = {edges.size(), 2};
  const Id type = string_type();
  const Id space(H5Screate_simple(2, dims, nullptr), H5Sclose, "make the edges' dataspace");
  const Id set(H5Dcreate2(loc, "edges", type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT,
                          H5P_DEFAULT),
               H5Dclose, "create dataset edges");
  check(H5Dwrite(set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, names.data()),
        "write the edges");
}

void write_node(hid_t group, const nir::Node& node, bool compress) {
  write_string(group, "type", node.type);
  for (const auto& [name, param] : node.params) {
    if (param.text) write_string(group, name, *param.text);
    else write_tensor(group, name, param.tensor, compress);
  }
  if (node.type != "NIRGraph") return;
  const Id nodes(H5Gcreate2(group, "nodes", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                 "create group nodes");
  for (const nir::Node& child : node.nodes) {
    const Id sub(H5Gcreate2(nodes.get(), child.name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 H5Gclose, "create group " + child.name);
    write_node(sub.get(), child, compress);
  }
  write_edges(group, node.edges);
}

ir::Tensor ramp(int64_t n, double start, double step) {
  ir::Tensor t;
  t.shape = {n};
  t.dtype = ir::DType::f32;
  for (int64_t i = 0; i < n; ++i)
    t.data.push_back(static_cast<double>(static_cast<float>(start + step * static_cast<double>(i))));
  return t;
}

nir::Node make(const std::string& type, std::vector<std::pair<std::string, ir::Tensor>> params) {
  nir::Node node;
  node.type = type;
  for (auto& [name, t] : params) node.params[name].tensor = std::move(t);
  return node;
}

ir::Tensor shape_tensor(const ir::Shape& shape) {
  ir::Tensor t;
  t.shape = {static_cast<int64_t>(shape.size())};
  t.dtype = ir::DType::i64;
  for (int64_t d : shape) t.data.push_back(static_cast<double>(d));
  return t;
}

}  // namespace

void write_nir_file(const std::string& path, const nir::File& file, bool compress) {
  const Id out(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
               "create " + path);
  write_string(out.get(), "version", file.version);
  const Id root(H5Gcreate2(out.get(), "node", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                "create group node");
  write_node(root.get(), file.graph, compress);
}

nir::Node nir_input(const ir::Shape& shape) { return make("Input", {{"shape", shape_tensor(shape)}}); }
nir::Node nir_output(const ir::Shape& shape) { return make("Output", {{"shape", shape_tensor(shape)}}); }

nir::Node nir_affine(int64_t out, int64_t in, uint64_t seed) {
  ir::Tensor w;
  w.shape = {out, in};
  w.dtype = ir::DType::f32;
  uint64_t state = seed * 2654435761u + 1;
  for (int64_t i = 0; i < out * in; ++i) {
    state = state * 6364136223846793005u + 1442695040888963407u;
    w.data.push_back(static_cast<double>(static_cast<int64_t>(state >> 56) - 128) / 64.0);
  }
  return make("Affine", {{"weight", std::move(w)}, {"bias", ramp(out, -0.1, 0.02)}});
}

nir::Node nir_lif(int64_t n) {
  return make("LIF", {{"tau", ramp(n, 0.010, 0.001)}, {"r", ramp(n, 1.0, 0.05)},
                      {"v_leak", ramp(n, 0.0, 0.01)}, {"v_threshold", ramp(n, 1.0, 0.1)},
                      {"v_reset", ramp(n, 0.0, -0.01)}});
}

nir::Node nir_li(int64_t n) {
  return make("LI", {{"tau", ramp(n, 0.020, 0.002)}, {"r", ramp(n, 1.0, 0.1)},
                     {"v_leak", ramp(n, 0.0, 0.005)}});
}

nir::Node nir_cuba_lif(int64_t n) {
  return make("CubaLIF", {{"tau_syn", ramp(n, 0.005, 0.0005)}, {"tau_mem", ramp(n, 0.020, 0.001)},
                          {"r", ramp(n, 1.0, 0.02)}, {"v_leak", ramp(n, 0.0, 0.002)},
                          {"v_threshold", ramp(n, 1.0, 0.05)}, {"v_reset", ramp(n, 0.0, -0.02)},
                          {"w_in", ramp(n, 1.0, 0.01)}});
}

nir::Node nir_chain(std::vector<nir::Node> nodes) {
  nir::Node graph;
  graph.type = "NIRGraph";
  for (size_t i = 0; i + 1 < nodes.size(); ++i) graph.edges.emplace_back(nodes[i].name, nodes[i + 1].name);
  graph.nodes = std::move(nodes);
  return graph;
}

}  // namespace fuzz
