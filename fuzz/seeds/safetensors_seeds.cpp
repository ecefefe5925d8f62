// Seeds of the safetensors target: small checkpoints from write_safetensors, one per dtype and
// shape kind, with and without metadata (the config JSON, as init-checkpoint stores it).
#include <map>
#include <string>

#include "compiler/frontend/checkpoint.h"
#include "embedded_files.h"
#include "fuzz/seeds/seeds.h"
#include "ir/tensor.h"

namespace {

ir::Tensor tensor(ir::DType dtype, ir::Shape shape) {
  ir::Tensor t;
  t.dtype = dtype;
  t.shape = std::move(shape);
  t.data.resize(static_cast<size_t>(t.numel()));
  for (size_t i = 0; i < t.data.size(); ++i)
    t.data[i] = static_cast<double>(i % 7) - (dtype == ir::DType::u8 ? 0.0 : 3.0);
  return t;
}

std::string tiny_config() {
  for (const embedded::File& file : embedded::files())
    if (file.path == "models/tiny.json") return file.content;
  return "{}";
}

}  // namespace

NEUROTILE_FUZZ_SEEDS(safetensors) {
  using ir::DType;
  const std::map<std::string, DType> dtypes = {
      {"f16", DType::f16}, {"bf16", DType::bf16}, {"f32", DType::f32}, {"f64", DType::f64},
      {"u8", DType::u8},   {"i8", DType::i8},     {"i32", DType::i32}, {"i64", DType::i64}};
  for (const auto& [name, dtype] : dtypes)
    frontend::write_safetensors(folder + "/" + name + ".safetensors",
                                {{"weight", tensor(dtype, {2, 3})}, {"bias", tensor(dtype, {3})}});
  frontend::write_safetensors(folder + "/empty.safetensors", {});
  frontend::write_safetensors(folder + "/scalar_and_zero_sized.safetensors",
                              {{"scale", tensor(DType::f32, {})}, {"none", tensor(DType::f32, {0, 4})}});
  frontend::write_safetensors(
      folder + "/with_metadata.safetensors",
      {{"sve.stem.conv.weight", tensor(DType::f32, {4, 3, 3, 3})},
       {"sve.stem.bn.running_mean", tensor(DType::f32, {4})},
       {"sve.stem.bn.num_batches_tracked", tensor(DType::i64, {})}},
      {{"config", tiny_config()}, {"format", "pt"}, {"seed", "0"}});
}
