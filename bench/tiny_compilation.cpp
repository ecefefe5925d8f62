#include "bench/tiny_compilation.h"

#include <filesystem>
#include <string>
#include <unistd.h>

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/model_config.h"
#include "compiler/frontend/synthetic_checkpoint.h"

namespace bench {
namespace {

driver::Compilation compile_tiny() {
  const frontend::ModelConfig config = frontend::load_model_config("tiny");
  const frontend::SyntheticCheckpoint synthetic =
      frontend::make_synthetic_checkpoint(config, 1, 2, frontend::SieForm::fused);
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("neurotile-bench-tiny-" + std::to_string(getpid()) +
                                      ".safetensors");
  frontend::write_safetensors(path.string(), synthetic.tensors, synthetic.metadata);
  driver::CompileOptions options;
  options.checkpoint = path.string();
  driver::Compilation compilation = driver::compile(options);
  std::filesystem::remove(path);
  return compilation;
}

}  // namespace

const driver::Compilation& tiny_compilation() {
  static const driver::Compilation compilation = compile_tiny();
  return compilation;
}

const runtime::Program& tiny_program() {
  static const runtime::Program program =
      runtime::load_program_bytes(tiny_compilation().binary, "tiny (benchmark)");
  return program;
}

}  // namespace bench
