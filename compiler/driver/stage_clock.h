// What one compile stage cost: wall seconds, the process's CPU seconds (every thread, user and
// system), the seconds its verification took, and the process's peak resident memory when it
// ended. The driver measures each stage with one StageClock.
#pragma once

#include <chrono>
#include <string>

namespace driver {

struct StageTime {
  std::string stage;            // a stage name, or "calibration", "traffic", "quantization_report"
  double seconds = 0;           // wall, the verification included
  double cpu_seconds = 0;       // user + system of every thread of the process
  double verify_seconds = 0;    // wall seconds of the stage's output check
  double peak_memory_mib = 0;   // the process's peak resident set so far (getrusage ru_maxrss)
};

// The process's CPU seconds so far (user + system, every thread).
double process_cpu_seconds();
// The process's peak resident set so far, in MiB.
double process_peak_memory_mib();

// Started at construction; stop() gives the stage's StageTime.
class StageClock {
 public:
  explicit StageClock(std::string stage);
  StageTime stop(double verify_seconds = 0) const;

 private:
  std::string stage_;
  std::chrono::steady_clock::time_point wall_;
  double cpu_ = 0;
};

}  // namespace driver
