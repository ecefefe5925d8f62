// The sweep shares a partition between points that differ only in figures it takes as not read
// by the partition, and a placement and routes between points that differ only in timing
// figures (tools/sweep/figure_level.h). On the tiny model, each such figure changed alone leaves
// the partition (and, for a timing figure, the placed and routed map) as the base profile makes
// it: the lists hold.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "compiler/driver/driver.h"
#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/model_config.h"
#include "compiler/frontend/synthetic_checkpoint.h"
#include "compiler/mapping/core_map_json.h"
#include "compiler/mapping/partition.h"
#include "compiler/mapping/traffic.h"
#include "runtime/hardware_profile.h"
#include "tests/test_paths.h"
#include "tools/sweep/figure_level.h"

namespace {

// The profile with `key` moved to another value inside its range (x2, or /2 at the top, 1 from
// 0; a flag flipped); false when the field cannot move.
bool vary(runtime::HardwareProfile& hw, const std::string& key) {
  bool moved = false;
  runtime::for_each_profile_field(hw, [&](const runtime::ProfileField& f, auto& member) {
    using T = std::decay_t<decltype(member)>;
    if (key != f.key) return;
    if constexpr (std::is_same_v<T, bool>) {
      member = !member;
      moved = true;
    } else if constexpr (std::is_arithmetic_v<T>) {
      const double v = static_cast<double>(member);
      double next = v == 0 ? 1 : v * 2;
      if (next > f.max) next = v / 2;
      if (std::is_integral_v<T>) next = std::round(next);
      if (next != v && next >= f.min && next <= f.max) {
        member = static_cast<T>(next);
        moved = true;
      }
    }
  });
  return moved;
}

TEST(SweepFigureLevel, FiguresPastThePartitionLeaveItAndTimingFiguresLeaveThePlacementAsTheBaseMakesThem) {
  const std::string dir = testing_paths::temp_dir("sweep-figure-level");
  const frontend::SyntheticCheckpoint ckpt = frontend::make_synthetic_checkpoint(
      frontend::load_model_config("tiny"), 1, 1, frontend::SieForm::training);
  driver::CompileOptions options;
  options.checkpoint = dir + "/tiny.safetensors";
  frontend::write_safetensors(options.checkpoint, ckpt.tensors, ckpt.metadata);
  options.stop_after = "quantize";
  const driver::Compilation c = driver::compile(options);
  const mapping::TrafficProfile traffic = mapping::profile_traffic(c.fixed, {c.calibration.front()});
  const runtime::HardwareProfile base = c.hw;
  const auto partitioned = [&](const runtime::HardwareProfile& hw) {
    return mapping::partition_with_traffic(c.fixed, hw, {}, traffic);
  };
  driver::CompileOptions route;
  route.stop_after = "route";
  route.mapping.strategy = "greedy";
  const auto routed = [&](const runtime::HardwareProfile& hw) {
    return mapping::core_map_json(
        driver::place_route_codegen(c.fixed, hw, partitioned(hw), route).map);
  };
  const nlohmann::json base_partition = mapping::core_map_json(partitioned(base));
  const nlohmann::json base_routes = routed(base);
  int checked = 0;
  for (const runtime::ProfileField& f : runtime::profile_fields()) {
    const sweep::FigureLevel level = sweep::figure_level(f);
    // The energy figures are EnergyCosts, which no compiler stage is given a field of.
    if (f.energy || level == sweep::FigureLevel::partition || level == sweep::FigureLevel::quantize)
      continue;
    runtime::HardwareProfile varied = base;
    if (!vary(varied, f.key)) continue;
    EXPECT_EQ(mapping::core_map_json(partitioned(varied)), base_partition) << f.key;
    if (level == sweep::FigureLevel::simulate) {
      EXPECT_EQ(routed(varied), base_routes) << f.key;
    }
    ++checked;
  }
  EXPECT_GE(checked, 15);
}

}  // namespace
