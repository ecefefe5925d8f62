// How rank 0 and the worker ranks share out a sweep's points. A worker sends rank 0 a header
// (what it sends, the point's index, the length in bytes of what follows) and then the bytes, in
// pieces MPI's int counts can hold; rank 0 answers each header that asks for work with the next
// point of that worker's share (tools/sweep/point_shares.h) or with "stop". One worker, one point
// in flight: a worker asks again only once it has sent its line, so a slow point holds back no
// other.
#include "tools/sweep/mpi_runner.h"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include <fmt/core.h>

#include "tools/sweep/point_shares.h"

namespace sweep {
namespace {

// MPI's default error handler on MPI_COMM_WORLD ends the job on any failed call, so the calls
// below need no status checks.

// Message tags.
constexpr int kToCoordinatorTag = 1;  // a worker's header
constexpr int kBytesTag = 2;          // the bytes after a header: a line or an error message
constexpr int kToWorkerTag = 3;       // rank 0's answer

// What a worker's header announces.
enum class Sent : int64_t {
  kReady = 1,           // asks for its first point
  kLine = 2,            // the line of the point it ran; asks for the next
  kError = 3,           // run_point threw: the message follows; it asks for nothing more
  kLeft = 4,            // leaves the job without running points
  kLeftAfterError = 5,  // leaves the job after an error of its own, before any point
  kReport = 6,          // stopped: its report follows (the last thing it sends)
};

// Rank 0's answer.
enum class Answer : int64_t { kRun = 1, kStop = 2 };

// The most bytes one MPI message carries here (MPI counts are int).
constexpr int64_t kPieceBytes = int64_t{1} << 30;

// The longest sleep between two looks at a pending message: how late rank 0 may notice a
// worker's header, against the points' seconds.
constexpr std::chrono::microseconds kLongestPause{1000};

struct Header {
  Sent sent;
  int64_t index;
  int64_t bytes;
};

// Waits for `request` sleeping between tests, so a rank that only waits leaves its core to the
// ranks running points (MPI's blocking calls spin on it).
void wait_sleeping(MPI_Request& request, MPI_Status* status) {
  std::chrono::microseconds pause{10};
  for (;;) {
    int finished = 0;
    MPI_Test(&request, &finished, status);
    if (finished) return;
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, kLongestPause);
  }
}

void send_bytes(const std::string& bytes, int to) {
  for (int64_t offset = 0; offset < static_cast<int64_t>(bytes.size()); offset += kPieceBytes) {
    const int64_t piece =
        std::min<int64_t>(kPieceBytes, static_cast<int64_t>(bytes.size()) - offset);
    MPI_Send(bytes.data() + offset, static_cast<int>(piece), MPI_CHAR, to, kBytesTag,
             MPI_COMM_WORLD);
  }
}

std::string receive_bytes(int from, int64_t size) {
  std::string bytes(static_cast<size_t>(size), '\0');
  for (int64_t offset = 0; offset < size; offset += kPieceBytes) {
    const int64_t piece = std::min(kPieceBytes, size - offset);
    MPI_Recv(bytes.data() + offset, static_cast<int>(piece), MPI_CHAR, from, kBytesTag,
             MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  }
  return bytes;
}

void send_header(Sent sent, int64_t index, const std::string& bytes) {
  const int64_t fields[3] = {static_cast<int64_t>(sent), index, static_cast<int64_t>(bytes.size())};
  MPI_Send(fields, 3, MPI_INT64_T, 0, kToCoordinatorTag, MPI_COMM_WORLD);
  send_bytes(bytes, 0);
}

// The next header from any worker, and the rank that sent it.
Header receive_header(int& from) {
  int64_t fields[3] = {0, 0, 0};
  MPI_Request request;
  MPI_Irecv(fields, 3, MPI_INT64_T, MPI_ANY_SOURCE, kToCoordinatorTag, MPI_COMM_WORLD, &request);
  MPI_Status status;
  wait_sleeping(request, &status);
  from = status.MPI_SOURCE;
  return Header{static_cast<Sent>(fields[0]), fields[1], fields[2]};
}

void answer(int to, Answer what, int64_t index) {
  const int64_t fields[2] = {static_cast<int64_t>(what), index};
  MPI_Send(fields, 2, MPI_INT64_T, to, kToWorkerTag, MPI_COMM_WORLD);
}

// What rank 0 has once every worker has stopped or left.
struct Outcome {
  std::exception_ptr failure;        // the first: a worker's error, `done`'s, or a worker that
                                     // left after an error of its own
  std::vector<std::string> reports;  // of the workers stopped, by rank
};

// A stopped worker's report, which it sends right after its "stop".
std::string receive_report(int from) {
  int64_t fields[3] = {0, 0, 0};
  MPI_Recv(fields, 3, MPI_INT64_T, from, kToCoordinatorTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return receive_bytes(from, fields[2]);
}

// Rank 0's side: hands out `todo` (PointShares) until every worker has stopped or left, calling
// `done` (when given) for each line; after a failure, no more points are handed out.
Outcome coordinate(int workers, const std::vector<int64_t>& todo, const PointDone* done) {
  std::exception_ptr failure;
  std::vector<std::pair<int, std::string>> reports;
  bool recording = done != nullptr;
  PointShares shares(todo, workers);
  for (int running = workers; running > 0;) {
    int from = 0;
    const Header header = receive_header(from);
    switch (header.sent) {
      case Sent::kReady:
        break;
      case Sent::kReport:  // sent only right after a "stop", and received there
        continue;
      case Sent::kLine: {
        const std::string line = receive_bytes(from, header.bytes);
        if (recording) {
          try {
            (*done)(header.index, line);
          } catch (...) {
            recording = false;
            if (!failure) failure = std::current_exception();
          }
        }
        break;
      }
      case Sent::kError: {
        const std::string message = receive_bytes(from, header.bytes);
        if (!failure) failure = std::make_exception_ptr(std::runtime_error(message));
        --running;
        continue;
      }
      case Sent::kLeft:
        --running;
        continue;
      case Sent::kLeftAfterError:
        if (!failure) {
          failure = std::make_exception_ptr(std::runtime_error(fmt::format(
              "rank {} of the MPI job stopped with an error before running any point (its "
              "message is on its standard error)",
              from)));
        }
        --running;
        continue;
    }
    const std::optional<int64_t> point = failure ? std::nullopt : shares.next(from - 1);
    if (point) {
      answer(from, Answer::kRun, *point);
    } else {
      answer(from, Answer::kStop, 0);
      reports.emplace_back(from, receive_report(from));
      --running;
    }
  }
  if (!failure && shares.left() > 0) {
    failure = std::make_exception_ptr(std::runtime_error(fmt::format(
        "{} of the sweep's points were not run: every worker rank left the MPI job without "
        "asking for a point",
        shares.left())));
  }
  std::sort(reports.begin(), reports.end());
  Outcome outcome{failure, {}};
  for (auto& [rank, report] : reports) outcome.reports.push_back(std::move(report));
  return outcome;
}

// A worker's report, or nothing: rank 0 waits for one, so it must not throw past here.
std::string report_of(const WorkerReport& report) {
  if (!report) return {};
  try {
    return report();
  } catch (...) {
    return {};
  }
}

// A worker's side: runs the points rank 0 hands it until told to stop (then sends its report) or
// run_point throws.
void work(const RunPoint& run_point, const WorkerReport& report) {
  send_header(Sent::kReady, 0, {});
  for (;;) {
    int64_t fields[2] = {0, 0};
    MPI_Recv(fields, 2, MPI_INT64_T, 0, kToWorkerTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (static_cast<Answer>(fields[0]) == Answer::kStop) {
      send_header(Sent::kReport, 0, report_of(report));
      return;
    }
    const int64_t index = fields[1];
    std::string line;
    try {
      line = run_point(index);
    } catch (const std::exception& e) {
      send_header(Sent::kError, index, e.what());
      return;
    } catch (...) {
      send_header(Sent::kError, index,
                  fmt::format("point {}: the sweep stopped on an exception that is not a "
                              "std::exception",
                              index));
      return;
    }
    send_header(Sent::kLine, index, line);
  }
}

// A whole number in the environment variable `name`, or none.
std::optional<int64_t> environment_count(const char* name) {
  const char* value = std::getenv(name);
  if (value == nullptr) return std::nullopt;
  char* end = nullptr;
  const long long n = std::strtoll(value, &end, 10);
  if (end == value || *end != '\0') return std::nullopt;
  return n;
}

// How many processes the launcher that started this one says it started (1 when none says).
// OpenMPI's mpirun knows its ranks (its daemons, started by srun inside an allocation, carry
// srun's count of daemons); otherwise srun's count of tasks, or a PMI launcher's (MPICH's).
int64_t launched_processes() {
  if (const std::optional<int64_t> ranks = environment_count("OMPI_COMM_WORLD_SIZE")) return *ranks;
  int64_t most = 1;
  for (const char* name : {"SLURM_STEP_NUM_TASKS", "PMI_SIZE"}) {
    most = std::max(most, environment_count(name).value_or(1));
  }
  return most;
}

// Whether a launcher (mpirun, srun, a PMI or PMIx process manager) started this process: it
// sets one of these. A process started by hand is a job of one rank that needs no MPI at all.
bool started_by_a_launcher() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "SLURM_STEP_NUM_TASKS"})
    if (std::getenv(name) != nullptr) return true;
  return false;
}

}  // namespace

MpiJob::MpiJob() {
  exceptions_at_start_ = std::uncaught_exceptions();
  // Without a launcher MPI is not started: the job is this one process, and a sweep neither pays
  // MPI's start-up nor keeps its allocations.
  if (!started_by_a_launcher()) return;
  mpi_ = true;
  int started = 0;
  int finished = 0;
  MPI_Initialized(&started);
  MPI_Finalized(&finished);
  if (started || finished) {
    throw std::logic_error(
        "sweep::MpiJob: MPI was already started in this process; make one MpiJob per process");
  }
  // Only the thread that made the job calls MPI; run_point may use threads of its own.
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  // Processes started together that MPI cannot join would each run every point and write the
  // same files.
  if (const int64_t launched = launched_processes(); size_ == 1 && launched > 1) {
    MPI_Finalize();
    throw std::runtime_error(fmt::format(
        "the launcher started {} processes, but MPI sees each as a job of one rank, so each would "
        "run every point: start them with the mpirun of the MPI neurotile was built with, or "
        "with srun --mpi=pmix (srun --mpi=list shows what Slurm offers)",
        launched));
  }
}

MpiJob::~MpiJob() {
  if (!mpi_) return;
  const bool failing = std::uncaught_exceptions() > exceptions_at_start_;
  if (parallel() && !points_shared_) {
    if (coordinator()) {
      const std::exception_ptr failure = coordinate(size_ - 1, {}, nullptr).failure;
      // A failure of rank 0's own is on its way to the command's error message; a worker's is
      // reported here, since no one else will.
      if (failure && !failing) {
        try {
          std::rethrow_exception(failure);
        } catch (const std::exception& e) {
          fmt::print(stderr, "neurotile: error: {}\n", e.what());
        }
      }
    } else {
      send_header(failing ? Sent::kLeftAfterError : Sent::kLeft, 0, {});
    }
  }
  // MPI_Finalize waits for every rank, spinning; a rank done early waits here asleep instead.
  MPI_Request request;
  MPI_Ibarrier(MPI_COMM_WORLD, &request);
  wait_sleeping(request, MPI_STATUS_IGNORE);
  MPI_Finalize();
}

std::vector<std::string> run_points_mpi(MpiJob& job, const std::vector<int64_t>& todo,
                                        const RunPoint& run_point, const PointDone& done,
                                        const WorkerReport& report) {
  if (job.points_shared_) {
    throw std::logic_error(
        "sweep::run_points_mpi: this MPI job has already shared out its points; call it once "
        "per job");
  }
  job.points_shared_ = true;
  if (!job.parallel()) {
    run_points(todo, run_point, done);
    return {report_of(report)};
  }
  if (!job.coordinator()) {
    work(run_point, report);
    return {};
  }
  Outcome outcome = coordinate(job.size_ - 1, todo, &done);
  if (outcome.failure) std::rethrow_exception(outcome.failure);
  return std::move(outcome.reports);
}

void run_points_mpi(MpiJob& job, const std::vector<int64_t>& todo, const RunPoint& run_point,
                    const PointDone& done) {
  run_points_mpi(job, todo, run_point, done, WorkerReport{});
}

}  // namespace sweep
