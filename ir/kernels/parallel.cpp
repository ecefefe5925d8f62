// The process-wide worker pool behind parallel_tasks (ir/kernels/parallel.h): threads start once
// and wait on a condition variable between jobs, so a kernel pays a wake-up, not a thread start,
// per parallel product.
#include "ir/kernels/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

#include "ir/error.h"

namespace ir::kernels {
namespace {

// Set on pool threads, and on a caller while its job runs: a parallel_tasks call from inside a
// task runs inline instead of waiting for the pool it occupies.
thread_local bool inside_pool_task = false;

class Pool {
 public:
  explicit Pool(int threads) {
    for (int t = 0; t < threads; ++t) threads_.emplace_back([this] { serve(); });
  }
  ~Pool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : threads_) t.join();
  }
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;

  int threads() const { return static_cast<int>(threads_.size()); }

  // Runs the job on the caller and up to used - 1 pool threads; false (nothing run) when another
  // thread's job holds the pool.
  bool try_run(int64_t count, int used, TaskFunction run, const void* context) {
    std::unique_lock<std::mutex> busy(busy_, std::try_to_lock);
    if (!busy.owns_lock()) return false;
    Job job(count, used, run, context);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_ = &job;
      ++generation_;
    }
    wake_.notify_all();
    inside_pool_task = true;
    work(job, 0);
    inside_pool_task = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      done_.wait(lock, [&] { return job.inside == 0; });
      job_ = nullptr;  // a thread waking late finds no job
    }
    if (job.error) std::rethrow_exception(job.error);
    return true;
  }

 private:
  struct Job {
    Job(int64_t n, int workers, TaskFunction task, const void* data)
        : count(n), used(workers), run(task), context(data) {}
    int64_t count;
    int used;
    TaskFunction run;
    const void* context;
    std::atomic<int64_t> next{0};
    int slots = 1;   // worker names handed out; the caller is worker 0 (guarded by mutex_)
    int inside = 0;  // pool threads inside the job (guarded by mutex_)
    int64_t error_index = std::numeric_limits<int64_t>::max();  // guarded by mutex_
    std::exception_ptr error;                                   // guarded by mutex_
  };

  void work(Job& job, int worker) {
    for (int64_t i = job.next.fetch_add(1); i < job.count; i = job.next.fetch_add(1)) {
      try {
        job.run(job.context, i, worker);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (i < job.error_index) {
          job.error_index = i;
          job.error = std::current_exception();
        }
      }
    }
  }

  void serve() {
    inside_pool_task = true;
    uint64_t seen = 0;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      Job* job = job_;
      if (!job || job->slots >= job->used) continue;
      const int worker = job->slots++;
      ++job->inside;
      lock.unlock();
      work(*job, worker);
      lock.lock();
      if (--job->inside == 0) done_.notify_all();
    }
  }

  std::mutex busy_;   // held by the thread whose job runs
  std::mutex mutex_;  // guards the fields below and the Job's guarded fields
  std::condition_variable wake_, done_;
  uint64_t generation_ = 0;
  bool stop_ = false;
  Job* job_ = nullptr;
  std::vector<std::thread> threads_;
};

int default_workers() {
  const unsigned hw = std::thread::hardware_concurrency();
  return static_cast<int>(std::clamp(hw, 1u, 8u));
}

Pool& pool() {
  static Pool instance(parallel_workers() - 1);
  return instance;
}

}  // namespace

std::optional<int> threads_from_environment(const char* value) {
  if (value == nullptr || *value == '\0') return std::nullopt;
  const std::string text(value);
  const bool digits = text.size() <= 4 && std::all_of(text.begin(), text.end(), [](char c) {
    return c >= '0' && c <= '9';
  });
  const int n = digits ? std::stoi(text) : 0;
  if (n < 1 || n > kMaxThreads)
    throw Error("NEUROTILE_THREADS is '" + text + "'; it must be a whole number of worker " +
                "threads from 1 to " + std::to_string(kMaxThreads) +
                " (unset it to use the hardware's thread count, at most 8)");
  return n;
}

int parallel_workers() {
  static const int workers =
      threads_from_environment(std::getenv("NEUROTILE_THREADS")).value_or(default_workers());
  return workers;
}

void run_on_pool(int64_t count, int workers, TaskFunction run, const void* context) {
  if (!inside_pool_task && count > 1 && workers > 1) {
    Pool& p = pool();
    const int used = static_cast<int>(std::min<int64_t>({workers, count, p.threads() + 1}));
    if (used > 1 && p.try_run(count, used, run, context)) return;
  }
  for (int64_t i = 0; i < count; ++i) run(context, i, 0);
}

}  // namespace ir::kernels
