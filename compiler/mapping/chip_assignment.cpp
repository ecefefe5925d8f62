#include "compiler/mapping/chip_assignment.h"

#include <metis.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <tuple>

#include "ir/error.h"

namespace mapping {

namespace {

// The slice graph without direction: both directions of a pair merged, self-edges dropped.
struct UndirectedGraph {
  std::vector<idx_t> offsets;       // compressed rows, per slice
  std::vector<idx_t> neighbours;
  std::vector<double> flits;        // per entry of neighbours
};

UndirectedGraph undirected_graph(int32_t slices, const std::vector<TrafficEdge>& edges) {
  std::vector<std::tuple<int32_t, int32_t, double>> arcs;
  arcs.reserve(edges.size() * 2);
  for (const TrafficEdge& e : edges) {
    if (e.src == e.dst) continue;
    arcs.emplace_back(e.src, e.dst, e.flits);
    arcs.emplace_back(e.dst, e.src, e.flits);
  }
  std::sort(arcs.begin(), arcs.end());
  UndirectedGraph graph;
  graph.offsets.assign(static_cast<size_t>(slices) + 1, 0);
  for (size_t i = 0; i < arcs.size();) {
    const auto [u, v, f] = arcs[i];
    double sum = 0;
    for (; i < arcs.size() && std::get<0>(arcs[i]) == u && std::get<1>(arcs[i]) == v; ++i)
      sum += std::get<2>(arcs[i]);
    graph.neighbours.push_back(v);
    graph.flits.push_back(sum);
    ++graph.offsets[static_cast<size_t>(u) + 1];
  }
  for (size_t s = 0; s < static_cast<size_t>(slices); ++s)
    graph.offsets[s + 1] += graph.offsets[s];
  return graph;
}

// METIS wants integer weights whose total fits idx_t: the heaviest edge maps to at most 10^6
// and the whole graph to at most 10^9; every edge keeps at least weight 1 so none is free.
std::vector<idx_t> integer_weights(const std::vector<double>& flits) {
  double heaviest = 0, total = 0;
  for (const double f : flits) {
    heaviest = std::max(heaviest, f);
    total += f;
  }
  const double scale = heaviest > 0 ? std::min(1e6 / heaviest, 1e9 / total) : 0;
  std::vector<idx_t> weights(flits.size());
  for (size_t i = 0; i < flits.size(); ++i)
    weights[i] = std::max<idx_t>(1, static_cast<idx_t>(std::llround(flits[i] * scale)));
  return weights;
}

std::vector<int32_t> metis_parts(int32_t slices, UndirectedGraph& graph, int32_t parts,
                                 int32_t tiles_per_chip, uint64_t seed) {
  idx_t options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_SEED] = static_cast<idx_t>(seed % 0x7fffffffULL);
  options[METIS_OPTION_NUMBERING] = 0;
  // Allow as much imbalance as the chips' capacity does: only capacity matters, not balance.
  const double slack = double(tiles_per_chip) * parts / slices - 1;
  options[METIS_OPTION_UFACTOR] =
      static_cast<idx_t>(std::clamp(std::floor(slack * 1000), 1.0, 30000.0));
  idx_t vertices = slices, constraints = 1, nparts = parts, cut = 0;
  std::vector<idx_t> weights = integer_weights(graph.flits);
  std::vector<idx_t> part(static_cast<size_t>(slices), 0);
  const auto partition = parts <= 8 ? METIS_PartGraphRecursive : METIS_PartGraphKway;
  const int status = partition(&vertices, &constraints, graph.offsets.data(),
                               graph.neighbours.data(), nullptr, nullptr, weights.data(), &nparts,
                               nullptr, nullptr, options, &cut, part.data());
  if (status != METIS_OK)
    throw ir::Error("chip assignment: METIS failed (status " + std::to_string(status) +
                    ") cutting " + std::to_string(slices) + " slices into " +
                    std::to_string(parts) + " chips");
  return std::vector<int32_t>(part.begin(), part.end());
}

// Moves slices off overfull chips until every chip holds at most tiles_per_chip.
void repair_capacity(const UndirectedGraph& graph, int32_t chips, int32_t tiles_per_chip,
                     std::vector<int32_t>& chip_of) {
  std::vector<int64_t> held(static_cast<size_t>(chips), 0);
  for (const int32_t c : chip_of) ++held[static_cast<size_t>(c)];
  std::vector<double> link(static_cast<size_t>(chips), 0);
  for (int32_t c = 0; c < chips; ++c) {
    while (held[static_cast<size_t>(c)] > tiles_per_chip) {
      double best_gain = 0;
      int32_t best_slice = -1, best_chip = -1;
      for (size_t s = 0; s < chip_of.size(); ++s) {
        if (chip_of[s] != c) continue;
        std::fill(link.begin(), link.end(), 0.0);
        for (idx_t i = graph.offsets[s]; i < graph.offsets[s + 1]; ++i)
          link[static_cast<size_t>(chip_of[static_cast<size_t>(
              graph.neighbours[static_cast<size_t>(i)])])] += graph.flits[static_cast<size_t>(i)];
        for (int32_t d = 0; d < chips; ++d) {
          if (held[static_cast<size_t>(d)] >= tiles_per_chip) continue;
          const double gain = link[static_cast<size_t>(d)] - link[static_cast<size_t>(c)];
          if (best_slice < 0 || gain > best_gain) {
            best_gain = gain;
            best_slice = static_cast<int32_t>(s);
            best_chip = d;
          }
        }
      }
      // A chip with room exists: the total fits (checked), and chip c holds more than its share.
      chip_of[static_cast<size_t>(best_slice)] = best_chip;
      --held[static_cast<size_t>(c)];
      ++held[static_cast<size_t>(best_chip)];
    }
  }
}

// METIS numbers its parts arbitrarily, but on the board mesh the numbering decides how many
// board links the inter-chip traffic crosses. Swapping the ids of two chips' slices while that
// lowers the sum of flits x board distance (make_board's layout) puts chips that talk to each
// other side by side. Best swap first, ties to the lowest ids, until no swap helps.
void order_chips_on_board(const UndirectedGraph& graph, int32_t chips,
                          std::vector<int32_t>& chip_of) {
  const size_t n = static_cast<size_t>(chips);
  std::vector<double> flits(n * n, 0);
  for (size_t s = 0; s + 1 < graph.offsets.size(); ++s)
    for (idx_t i = graph.offsets[s]; i < graph.offsets[s + 1]; ++i)
      flits[static_cast<size_t>(chip_of[s]) * n +
            static_cast<size_t>(chip_of[static_cast<size_t>(graph.neighbours[static_cast<size_t>(i)])])] +=
          graph.flits[static_cast<size_t>(i)];
  const int32_t width = make_board(chips, 1, 1).board_width;
  const auto distance = [&](int32_t a, int32_t b) {
    return double(std::abs(a % width - b % width) + std::abs(a / width - b / width));
  };
  double total = 0;
  for (const double f : flits) total += f;
  std::vector<int32_t> position(n);  // board position of each METIS part
  for (size_t p = 0; p < n; ++p) position[p] = static_cast<int32_t>(p);
  for (int32_t pass = 0; pass < 100 * chips; ++pass) {
    double best = -1e-12 * total;
    size_t best_p = n, best_q = n;
    for (size_t p = 0; p < n; ++p)
      for (size_t q = p + 1; q < n; ++q) {
        double delta = 0;
        for (size_t r = 0; r < n; ++r) {
          if (r == p || r == q) continue;
          const double dp = distance(position[q], position[r]) - distance(position[p], position[r]);
          delta += (flits[p * n + r] - flits[q * n + r]) * dp;
        }
        if (delta < best) {
          best = delta;
          best_p = p;
          best_q = q;
        }
      }
    if (best_p == n) break;
    std::swap(position[best_p], position[best_q]);
  }
  for (int32_t& c : chip_of) c = position[static_cast<size_t>(c)];
}

}  // namespace

Board make_board(int32_t chips, int32_t mesh_width, int32_t mesh_height) {
  if (chips < 1 || mesh_width < 1 || mesh_height < 1)
    throw ir::Error("board: " + std::to_string(chips) + " chips of " +
                    std::to_string(mesh_width) + " x " + std::to_string(mesh_height) +
                    " tiles; every count must be at least 1");
  Board board;
  board.chips = chips;
  board.board_width = 1;
  while (int64_t{board.board_width} * board.board_width < chips) ++board.board_width;
  board.board_height = (chips + board.board_width - 1) / board.board_width;
  board.mesh_width = mesh_width;
  board.mesh_height = mesh_height;
  return board;
}

std::vector<int32_t> assign_chips(int32_t slices, const std::vector<TrafficEdge>& edges,
                                  int32_t chips, int32_t tiles_per_chip, uint64_t seed,
                                  int32_t trials) {
  if (trials < 1)
    throw ir::Error("chip assignment: " + std::to_string(trials) + " METIS trials; give at least 1");
  if (chips < 1 || tiles_per_chip < 1 || slices < 0)
    throw ir::Error("chip assignment: " + std::to_string(slices) + " slices on " +
                    std::to_string(chips) + " chips of " + std::to_string(tiles_per_chip) +
                    " tiles; chips and tiles per chip must be at least 1");
  if (int64_t{slices} > int64_t{chips} * tiles_per_chip) {
    const int64_t needed = (int64_t{slices} + tiles_per_chip - 1) / tiles_per_chip;
    throw ir::Error("chip assignment: " + std::to_string(slices) + " slices do not fit on " +
                    std::to_string(chips) + " chips of " + std::to_string(tiles_per_chip) +
                    " tiles (" + std::to_string(int64_t{chips} * tiles_per_chip) +
                    " tiles); give at least " + std::to_string(needed) +
                    " chips (--chips), or fold layers more so they take fewer tiles");
  }
  for (size_t e = 0; e < edges.size(); ++e)
    for (const int32_t id : {edges[e].src, edges[e].dst})
      if (id < 0 || id >= slices)
        throw ir::Error("chip assignment: traffic edge " + std::to_string(e) + " names slice " +
                        std::to_string(id) + " but there are slices 0.." +
                        std::to_string(slices - 1) + "; build the edges from the same partition");
  for (size_t e = 0; e < edges.size(); ++e)
    if (!std::isfinite(edges[e].flits) || edges[e].flits < 0)
      throw ir::Error("chip assignment: traffic edge " + std::to_string(e) + " carries " +
                      std::to_string(edges[e].flits) +
                      " flits; traffic must be a finite number of flits, at least 0");
  std::vector<int32_t> chip_of(static_cast<size_t>(slices), 0);
  const int32_t parts = std::min(chips, slices);
  if (parts <= 1) return chip_of;
  UndirectedGraph graph = undirected_graph(slices, edges);
  if (graph.neighbours.empty()) {
    for (int32_t s = 0; s < slices; ++s)
      chip_of[static_cast<size_t>(s)] =
          static_cast<int32_t>(int64_t{s} * parts / slices);
    return chip_of;
  }
  double fewest = 0;
  for (int32_t t = 0; t < trials; ++t) {
    std::vector<int32_t> trial =
        metis_parts(slices, graph, parts, tiles_per_chip, seed + static_cast<uint64_t>(t));
    repair_capacity(graph, chips, tiles_per_chip, trial);
    const double flits = interchip_traffic(edges, trial);
    if (t == 0 || flits < fewest) {
      fewest = flits;
      chip_of = std::move(trial);
    }
  }
  order_chips_on_board(graph, chips, chip_of);
  return chip_of;
}

double interchip_traffic(const std::vector<TrafficEdge>& edges,
                         const std::vector<int32_t>& chip_of_slice) {
  double flits = 0;
  for (const TrafficEdge& e : edges)
    if (chip_of_slice.at(static_cast<size_t>(e.src)) != chip_of_slice.at(static_cast<size_t>(e.dst)))
      flits += e.flits;
  return flits;
}

}  // namespace mapping
