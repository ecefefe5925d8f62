#include "compiler/driver/stage_clock.h"

#include <sys/resource.h>

#include <utility>

namespace driver {
namespace {

double seconds_of(const timeval& t) {
  return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6;
}

rusage usage_now() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage;
}

}  // namespace

double process_cpu_seconds() {
  const rusage u = usage_now();
  return seconds_of(u.ru_utime) + seconds_of(u.ru_stime);
}

double process_peak_memory_mib() {
  return static_cast<double>(usage_now().ru_maxrss) / 1024.0;  // Linux reports KiB
}

StageClock::StageClock(std::string stage)
    : stage_(std::move(stage)), wall_(std::chrono::steady_clock::now()),
      cpu_(process_cpu_seconds()) {}

StageTime StageClock::stop(double verify_seconds) const {
  StageTime t;
  t.stage = stage_;
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_).count();
  t.cpu_seconds = process_cpu_seconds() - cpu_;
  t.verify_seconds = verify_seconds;
  t.peak_memory_mib = process_peak_memory_mib();
  return t;
}

}  // namespace driver
