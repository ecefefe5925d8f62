#include "compiler/driver/driver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "compiler/codegen/emit_binary.h"
#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/model_config.h"
#include "compiler/frontend/synthetic_checkpoint.h"
#include "compiler/mapping/core_map_json.h"
#include "compiler/passes/fold_batchnorm.h"
#include "compiler/passes/fold_orthogonal.h"
#include "compiler/passes/orthogonalize.h"
#include "ir/error.h"
#include "ir/printer.h"
#include "runtime/program.h"
#include "tests/test_paths.h"

namespace {

// A synthetic tiny checkpoint written once for every test of this file.
const std::string& checkpoint() {
  static const std::string path = [] {
    const std::string dir = testing_paths::temp_dir("driver-checkpoint");
    const frontend::SyntheticCheckpoint ckpt = frontend::make_synthetic_checkpoint(
        frontend::load_model_config("tiny"), 1, 1, frontend::SieForm::training);
    const std::string file = dir + "/tiny.safetensors";
    frontend::write_safetensors(file, ckpt.tensors, ckpt.metadata);
    return file;
  }();
  return path;
}

driver::CompileOptions tiny_options(const std::string& stop_after) {
  driver::CompileOptions o;
  o.checkpoint = checkpoint();
  o.stop_after = stop_after;
  return o;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string error_of(const driver::CompileOptions& options) {
  try {
    driver::compile(options);
  } catch (const ir::Error& e) {
    return e.what();
  }
  return "";
}

// Makes a stage's output invalid in a way its verifier must notice.
void corrupt(const std::string& stage, driver::StageOutput& out) {
  if (out.graph != nullptr) {
    out.graph->nodes.front().inputs.push_back(static_cast<ir::ValueId>(out.graph->values.size()));
  } else if (stage == "partition") {
    out.map->slices.front().layer = static_cast<int32_t>(out.map->layers.size());
  } else if (stage == "place") {
    out.map->placement.tile_of_slice.pop_back();
  } else if (stage == "route") {
    out.map->routes.routing_entries.push_back(0);
  } else {
    (*out.binary)[0] = 'X';  // the magic
  }
}

TEST(Driver, RunsEveryStageInOrderAndEndsWithTheBinary) {
  std::vector<std::string> ran;
  driver::CompileOptions o = tiny_options("codegen");
  o.before_stage = [&ran](const std::string& stage) { ran.push_back(stage); };
  const driver::Compilation c = driver::compile(o);
  EXPECT_EQ(ran, driver::stage_names());
  const std::vector<std::string> expected_start = {"frontend", "orthogonalize", "fold_orthogonal"};
  EXPECT_EQ(std::vector<std::string>(ran.begin(), ran.begin() + 3), expected_start);
  EXPECT_EQ(ran.back(), "codegen");
  EXPECT_EQ(c.last_stage, "codegen");
  EXPECT_EQ(c.binary.substr(0, 4), "NTBF");
  EXPECT_EQ(c.passes.size(), passes::pipeline_passes().size());
  EXPECT_EQ(c.calibration.size(), 2u);  // the default synthetic calibration
}

TEST(Driver, TimesEveryStageTheCalibrationAndTheTrafficProfile) {
  const driver::Compilation c = driver::compile(tiny_options("codegen"));
  std::vector<std::string> timed;
  for (const driver::StageTime& t : c.times) {
    timed.push_back(t.stage);
    EXPECT_GE(t.seconds, t.verify_seconds) << t.stage;
    EXPECT_GE(t.cpu_seconds, 0) << t.stage;
    EXPECT_GT(t.peak_memory_mib, 0) << t.stage;
  }
  std::vector<std::string> expected = driver::stage_names();
  expected.insert(expected.begin() + 1, "calibration");  // after the frontend, before the passes
  expected.insert(std::find(expected.begin(), expected.end(), "partition"), "traffic");
  EXPECT_EQ(timed, expected);
}

TEST(Driver, EmptiesTheFixedPointGraphOnceTheBinaryHoldsIt) {
  const driver::Compilation c = driver::compile(tiny_options("codegen"));
  EXPECT_TRUE(c.fixed.nodes.empty());
  EXPECT_TRUE(c.fixed.params.empty());
  const driver::Compilation q = driver::compile(tiny_options("quantize"));
  EXPECT_EQ(ir::print(runtime::load_program_bytes(c.binary, "the compiled binary").graph),
            ir::print(q.fixed));
  EXPECT_FALSE(q.model.nodes.empty());  // a caller stopping after quantize still has the float form
}

TEST(Driver, PreEncodedParametersGiveTheSameBinary) {
  driver::Compilation c = driver::compile(tiny_options("partition"));
  driver::CompileOptions o;
  o.mapping.strategy = "greedy";
  const driver::Mapped encoded_each_time =
      driver::place_route_codegen(c.fixed, c.hw, c.map, o);
  const codegen::EncodedParameters parameters = codegen::encode_parameters(c.fixed);
  const driver::Mapped encoded_once =
      driver::place_route_codegen(c.fixed, c.hw, c.map, o, nullptr, &parameters);
  EXPECT_EQ(encoded_once.binary, encoded_each_time.binary);
  EXPECT_EQ(encoded_each_time.binary, codegen::emit_binary(c.fixed, c.hw, encoded_each_time.map));
}

TEST(Driver, NamesTheStageWhoseOutputIsCorrupted) {
  for (const std::string& stage : driver::stage_names()) {
    driver::CompileOptions o = tiny_options(stage);
    o.after_stage = [&stage](const std::string& s, driver::StageOutput& out) {
      if (s == stage) corrupt(s, out);
    };
    const std::string error = error_of(o);
    EXPECT_NE(error.find("stage " + stage + " left an invalid"), std::string::npos)
        << stage << ": " << error;
  }
}

TEST(Driver, StopsAfterTheStageItIsGiven) {
  EXPECT_TRUE(driver::compile(tiny_options("quantize")).binary.empty());
  const driver::Compilation placed = driver::compile(tiny_options("place"));
  EXPECT_EQ(placed.last_stage, "place");
  EXPECT_EQ(placed.map.placement.tile_of_slice.size(), placed.map.slices.size());
  EXPECT_TRUE(placed.map.routes.routes.empty());
}

TEST(Driver, DumpsAfterEveryStage) {
  const std::string dir = testing_paths::temp_dir("driver-dump");
  for (const std::string& stage : driver::stage_names()) {
    driver::CompileOptions o = tiny_options(stage);
    o.dump_after = stage;
    o.dump_path = dir + "/" + stage + ".dump";
    const driver::Compilation c = driver::compile(o);
    const std::string text = read_file(o.dump_path);
    ASSERT_FALSE(text.empty()) << stage;
    if (stage == "partition" || stage == "place" || stage == "route") {
      EXPECT_EQ(nlohmann::json::parse(text), mapping::core_map_json(c.map)) << stage;
    } else if (stage == "codegen") {
      const nlohmann::json facts = nlohmann::json::parse(text);
      EXPECT_EQ(facts["bytes"].get<size_t>(), c.binary.size());
      EXPECT_EQ(facts["schedule"].size(), c.map.layers.size());
    } else {
      EXPECT_EQ(text, ir::print(stage == "quantize" ? c.fixed : c.model)) << stage;
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(Driver, DumpAfterAPassIsTheGraphThePassesBeforeItLeave) {
  const std::string dir = testing_paths::temp_dir("driver-dump-pass");
  const ir::Graph model = driver::compile(tiny_options("frontend")).model;
  driver::CompileOptions o = tiny_options("quantize");
  o.dump_after = "fold_batchnorm";
  o.dump_path = dir + "/after.ir";
  driver::compile(o);
  const ir::Graph expected =
      passes::fold_batchnorm(passes::fold_orthogonal(passes::orthogonalize(model)));
  EXPECT_EQ(read_file(o.dump_path), ir::print(expected));
  std::filesystem::remove_all(dir);
}

TEST(Driver, AnUnknownStageIsAnErrorListingEveryStage) {
  driver::CompileOptions o = tiny_options("codegen");
  o.checkpoint = "/nonexistent/never-read.safetensors";  // the option is checked first
  o.dump_after = "fold_everything";
  o.dump_path = "/nonexistent/x";
  const std::string error = error_of(o);
  EXPECT_NE(error.find("'fold_everything'"), std::string::npos) << error;
  for (const std::string& stage : driver::stage_names())
    EXPECT_NE(error.find(stage), std::string::npos) << stage << " missing from: " << error;
}

TEST(Driver, RefusesToDumpAStageItDoesNotRun) {
  driver::CompileOptions o = tiny_options("quantize");
  o.dump_after = "route";
  o.dump_path = "/nonexistent/x";
  const std::string error = error_of(o);
  EXPECT_NE(error.find("--dump-after=route"), std::string::npos) << error;
  EXPECT_NE(error.find("stops after quantize"), std::string::npos) << error;
}

}  // namespace

namespace {

// quantize_at on a compile stopped after the float passes gives, at each width, the fixed-point
// graph a whole compile makes at that width.
TEST(Driver, QuantizeAtGivesTheGraphCompileMakesAtThatWidth) {
  const driver::CompileOptions floated_options =
      tiny_options(passes::pipeline_passes().back().name);
  const driver::Compilation floated = driver::compile(floated_options);
  ASSERT_GT(floated.ranges.observations, 0);
  for (const int bits : {4, 8}) {
    driver::CompileOptions whole = tiny_options("quantize");
    whole.weight_bits = bits;
    const driver::Compilation c = driver::compile(whole);
    const ir::Graph again = driver::quantize_at(floated, floated_options, bits, c.membrane_bits);
    EXPECT_EQ(ir::print(again), ir::print(c.fixed)) << bits << "-bit weights";
  }
  EXPECT_THROW((void)driver::quantize_at(floated, floated_options, 5, 24), ir::Error);
}

}  // namespace
