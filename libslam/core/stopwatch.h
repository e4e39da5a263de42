#pragma once
// Elapsed wall time for the per-stage times of run.json (steady clock, so never negative).
#include <chrono>

namespace sp {

class Stopwatch {
 public:
  Stopwatch() : start_(Clock::now()) {}
  double milliseconds() const { return std::chrono::duration<double, std::milli>(Clock::now() - start_).count(); }
  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  // The time since the start or the last lap, and a new lap begins (consecutive steps).
  double lap_milliseconds() {
    const Clock::time_point now = Clock::now();
    const double lap = std::chrono::duration<double, std::milli>(now - start_).count();
    start_ = now;
    return lap;
  }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_;
};

}  // namespace sp
