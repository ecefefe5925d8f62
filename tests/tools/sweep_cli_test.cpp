// `sweep` end to end on examples/sweep-tiny.json: the shared stages run once per distinct key,
// infeasible points recorded with their error while the others run, the front as table, JSON and
// SVG (and `view` of the results file drawing the same picture), a point equal to compile and
// simulate of its own profile, an interrupted results file resumed to the bytes of an
// uninterrupted run, another spec's file refused unless --force, and bad input writing nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <optional>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "tests/test_paths.h"
#include "tests/testing.h"

namespace {

using testing_helpers::read_file;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

class SweepCli : public cli::SharedDirSuite<SweepCli> {
 protected:
  static void SetUpTestSuite() {
    make_dir("sweep-cli");
    ASSERT_EQ(cli::run("init-checkpoint --model tiny --seed 0 -o " + path("tiny.safetensors")).exit_code, 0);
    std::filesystem::copy_file(testing_paths::source_dir() + "/examples/sweep-tiny.json",
                               path("sweep-tiny.json"));
  }
  // The example swept once per process, by the first test that reads it.
  static const cli::Result& swept() {
    if (!run_)
      run_ = cli::run("sweep " + path("sweep-tiny.json") + " --results " + path("a.jsonl") +
                      " --json " + path("a.json") + " --svg " + path("a.svg"));
    return *run_;
  }
  static nlohmann::json point(int64_t index) {
    for (const std::string& line : lines_of(read_file(path("a.jsonl")))) {
      const nlohmann::json j = nlohmann::json::parse(line);
      if (j.contains("index") && j["index"] == index) return j;
    }
    return {};
  }
  inline static std::optional<cli::Result> run_;
};

TEST_F(SweepCli, EachSharedStageRunsOncePerDistinctKey) {
  ASSERT_EQ(swept().exit_code, 0) << swept().err;
  const nlohmann::json j = json_file(path("a.json"));
  EXPECT_EQ(j["points"], 32);
  EXPECT_EQ(j["run"], 32);
  const nlohmann::json& s = j["shared_work"];
  EXPECT_EQ(s["float_graphs"], 1);   // no axis changes the float graph
  EXPECT_EQ(s["quantizations"], 2);  // weight_bits 4, 8
  // Partitions: 2 widths x 2 chip budgets x 2 synapse memories (clock and placer do not
  // partition); the 4 of --chips 1 fail there.
  EXPECT_EQ(s["partitions"], 8);
  // Mappings: the 2 feasible partitions per width x 2 placers; the clock re-prices them.
  EXPECT_EQ(s["mappings"], 8);
  EXPECT_EQ(s["functional_runs"], 8);
  EXPECT_EQ(s["chunk_reports"], 16);
  EXPECT_CONTAINS(swept().out, "shared work: 1 float graph(s), 2 quantization(s), 8 partition(s)");
}

TEST_F(SweepCli, AnInfeasiblePointIsRecordedWithItsErrorAndTheOthersStillRun) {
  ASSERT_EQ(swept().exit_code, 0) << swept().err;
  const nlohmann::json j = json_file(path("a.json"));
  EXPECT_EQ(j["feasible"], 16);
  ASSERT_EQ(j["infeasible"].size(), 16u);
  for (const nlohmann::json& f : j["infeasible"]) {
    EXPECT_EQ(f["values"]["chips"], 1);
    EXPECT_CONTAINS(f["error"].get<std::string>(), "--chips 1 holds 156 tiles");
  }
  const nlohmann::json failed = point(0);
  EXPECT_CONTAINS(failed["error"].get<std::string>(), "give --chips 5 or more");
  EXPECT_FALSE(failed.contains("latency_us"));
  EXPECT_CONTAINS(swept().out, "infeasible, 16 point(s) (0, 1, 2, 3, 4, 5, 6, 7, ...): --chips 1");
}

TEST_F(SweepCli, TheResultsFileHoldsTheSpecThenEveryPointSortedWithoutTimings) {
  ASSERT_EQ(swept().exit_code, 0) << swept().err;
  const std::vector<std::string> lines = lines_of(read_file(path("a.jsonl")));
  ASSERT_EQ(lines.size(), 33u);
  const nlohmann::json head = nlohmann::json::parse(lines[0]);
  EXPECT_EQ(head["sweep"], json_file(path("sweep-tiny.json")));
  for (size_t i = 1; i < lines.size(); ++i) {
    const nlohmann::json p = nlohmann::json::parse(lines[i]);
    EXPECT_EQ(p["index"], static_cast<int64_t>(i - 1));
    EXPECT_FALSE(p.contains("compile_s"));
    EXPECT_TRUE(p.contains("values"));
  }
  const nlohmann::json feasible = point(31);
  for (const char* key : {"chips", "tiles", "latency_cycles", "latency_us", "paper_mj",
                          "hardware_mj", "packet_hops", "peak_link_flits", "breakdown_cycles",
                          "hardware_terms_mj"})
    EXPECT_TRUE(feasible.contains(key)) << key;
  const std::vector<std::string> times = lines_of(read_file(path("a.times.jsonl")));
  ASSERT_EQ(times.size(), 32u);
  EXPECT_TRUE(nlohmann::json::parse(times[0]).contains("compile_s"));
}

TEST_F(SweepCli, TheFrontIsPrintedWrittenAsJsonAndDrawnAndViewDrawsTheSamePicture) {
  ASSERT_EQ(swept().exit_code, 0) << swept().err;
  EXPECT_CONTAINS(swept().out, "Pareto front over (latency, hardware energy, chips)");
  const nlohmann::json j = json_file(path("a.json"));
  ASSERT_GE(j["front"].size(), 1u);
  // No feasible point beats a front point on all three objectives.
  for (const nlohmann::json& f : j["front"]) {
    EXPECT_TRUE(f.contains("compile_s"));
    for (int64_t i = 0; i < 32; ++i) {
      const nlohmann::json p = point(i);
      if (p.contains("error")) continue;
      const bool no_worse = p["latency_us"] <= f["latency_us"] &&
                            p["hardware_mj"] <= f["hardware_mj"] && p["chips"] <= f["chips"];
      const bool better = p["latency_us"] < f["latency_us"] ||
                          p["hardware_mj"] < f["hardware_mj"] || p["chips"] < f["chips"];
      EXPECT_FALSE(no_worse && better) << "point " << i << " beats " << f["index"];
    }
  }
  const std::string svg = read_file(path("a.svg"));
  EXPECT_CONTAINS(svg, "<svg");
  EXPECT_CONTAINS(svg, "data-front=\"1\"");
  EXPECT_CONTAINS(svg, "class=\"front\"");
  size_t circles = 0;
  for (size_t at = svg.find("data-index="); at != std::string::npos;
       at = svg.find("data-index=", at + 1))
    ++circles;
  EXPECT_EQ(circles, 16u);  // the feasible points
  const auto v = cli::run("view " + path("a.jsonl") + " -o " + path("v.svg") + " --json " +
                          path("v.json"));
  ASSERT_EQ(v.exit_code, 0) << v.err;
  EXPECT_EQ(read_file(path("v.svg")), svg);
  EXPECT_EQ(json_file(path("v.json"))["front"].size(), j["front"].size());
}

TEST_F(SweepCli, APointEqualsCompileAndSimulateOfItsOwnProfile) {
  ASSERT_EQ(swept().exit_code, 0) << swept().err;
  // Point 17: 5 chips, 150 MHz, greedy, 32768 synapse bytes, 8-bit weights; its clock only
  // re-prices the mapping another point compiled.
  const nlohmann::json p = point(17);
  ASSERT_EQ(p["values"], nlohmann::json::parse(R"({"chips":5,"clock_mhz":150,"placer":"greedy",
      "synapse_bytes_per_tile":32768,"weight_bits":8})"));
  nlohmann::json profile =
      nlohmann::json::parse(read_file(testing_paths::source_dir() + "/models/hw/tianjic.json"));
  profile["clock_mhz"]["value"] = 150;
  profile["synapse_bytes_per_tile"]["value"] = 32768;
  std::ofstream(path("p17.json")) << profile.dump(2);
  const auto c = cli::run("compile " + path("tiny.safetensors") + " --hw " + path("p17.json") +
                          " --chips 5 --strategy greedy --weight-bits 8 --report-count 0 -o " +
                          path("p17.ntb"));
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto s = cli::run("simulate " + path("p17.ntb") + " --synthetic --seed 0 --json " +
                          path("p17.sim.json"));
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const nlohmann::json sim = json_file(path("p17.sim.json"));
  EXPECT_EQ(sim["episode"]["latency_cycles"], p["latency_cycles"]);
  EXPECT_EQ(sim["energy"]["hardware_mj"], p["hardware_mj"]);
  EXPECT_EQ(sim["traffic"]["packet_hops"], p["packet_hops"]);
  EXPECT_EQ(sim["traffic"]["peak_link_flits"], p["peak_link_flits"]);
}

TEST_F(SweepCli, AnInterruptedSweepResumesToTheBytesOfAnUninterruptedOne) {
  ASSERT_EQ(swept().exit_code, 0) << swept().err;
  const std::string whole = read_file(path("a.jsonl"));
  // The crash: 24 points written, the 25th cut in the middle of its line.
  size_t cut = 0;
  for (int line = 0; line < 25; ++line) cut = whole.find('\n', cut) + 1;
  cut += (whole.find('\n', cut) - cut) / 2;
  std::ofstream(path("b.jsonl"), std::ios::binary) << whole.substr(0, cut);
  const auto r = cli::run("sweep " + path("sweep-tiny.json") + " --results " + path("b.jsonl") +
                          " --json " + path("b.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_file(path("b.jsonl")), whole);
  const nlohmann::json j = json_file(path("b.json"));
  EXPECT_EQ(j["reused"], 24);
  EXPECT_EQ(j["run"], 8);
  // A finished file: nothing runs, nothing changes.
  const auto again = cli::run("sweep " + path("sweep-tiny.json") + " --results " +
                              path("b.jsonl") + " --json " + path("c.json"));
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(json_file(path("c.json"))["run"], 0);
  EXPECT_EQ(read_file(path("b.jsonl")), whole);
}

TEST_F(SweepCli, AResultsFileOfAnotherSpecIsRefusedNamingTheFirstDifferenceUnlessForced) {
  ASSERT_EQ(swept().exit_code, 0) << swept().err;
  nlohmann::json other = json_file(path("sweep-tiny.json"));
  other["axes"] = {{"chips", {5}}, {"clock_mhz", {200}}, {"placer", {"greedy"}}};
  std::ofstream(path("other.json")) << other.dump(2);
  std::filesystem::copy_file(path("a.jsonl"), path("d.jsonl"));
  const auto r = cli::run("sweep " + path("other.json") + " --results " + path("d.jsonl"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_CONTAINS(r.err, "holds the results of another spec (first difference: "
                         "axes.chips[0]: 5 in " + path("other.json") + ", 1 in the file)");
  EXPECT_CONTAINS(r.err, "--force");
  EXPECT_EQ(read_file(path("d.jsonl")), read_file(path("a.jsonl")));
  const auto forced =
      cli::run("sweep " + path("other.json") + " --results " + path("d.jsonl") + " --force");
  ASSERT_EQ(forced.exit_code, 0) << forced.err;
  const std::vector<std::string> lines = lines_of(read_file(path("d.jsonl")));
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(nlohmann::json::parse(lines[0])["sweep"], other);
}

TEST_F(SweepCli, BadInputIsRefusedBeforeAnyPointRunsAndWritesNothing) {
  nlohmann::json bad = json_file(path("sweep-tiny.json"));
  bad["axes"]["router_delay"] = {1, 2};
  std::ofstream(path("bad.json")) << bad.dump(2);
  const auto r = cli::run("sweep " + path("bad.json") + " --results " + path("bad.jsonl") +
                          " --json " + path("bad.out.json") + " --svg " + path("bad.svg"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_CONTAINS(r.err, "axis 'router_delay' is not a figure of a hardware profile");
  EXPECT_CONTAINS(r.err, "router_delay_cycles");
  EXPECT_FALSE(std::filesystem::exists(path("bad.jsonl")));
  EXPECT_FALSE(std::filesystem::exists(path("bad.out.json")));
  EXPECT_FALSE(std::filesystem::exists(path("bad.svg")));
}

}  // namespace
