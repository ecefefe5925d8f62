// A sweep's points shared out over the ranks of an MPI job (built only when CMake's NEUROTILE_MPI
// is on, which defines NEUROTILE_HAVE_MPI). Rank 0 is the coordinator: it hands a point to each
// worker rank that asks, the next of that worker's share of the list, taking from the largest
// share left once a worker's own is used up (tools/sweep/point_shares.h: consecutive points stay on
// one rank, and a slow point stalls no other); it receives each finished line and calls `done`
// with it, and is the only rank that writes files; it runs no point itself. The other ranks run
// the points. The lines are the ones a serial run_points computes, so the results, sorted, are
// the same bytes for any number of ranks.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "tools/sweep/point_runner.h"

namespace sweep {

// What a rank that ran points says of its work once they are done, for rank 0 to add up (the
// counts of its cached stages, say: rank 0 runs no point, so its own are zero).
using WorkerReport = std::function<std::string()>;

// The process's place in an MPI job: MPI_Init on construction, MPI_Finalize on destruction.
// Construct it first in the command, before any other work (one per process: MPI cannot be
// started twice). A process started without a launcher (mpirun, srun, PMI/PMIx) is a job of one
// rank and does not start MPI at all. Throws, MPI ended, when
// a launcher says it started more processes than MPI sees (srun without the PMI that this MPI
// needs, or another MPI's mpirun): each of them would run every point.
//
// Every rank takes part in sharing out the points once: in run_points_mpi or, when it leaves
// without calling it (rank 0 found nothing to do, or any rank threw before its points), in the
// destructor, which then stops the job's workers (rank 0) or tells rank 0 this worker is gone.
// So no rank waits for another that has left, and each rank's own error message reaches its
// standard error before the process ends.
class MpiJob {
 public:
  MpiJob();
  ~MpiJob();
  MpiJob(const MpiJob&) = delete;
  MpiJob& operator=(const MpiJob&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  // Started by mpirun (or srun) with more than one rank: the points are shared out.
  bool parallel() const { return size_ > 1; }
  // Rank 0: reads the results file, calls `done`, writes every file of the sweep.
  bool coordinator() const { return rank_ == 0; }

 private:
  friend std::vector<std::string> run_points_mpi(MpiJob& job, const std::vector<int64_t>& todo,
                                                 const RunPoint& run_point,
                                                 const PointDone& done,
                                                 const WorkerReport& report);

  int rank_ = 0;
  int size_ = 1;
  int exceptions_at_start_ = 0;  // std::uncaught_exceptions() when the job began
  bool points_shared_ = false;   // this rank has taken part in sharing out the points
  bool mpi_ = false;             // MPI was started (a launcher started this process)
};

// Runs the points of `todo` over the job and returns on every rank once they are done. `todo` is
// read on rank 0 only (the others may pass an empty list, so that only rank 0 needs to read the
// results file); `done` is called on rank 0 only, once per point, in the order the points finish;
// `run_point` is called on the worker ranks only. With one rank it is run_points.
// When run_point throws on a worker (a whole-sweep failure) or `done` throws, rank 0 hands out no
// more points, records the lines still arriving from the other workers (unless `done` threw),
// stops every worker and throws that first error; the workers return normally. A rank killed by a signal ends the job
// through mpirun; the lines `done` has already recorded stay as they are. Call it once per job.
void run_points_mpi(MpiJob& job, const std::vector<int64_t>& todo, const RunPoint& run_point,
                    const PointDone& done);

// run_points_mpi, and each worker stopped at the end calls `report` and sends the string to rank
// 0 (an exception in it sends an empty one). Returns on rank 0 the reports of the ranks that ran
// points, by rank: those of the workers that called run_points_mpi under MPI, this process's own
// with one rank; on the workers, an empty list. A sweep that fails throws on rank 0 as above, and its reports are dropped.
std::vector<std::string> run_points_mpi(MpiJob& job, const std::vector<int64_t>& todo,
                                        const RunPoint& run_point, const PointDone& done,
                                        const WorkerReport& report);

}  // namespace sweep
