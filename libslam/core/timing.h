#pragma once
// What the run record says about where time goes besides wall time per stage: time waiting for
// and holding a map lock, and CPU time of the calling thread (from the OS), so that contention
// between tracking and mapping on two cores is measured, not guessed (docs/formats.md, run.json).
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "core/stopwatch.h"

namespace sp {

// CPU time the calling thread has used so far [ms] (CLOCK_THREAD_CPUTIME_ID).
inline double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

// Waiting for and holding one kind of lock, summed over a frame or a keyframe, and the longest
// single hold (what the other thread may have to wait for at once).
struct LockTimes {
  double wait_ms = 0.0;
  double hold_ms = 0.0;
  double longest_hold_ms = 0.0;
  void add_hold(double ms) {
    hold_ms += ms;
    longest_hold_ms = std::max(longest_hold_ms, ms);
  }
  LockTimes& operator+=(const LockTimes& other) {
    wait_ms += other.wait_ms;
    hold_ms += other.hold_ms;
    longest_hold_ms = std::max(longest_hold_ms, other.longest_hold_ms);
    return *this;
  }
};

// A std::unique_lock or std::shared_lock that adds how long it waited and how long it held the
// mutex to `times`.
template <class Lock>
class TimedLock {
 public:
  template <class Mutex>
  TimedLock(Mutex& mutex, LockTimes& times) : times_(times), lock_(acquire(mutex, times)) {}
  ~TimedLock() { times_.add_hold(held_.milliseconds()); }
  TimedLock(const TimedLock&) = delete;
  TimedLock& operator=(const TimedLock&) = delete;

 private:
  template <class Mutex>
  static Lock acquire(Mutex& mutex, LockTimes& times) {
    const Stopwatch wait;
    Lock lock(mutex);
    times.wait_ms += wait.milliseconds();
    return lock;
  }

  LockTimes& times_;
  Lock lock_;
  Stopwatch held_;  // declared after lock_: it starts once the lock is held
};

// CPU time of the whole process so far [s] (user + system, all threads).
inline double process_cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto seconds = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// CPU seconds per named thread, each added by the thread itself when it ends (thread-safe).
class CpuLedger {
 public:
  void add_this_thread(const std::string& name) {
    const double seconds = thread_cpu_ms() * 1e-3;
    std::lock_guard lock(mutex_);
    for (auto& [entry, value] : entries_) {
      if (entry == name) {
        value += seconds;
        return;
      }
    }
    entries_.emplace_back(name, seconds);
  }
  std::vector<std::pair<std::string, double>> entries() const {
    std::lock_guard lock(mutex_);
    return entries_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<std::pair<std::string, double>> entries_;
};

}  // namespace sp
