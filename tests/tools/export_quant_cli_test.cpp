// `compile --export-quant FILE.safetensors`: the fixed-point export beside the graph or the binary,
// or alone (the compile then stops after quantize), and nothing written when the compile fails.
#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "compiler/codegen/fixed_point_export.h"
#include "ir/printer.h"
#include "tests/test_paths.h"
#include "tests/testing.h"

namespace {

using cli::read_file;

class ExportQuantCli : public cli::SharedDirSuite<ExportQuantCli> {
 protected:
  static void SetUpTestSuite() {
    make_dir("export-quant-cli");
    const auto r = cli::run("init-checkpoint --model tiny --seed 3 -o " + checkpoint());
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static std::string checkpoint() { return dir_ + "/tiny.safetensors"; }
};

TEST_F(ExportQuantCli, TheExportReadsBackToTheGraphTheCompileWroteAndTheJsonNamesIt) {
  const auto r = cli::run("compile " + checkpoint() + " --report-count 0 -o " + path("t.ir") +
                          " --export-quant " + path("t.safetensors") + " --json " +
                          path("t.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "the fixed-point export (");
  EXPECT_EQ(ir::print(codegen::read_fixed_point_export(path("t.safetensors"))),
            read_file(path("t.ir")));
  const nlohmann::json facts = json_file(path("t.json"));
  EXPECT_EQ(facts["export_quant"]["path"], path("t.safetensors"));
  EXPECT_EQ(facts["export_quant"]["bytes"].get<uintmax_t>(),
            std::filesystem::file_size(path("t.safetensors")));
}

TEST_F(ExportQuantCli, AloneItStopsAfterQuantizeAndTheBinarysCompileExportsTheSameBytes) {
  const auto alone = cli::run("compile " + checkpoint() + " --report-count 0 --export-quant " +
                              path("alone.safetensors") + " --json " + path("alone.json"));
  ASSERT_EQ(alone.exit_code, 0) << alone.err;
  const nlohmann::json facts = json_file(path("alone.json"));
  EXPECT_TRUE(facts["stage_s"].contains("quantize"));
  EXPECT_FALSE(facts["stage_s"].contains("partition")) << "nothing is mapped";
  const auto mapped = cli::run("compile " + checkpoint() + " --report-count 0 -o " +
                               path("b.ntb") + " --export-quant " + path("b.safetensors"));
  ASSERT_EQ(mapped.exit_code, 0) << mapped.err;
  EXPECT_TRUE(std::filesystem::exists(path("b.ntb")));
  const std::string bytes = read_file(path("alone.safetensors"));
  ASSERT_FALSE(bytes.empty());
  EXPECT_EQ(read_file(path("b.safetensors")), bytes);
}

TEST_F(ExportQuantCli, AFailingCompileWritesNoExportAndNoOutput) {
  // Fails in the mapping, after quantize succeeded: no file at all.
  const auto late = cli::run("compile " + checkpoint() + " --report-count 0 --chips 100000 -o " +
                             path("fail.ntb") + " --export-quant " + path("fail.safetensors"));
  EXPECT_NE(late.exit_code, 0);
  EXPECT_FALSE(std::filesystem::exists(path("fail.safetensors"))) << late.out;
  EXPECT_FALSE(std::filesystem::exists(path("fail.ntb")));
  // Fails in the front end.
  const auto early = cli::run("compile " + path("missing.safetensors") + " --export-quant " +
                              path("early.safetensors"));
  EXPECT_NE(early.exit_code, 0);
  EXPECT_FALSE(std::filesystem::exists(path("early.safetensors")));
}

TEST_F(ExportQuantCli, RefusesAnotherExtensionOrABinaryWithoutAPath) {
  const auto npy = cli::run("compile " + checkpoint() + " --export-quant " + path("q.npy"));
  EXPECT_NE(npy.exit_code, 0);
  EXPECT_CONTAINS(npy.err, "give a path ending in .safetensors");
  const auto ntb = cli::run("compile " + checkpoint() + " --emit=ntb --export-quant " +
                            path("q.safetensors"));
  EXPECT_NE(ntb.exit_code, 0);
  EXPECT_CONTAINS(ntb.err, "--emit=ntb needs -o FILE.ntb");
  EXPECT_FALSE(std::filesystem::exists(path("q.safetensors")));
}

}  // namespace
