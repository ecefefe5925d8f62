// Golden tests of the compiler passes, in the FileCheck manner (docs/ir.md, "Golden pass tests"):
// each tests/compiler/passes/golden/<pass>/<case>.ir is parsed, verified, run through <pass>,
// verified again and printed with its parameters inline; the text must equal
// <case>.expected.ir. NEUROTILE_UPDATE_GOLDEN=1 writes the expected files instead (review them).
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "compiler/passes/orthogonal_as_linear.h"
#include "compiler/passes/pipeline.h"
#include "compiler/passes/quantize.h"
#include "ir/parser.h"
#include "ir/printer.h"
#include "ir/verifier.h"
#include "tests/test_paths.h"
#include "tests/testing.h"

namespace {

namespace fs = std::filesystem;

const ir::PrintOptions kPrint{4096};  // golden graphs are small: every parameter inline

fs::path golden_dir() { return fs::path(testing_paths::source_dir()) / "tests/compiler/passes/golden"; }

// Two deterministic observations of the graph's inputs (all fixed): spikes 0/1 with about one
// element in three firing, counts n·unit with n in {0, 1, 2}, token ids 0/1, reals in [-2, 2].
std::vector<ir::Inputs> golden_observations(const ir::Graph& graph) {
  std::vector<ir::Inputs> observations(2);
  for (size_t o = 0; o < observations.size(); ++o)
    for (ir::ValueId id : graph.inputs) {
      const ir::Value& v = graph.value(id);
      ir::Tensor t = ir::make_tensor(v.shape);
      for (size_t i = 0; i < t.data.size(); ++i) {
        switch (v.domain) {
          case ir::Domain::spike: t.data[i] = (i * 7 + o * 3) % 3 == 0 ? 1.0 : 0.0; break;
          case ir::Domain::count: t.data[i] = static_cast<double>((i * 5 + o) % 3) * v.unit; break;
          case ir::Domain::token: t.data[i] = static_cast<double>((i + o) % 2); break;
          case ir::Domain::real:
            t.data[i] = (static_cast<double>((i * 37 + o * 11) % 17) - 8.0) / 4.0;
            break;
        }
      }
      observations[o][v.name] = std::move(t);
    }
  return observations;
}

using GoldenPass = std::function<ir::Graph(ir::Graph, const std::vector<ir::Inputs>&)>;

// Every pass by its file name: the float pipeline's, orthogonal_as_linear and quantize (8-bit
// weights, 24-bit membranes, calibrated on the observations).
const std::map<std::string, GoldenPass>& golden_passes() {
  static const std::map<std::string, GoldenPass> all = [] {
    std::map<std::string, GoldenPass> m;
    for (const passes::Pass& p : passes::pipeline_passes()) {
      const passes::PassFunction run = p.run;
      m[p.name] = [run](ir::Graph g, const std::vector<ir::Inputs>& observations) {
        std::vector<std::string> notes;
        passes::PassContext context{observations, notes};
        return run(std::move(g), context);
      };
    }
    m["orthogonal_as_linear"] = [](ir::Graph g, const std::vector<ir::Inputs>&) {
      return passes::orthogonal_as_linear(std::move(g));
    };
    m["quantize"] = [](ir::Graph g, const std::vector<ir::Inputs>& observations) {
      return passes::quantize(g, passes::QuantizeOptions{}, observations);
    };
    return m;
  }();
  return all;
}

struct GoldenCase {
  std::string pass;
  fs::path input;     // <case>.ir
  fs::path expected;  // <case>.expected.ir
};

bool is_expected_file(const fs::path& p) {
  const std::string name = p.filename().string();
  return name.size() > 12 && name.compare(name.size() - 12, 12, ".expected.ir") == 0;
}

std::vector<GoldenCase> golden_cases() {
  std::vector<GoldenCase> cases;
  if (!fs::is_directory(golden_dir())) return cases;
  for (const auto& pass_dir : fs::directory_iterator(golden_dir())) {
    if (!pass_dir.is_directory()) continue;
    for (const auto& file : fs::directory_iterator(pass_dir.path())) {
      const fs::path p = file.path();
      if (p.extension() != ".ir" || is_expected_file(p)) continue;
      fs::path expected = p;
      expected.replace_extension(".expected.ir");
      cases.push_back({pass_dir.path().filename().string(), p, expected});
    }
  }
  std::sort(cases.begin(), cases.end(),
            [](const GoldenCase& a, const GoldenCase& b) { return a.input < b.input; });
  return cases;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  size_t from = 0;
  while (from < text.size()) {
    const size_t end = text.find('\n', from);
    lines.push_back(text.substr(from, end == std::string::npos ? std::string::npos : end - from));
    if (end == std::string::npos) break;
    from = end + 1;
  }
  return lines;
}

// A line diff from `want` to `got` ("-" only in want, "+" only in got, " " both), by the longest
// common subsequence of lines.
std::string line_diff(const std::string& want, const std::string& got) {
  const std::vector<std::string> a = lines_of(want), b = lines_of(got);
  std::vector<std::vector<int>> lcs(a.size() + 1, std::vector<int>(b.size() + 1, 0));
  for (size_t i = a.size(); i-- > 0;)
    for (size_t j = b.size(); j-- > 0;)
      lcs[i][j] = a[i] == b[j] ? lcs[i + 1][j + 1] + 1 : std::max(lcs[i + 1][j], lcs[i][j + 1]);
  std::string out;
  size_t i = 0, j = 0;
  while (i < a.size() || j < b.size()) {
    if (i < a.size() && j < b.size() && a[i] == b[j]) {
      out += "  " + a[i++] + "\n";
      ++j;
    } else if (i < a.size() && (j == b.size() || lcs[i + 1][j] >= lcs[i][j + 1])) {
      out += "- " + a[i++] + "\n";
    } else {
      out += "+ " + b[j++] + "\n";
    }
  }
  return out;
}

class Golden : public ::testing::TestWithParam<GoldenCase> {};

TEST_P(Golden, PassOutputPrintsAsTheExpectedFile) {
  const GoldenCase& c = GetParam();
  const auto pass = golden_passes().find(c.pass);
  ASSERT_NE(pass, golden_passes().end())
      << "golden folder '" << c.pass << "' names no pass (compiler/passes/<pass>.h)";
  ir::ParseOptions options;
  options.source_name = fs::relative(c.input, testing_paths::source_dir()).string();
  const ir::Graph input = ir::parse(testing_helpers::read_file(c.input.string()), options);
  ASSERT_TRUE(ir::verify_all(input).empty())
      << options.source_name << " is not a valid graph: " << ir::verify_all(input).front();
  const ir::Graph output = pass->second(input, golden_observations(input));
  ASSERT_TRUE(ir::verify_all(output).empty()) << ir::verify_all(output).front();
  const std::string got = ir::print(output, kPrint);
  if (const char* update = std::getenv("NEUROTILE_UPDATE_GOLDEN"); update && std::string(update) == "1") {
    std::ofstream(c.expected, std::ios::binary) << got;
    GTEST_SKIP() << "wrote " << c.expected.string();
  }
  ASSERT_TRUE(fs::exists(c.expected))
      << c.expected.string() << " is missing: run with NEUROTILE_UPDATE_GOLDEN=1 to write it";
  const std::string want = testing_helpers::read_file(c.expected.string());
  EXPECT_EQ(got, want) << c.pass << " on " << options.source_name
                       << " differs from the expected file (- expected, + got):\n"
                       << line_diff(want, got);
}

std::string case_name(const ::testing::TestParamInfo<GoldenCase>& info) {
  std::string name = info.param.pass + "_" + info.param.input.stem().string();
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(Passes, Golden, ::testing::ValuesIn(golden_cases()), case_name);

TEST(GoldenCases, EveryPassHasAtLeastOneCase) {
  std::map<std::string, int> cases;
  for (const GoldenCase& c : golden_cases()) ++cases[c.pass];
  for (const auto& [name, pass] : golden_passes())
    EXPECT_GT(cases[name], 0) << "no golden case for " << name << " in " << golden_dir().string();
}

TEST(GoldenCases, TheDiffShowsOnlyTheChangedLines) {
  EXPECT_EQ(line_diff("a\nb\nc\n", "a\nB\nc\n"), "  a\n- b\n+ B\n  c\n");
  EXPECT_EQ(line_diff("a\n", "a\nb\n"), "  a\n+ b\n");
}

}  // namespace
