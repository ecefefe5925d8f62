// A sweep of fake points run through sweep::run_points_mpi (or, with --serial, the serial
// sweep::run_points), for tests/sweep_mpi/sweep_mpi_test.sh:
//
//   sweep_mpi_points RESULTS COUNT [--serial]
//
// Points 0..COUNT-1, less those whose lines RESULTS already holds, are run and their lines
// appended to RESULTS by rank 0, one flushed line each, as the sweep command does; a torn last
// line (a rank killed while writing) is cut off first. Each point returns a line that depends on
// its index only (point 3's is 3 MiB long) and, under MPI, sleeps for a time of its own first,
// point 0 for far longer than the rest. Rank 0 prints how many points each rank that ran points
// reports it ran: "ran: N1 N2 ...". Test hooks, read here and not by the library:
//   SWEEP_MPI_TEST_KILL_AT=I    the worker that runs point I kills itself (SIGKILL)
//   SWEEP_MPI_TEST_THROW_AT=I   run_point throws at point I (a whole-sweep failure); "every":
//                               at every point (an unreadable checkpoint)
//   SWEEP_MPI_TEST_RANKS_DIR=D  each worker appends the indices it ran to D/rank-R.txt
//   SWEEP_MPI_TEST_SETUP_FAILS_ON=R  rank R throws before the points are shared out
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/core.h>

#include "tools/sweep/mpi_runner.h"

namespace {

std::optional<int64_t> hook(const char* name) {
  const char* value = std::getenv(name);
  if (value == nullptr || *value == '\0') return std::nullopt;
  return std::stoll(value);
}

// The line of point `index`: its bytes depend on the index only.
std::string fake_line(int64_t index) {
  uint64_t value = static_cast<uint64_t>(index) * 0x9e3779b97f4a7c15ULL + 12345;
  value ^= value >> 29;
  std::string payload;
  if (index == 3) {
    payload.resize(3 << 20);
    for (size_t i = 0; i < payload.size(); ++i)
      payload[i] = static_cast<char>('a' + (i * 7 + value) % 26);
  }
  return fmt::format(R"({{"index":{},"value":{},"payload":"{}"}})", index, value, payload);
}

// Uneven durations: point 0 takes 400 ms, the others 5 to 35 ms.
std::chrono::milliseconds fake_duration(int64_t index) {
  return std::chrono::milliseconds(index == 0 ? 400 : 5 + (index * 37 % 4) * 10);
}

int64_t index_of(const std::string& line) {
  const std::string prefix = R"({"index":)";
  if (line.rfind(prefix, 0) != 0)
    throw std::runtime_error("a results line without its index: " + line.substr(0, 80));
  return std::stoll(line.substr(prefix.size()));
}

// The indices RESULTS already holds; a last line without its newline is cut off.
std::set<int64_t> finished_points(const std::string& path) {
  std::set<int64_t> finished;
  std::ifstream in(path, std::ios::binary);
  if (!in) return finished;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  const size_t complete = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
  if (complete < text.size()) std::filesystem::resize_file(path, complete);
  for (size_t start = 0; start < complete;) {
    const size_t end = text.find('\n', start);
    finished.insert(index_of(text.substr(start, end - start)));
    start = end + 1;
  }
  return finished;
}

int run(int argc, char** argv) {
  if (argc < 3) throw std::runtime_error("usage: sweep_mpi_points RESULTS COUNT [--serial]");
  const std::string results = argv[1];
  const int64_t count = std::stoll(argv[2]);
  const bool serial = argc > 3 && std::string(argv[3]) == "--serial";
  const std::optional<int64_t> kill_at = hook("SWEEP_MPI_TEST_KILL_AT");
  const char* throw_hook = std::getenv("SWEEP_MPI_TEST_THROW_AT");
  const bool throw_every = throw_hook != nullptr && std::string(throw_hook) == "every";
  const std::optional<int64_t> throw_at =
      throw_every ? std::nullopt : hook("SWEEP_MPI_TEST_THROW_AT");
  const char* ranks_dir = std::getenv("SWEEP_MPI_TEST_RANKS_DIR");

  std::optional<sweep::MpiJob> job;
  if (!serial) job.emplace();
  const int rank = job ? job->rank() : 0;
  if (hook("SWEEP_MPI_TEST_SETUP_FAILS_ON") == rank) {
    throw std::runtime_error(fmt::format("rank {}: the fake setup failed", rank));
  }

  int64_t ran = 0;
  const sweep::RunPoint run_point = [&](int64_t index) {
    ++ran;
    if (!serial)
      std::this_thread::sleep_for(fake_duration(index));  // the lines do not depend on it
    if (kill_at == index) std::raise(SIGKILL);
    if (throw_every || throw_at == index)
      throw std::runtime_error(fmt::format("point {}: the fake point failed", index));
    if (ranks_dir != nullptr) {
      std::ofstream(fmt::format("{}/rank-{}.txt", ranks_dir, rank), std::ios::app) << index << "\n";
    }
    return fake_line(index);
  };

  std::vector<int64_t> todo;
  std::FILE* out = nullptr;
  if (rank == 0) {
    const std::set<int64_t> finished = finished_points(results);
    for (int64_t index = 0; index < count; ++index) {
      if (!finished.count(index)) todo.push_back(index);
    }
    out = std::fopen(results.c_str(), "ab");
    if (out == nullptr)
      throw std::runtime_error("cannot open the results file " + results + " to append to it");
  }
  const sweep::PointDone done = [&](int64_t, const std::string& line) {
    const std::string bytes = line + "\n";
    if (std::fwrite(bytes.data(), 1, bytes.size(), out) != bytes.size() || std::fflush(out) != 0) {
      throw std::runtime_error("cannot write to the results file " + results);
    }
  };
  std::vector<std::string> reports;
  try {
    if (job) {
      reports = sweep::run_points_mpi(*job, todo, run_point, done,
                                      [&ran] { return std::to_string(ran); });
    } else {
      sweep::run_points(todo, run_point, done);
    }
  } catch (...) {
    if (out != nullptr) std::fclose(out);
    throw;
  }
  if (out != nullptr) std::fclose(out);
  if (job && job->coordinator()) {
    std::string ran_by_rank = "ran:";
    for (const std::string& report : reports) ran_by_rank += " " + report;
    fmt::print("{}\n", ran_by_rank);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    fmt::print(stderr, "sweep_mpi_points: error: {}\n", e.what());
    return 1;
  }
}
