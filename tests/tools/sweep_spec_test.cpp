// The sweep's spec, point sets, Pareto front and results file, without running a point: grid and
// Latin-hypercube point sets (counts, determinism, values inside the axes), every bad input
// refused naming the axis and the limit, the front of a hand-checked set, a torn last line
// ignored and a damaged one refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "tests/testing.h"
#include "tools/sweep/pareto.h"
#include "tools/sweep/results_file.h"
#include "tools/sweep/sweep_spec.h"

namespace {

using testing_helpers::message_of;

class SweepSpecTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing_paths::temp_dir("sweep-spec");
    std::ofstream(dir_ + "/ck.safetensors") << "x";  // the spec checks that the file exists
  }
  nlohmann::json spec(const nlohmann::json& axes) const {
    return {{"checkpoint", "ck.safetensors"}, {"axes", axes}};
  }
  sweep::SweepSpec parse(const nlohmann::json& j) const { return sweep::parse_spec(j, dir_); }
  std::string error_of(const nlohmann::json& j) const {
    return message_of([&] { (void)parse(j); });
  }
  std::string dir_;
};

TEST_F(SweepSpecTest, TheGridHoldsEveryCombinationOnceFirstAxisSlowest) {
  const sweep::SweepSpec s = parse(spec({{"mesh_width", {4, 8, 12}},
                                         {"placer", {"anneal", "greedy"}},
                                         {"energy.hop_pj", {{"from", 1}, {"to", 8}, {"log_step", 2}}}}));
  ASSERT_EQ(s.axes.size(), 3u);
  EXPECT_EQ(s.axes[0].key, "energy.hop_pj");  // axes in key order
  EXPECT_EQ(s.axes[0].values.size(), 4u);     // 1, 2, 4, 8
  const std::vector<sweep::PointCoords> points = sweep::sweep_points(s);
  ASSERT_EQ(points.size(), 4u * 3u * 2u);
  std::set<sweep::PointCoords> distinct(points.begin(), points.end());
  EXPECT_EQ(distinct.size(), points.size());
  EXPECT_EQ(points[0], (sweep::PointCoords{0, 0, 0}));
  EXPECT_EQ(points[1], (sweep::PointCoords{0, 0, 1}));  // the last axis fastest
  EXPECT_EQ(sweep::point_values(s, points[1])["placer"], "greedy");
  EXPECT_EQ(sweep::point_values(s, points.back())["energy.hop_pj"].get<double>(), 8.0);
}

TEST_F(SweepSpecTest, ALinearRangeOfAnIntegerFigureStepsFromItsStartToItsEnd) {
  const sweep::SweepSpec s =
      parse(spec({{"synapse_bytes_per_tile", {{"from", 16384}, {"to", 65536}, {"step", 16384}}}}));
  std::vector<int64_t> values;
  for (const nlohmann::json& v : s.axes[0].values) values.push_back(v.get<int64_t>());
  EXPECT_EQ(values, (std::vector<int64_t>{16384, 32768, 49152, 65536}));
  EXPECT_TRUE(s.axes[0].values[0].is_number_integer());
}

TEST_F(SweepSpecTest, ALatinHypercubeIsDeterministicForItsSeedAndCoversEachAxisEvenly) {
  nlohmann::json j = spec({{"mesh_width", {{"from", 2}, {"to", 11}, {"step", 1}}},
                           {"clock_mhz", {{"from", 100}, {"to", 400}, {"step", 100}}}});
  j["sample"] = {{"kind", "latin_hypercube"}, {"count", 20}, {"seed", 3}};
  const sweep::SweepSpec s = parse(j);
  const std::vector<sweep::PointCoords> a = sweep::sweep_points(s), b = sweep::sweep_points(s);
  ASSERT_EQ(a.size(), 20u);
  EXPECT_EQ(a, b);
  j["sample"]["seed"] = 4;
  EXPECT_NE(sweep::sweep_points(parse(j)), a);
  // 20 points over 4 clock values: each taken 5 times; over 10 widths: each twice.
  for (size_t k = 0; k < 2; ++k) {
    std::map<int64_t, int> taken;
    for (const sweep::PointCoords& p : a) {
      ASSERT_GE(p[k], 0);
      ASSERT_LT(p[k], static_cast<int64_t>(s.axes[k].values.size()));
      ++taken[p[k]];
    }
    EXPECT_EQ(taken.size(), s.axes[k].values.size());
    for (const auto& [value, times] : taken)
      EXPECT_EQ(times, 20 / static_cast<int>(s.axes[k].values.size())) << s.axes[k].key;
  }
}

TEST_F(SweepSpecTest, ARandomSampleIsDeterministicAndInsideTheAxes) {
  nlohmann::json j = spec({{"mesh_width", {4, 8}}, {"placer", {"anneal", "greedy", "hilbert"}}});
  j["sample"] = {{"kind", "random"}, {"count", 9}, {"seed", 11}};
  const sweep::SweepSpec s = parse(j);
  const std::vector<sweep::PointCoords> a = sweep::sweep_points(s);
  EXPECT_EQ(a, sweep::sweep_points(s));
  ASSERT_EQ(a.size(), 9u);
  for (const sweep::PointCoords& p : a) {
    EXPECT_LT(p[0], 2);
    EXPECT_LT(p[1], 3);
  }
}

TEST_F(SweepSpecTest, EveryBadInputIsRefusedNamingTheAxisAndTheLimit) {
  const std::string unknown = error_of(spec({{"clock", {1}}}));
  EXPECT_CONTAINS(unknown, "axis 'clock' is not a figure");
  EXPECT_CONTAINS(unknown, "clock_mhz");
  EXPECT_CONTAINS(unknown, "energy.hop_pj");
  const std::string range = error_of(spec({{"mesh_width", {4, 0}}}));
  EXPECT_CONTAINS(range, "axis 'mesh_width': the value 0 is outside the figure's range");
  EXPECT_CONTAINS(range, "[1,");
  EXPECT_CONTAINS(error_of(spec({{"mesh_width", nlohmann::json::array()}})),
                  "axis 'mesh_width' has no values");
  EXPECT_CONTAINS(error_of(spec({{"clock_mhz", {{"from", 100}, {"to", 300}, {"step", 0}}}})),
                  "axis 'clock_mhz': \"step\" is 0; it must be a positive number");
  EXPECT_CONTAINS(error_of(spec({{"clock_mhz", {{"from", 100}, {"to", 300}, {"step", -5}}}})),
                  "\"step\" is -5");
  EXPECT_CONTAINS(error_of(spec({{"clock_mhz", {{"from", 100}, {"to", 300}, {"log_step", 1}}}})),
                  "\"log_step\" is 1; it must be a factor above 1");
  EXPECT_CONTAINS(error_of(spec({{"placer", {"anneal", "simplex"}}})),
                  "axis 'placer': \"simplex\" is not a placer; the placers are: ");
  EXPECT_CONTAINS(error_of(spec({{"weight_bits", {8, 6}}})),
                  "axis 'weight_bits': 6 bits is not a width the 'tianjic' profile allows");
  EXPECT_CONTAINS(error_of(spec({{"mesh_width", {4.5}}})), "axis 'mesh_width': 4.5 is not an integer");
  EXPECT_CONTAINS(error_of(spec({{"weight_streaming", {1}}})), "is not true or false");
  EXPECT_CONTAINS(error_of(spec({{"allowed_weight_bits", {{4, 8}}}})), "cannot be an axis");
  EXPECT_CONTAINS(error_of(spec({{"chips", {-1}}})), "axis 'chips': -1 chips is below 0");
  nlohmann::json zero = spec({{"mesh_width", {4}}});
  zero["sample"] = {{"kind", "latin_hypercube"}, {"count", 0}};
  EXPECT_CONTAINS(error_of(zero), "sample.count is 0; it must be in [1,");
  nlohmann::json kind = spec({{"mesh_width", {4}}});
  kind["sample"] = {{"kind", "sobol"}, {"count", 4}};
  EXPECT_CONTAINS(error_of(kind), "sample.kind 'sobol' is unknown");
  nlohmann::json typo = spec({{"mesh_width", {4}}});
  typo["axis"] = nlohmann::json::object();
  EXPECT_CONTAINS(error_of(typo), "the spec has the unknown key 'axis'");
  EXPECT_CONTAINS(error_of({{"checkpoint", "missing.safetensors"}}), "does not exist");
}

TEST_F(SweepSpecTest, FirstDifferenceNamesThePathAndBothValues) {
  const nlohmann::json a = spec({{"mesh_width", {4, 8}}});
  const nlohmann::json b = spec({{"mesh_width", {4, 12}}});
  EXPECT_EQ(sweep::first_difference(a, a, "here", "there"), "");
  EXPECT_EQ(sweep::first_difference(a, b, "here", "there"), "axes.mesh_width[1]: 8 here, 12 there");
}

TEST(SweepPareto, TheFrontOfAHandCheckedSetKeepsTheUndominatedAndListsEqualPoints) {
  // (latency, energy, chips): 0 and 1 trade latency for energy; 2 is beaten by 0 on every
  // objective; 3 equals 1 (it is listed with it); 4 ties 0 on latency and energy but uses more
  // chips (beaten); 5 uses fewer chips than anyone (on the front however slow).
  const std::vector<sweep::Objectives> points = {{0, {10, 5, 2}}, {1, {20, 3, 2}}, {2, {11, 6, 2}},
                                                 {3, {20, 3, 2}}, {4, {10, 5, 3}}, {5, {50, 9, 1}}};
  const std::vector<sweep::FrontPoint> front = sweep::pareto_front(points);
  ASSERT_EQ(front.size(), 3u);
  EXPECT_EQ(front[0].index, 0);
  EXPECT_EQ(front[1].index, 1);
  EXPECT_EQ(front[1].equals, (std::vector<int64_t>{3}));
  EXPECT_EQ(front[2].index, 5);
  std::vector<sweep::Objectives> reversed(points.rbegin(), points.rend());
  const std::vector<sweep::FrontPoint> again = sweep::pareto_front(reversed);
  ASSERT_EQ(again.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(again[i].index, front[i].index);
    EXPECT_EQ(again[i].equals, front[i].equals);
  }
  EXPECT_TRUE(sweep::dominates(points[0], points[2]));
  EXPECT_FALSE(sweep::dominates(points[1], points[3]));
}

TEST_F(SweepSpecTest, AResultsFileWithATornLastLineIsReadWithoutItAndADamagedLineIsRefused) {
  const std::string file = dir_ + "/r.jsonl";
  const nlohmann::json s = spec({{"mesh_width", {4, 8}}});
  std::ofstream(file) << sweep::header_line(s) << "\n{\"index\":1,\"chips\":2}\n{\"index\":0,\"ch";
  const sweep::ResultsFile r = sweep::read_results(file, 2);
  EXPECT_TRUE(r.torn);
  EXPECT_EQ(r.spec, s);
  ASSERT_EQ(r.lines.size(), 1u);
  EXPECT_EQ(r.lines.at(1), "{\"index\":1,\"chips\":2}");
  std::ofstream(file) << sweep::header_line(s) << "\n{\"index\":1\n{\"index\":0}\n";
  EXPECT_CONTAINS(message_of([&] { (void)sweep::read_results(file, 2); }),
                  "line 2 is not a point's result");
  std::ofstream(file) << sweep::header_line(s) << "\n{\"index\":7}\n";
  EXPECT_CONTAINS(message_of([&] { (void)sweep::read_results(file, 2); }),
                  "has the index 7, outside this sweep's 2 points");
  EXPECT_EQ(sweep::times_path("a/b.jsonl"), "a/b.times.jsonl");
}

}  // namespace
