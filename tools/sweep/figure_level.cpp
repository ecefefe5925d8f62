#include "tools/sweep/figure_level.h"

#include <set>
#include <string>

namespace sweep {
namespace {

// The fields the partition reads (compiler/mapping/partition.cpp: the tile limits, the mesh,
// the chip bound, weight streaming, the profile's default width; fold_work.cpp: the lane widths
// the balanced allocation predicts busy time from; traffic.cpp: the flits of a value packet).
const std::set<std::string>& partition_fields() {
  static const std::set<std::string> keys = {
      "mesh_width",        "mesh_height",    "axons_per_tile",    "neurons_per_tile",
      "synapse_bytes_per_tile", "neuron_state_entries", "max_chips", "weight_streaming",
      "weight_bits",       "synapse_lanes",  "soma_lanes",        "mac_lanes",
      "ann_ops_per_cycle", "flit_bits",      "value_payload_bits"};
  return keys;
}

// The fields only the simulator's timing model reads (sim/timing.cpp, sim/network*.cpp); the
// energy fields are the energy model's. Any field in neither list is taken as read by the
// mapping's checks (drc.cpp: fan_out_per_neuron, routing_entries_per_tile, dram_bytes_per_cycle).
const std::set<std::string>& timing_fields() {
  static const std::set<std::string> keys = {
      "clock_mhz",         "inject_flits_per_cycle",   "router_delay_cycles",
      "link_delay_cycles", "interchip_latency_cycles", "interchip_bits_per_cycle",
      "barrier_per_step",  "barrier_cycles",           "min_step_cycles",
      "noc_virtual_channels", "noc_buffer_flits",      "credit_delay_cycles",
      "y_hop_extra_cycles"};
  return keys;
}

}  // namespace

FigureLevel figure_level(const runtime::ProfileField& field) {
  const std::string name = field.name;
  if (field.energy) return FigureLevel::simulate;
  if (name == "membrane_bits") return FigureLevel::quantize;
  if (partition_fields().count(name)) return FigureLevel::partition;
  if (timing_fields().count(name)) return FigureLevel::simulate;
  return FigureLevel::mapping;
}

const char* figure_level_name(FigureLevel level) {
  switch (level) {
    case FigureLevel::quantize: return "quantize";
    case FigureLevel::partition: return "partition";
    case FigureLevel::mapping: return "mapping";
    case FigureLevel::simulate: return "simulate";
  }
  return "";
}

}  // namespace sweep
