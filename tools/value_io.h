// Values in and out of the interpreter as safetensors: `eval --dump` and `eval --feed`.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "ir/graph.h"
#include "ir/interpreter.h"

namespace tools {

// Throws ir::Error naming `name` and the closest value names when the graph has no such value.
void require_value(const ir::Graph& graph, const std::string& name);

// Writes the kept values `names` of `result`: a timed value as [T, ...shape], a fixed one as its
// shape, in float32 or float64 as the run's precision.
void write_dump(const std::string& path, const ir::Graph& graph, const ir::RunResult& result,
                const std::vector<std::string>& names, ir::Precision precision);

// "NAME=FILE.safetensors": the tensor NAME of the file (or its only tensor) as a trace of the
// graph's value NAME, whose shape ([T, ...] for timed values) must match.
std::pair<std::string, ir::Trace> read_feed(const ir::Graph& graph, const std::string& spec);

}  // namespace tools
