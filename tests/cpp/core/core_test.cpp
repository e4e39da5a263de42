#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <shared_mutex>
#include <thread>

#include "core/bounded_queue.h"
#include "core/error.h"
#include "core/issues.h"
#include "core/options.h"
#include "core/se3.h"
#include "core/strings.h"
#include "core/timestamp.h"
#include "core/timing.h"

namespace sp {
namespace {

TEST(Timestamp, ParsesDecimalSecondsExactly) {
  EXPECT_EQ(parse_seconds("1305031229.528748")->ns, 1305031229528748000LL);
  EXPECT_EQ(parse_seconds("12")->ns, 12000000000LL);
  EXPECT_EQ(parse_seconds("0.000000001")->ns, 1);
  EXPECT_FALSE(parse_seconds("abc"));
  EXPECT_FALSE(parse_seconds("-1.0"));
  EXPECT_FALSE(parse_seconds("1.0000000001"));  // more than nanosecond precision
  EXPECT_FALSE(parse_seconds(""));
}

TEST(Timestamp, FormatRoundTripsToTheNanosecond) {
  const Timestamp t = *parse_nanoseconds("1403715273262142976");
  EXPECT_EQ(format_seconds(t), "1403715273.262142976");
  EXPECT_EQ(parse_seconds(format_seconds(t))->ns, t.ns);
  EXPECT_FALSE(parse_nanoseconds("12a"));
}

TEST(Strings, EditDistanceAndClosestMatch) {
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(edit_distance("chiar", "chair"), 1u);  // a swap of neighbours is one edit
  EXPECT_EQ(closest_match("depth_factr", {"depth_far", "depth_factor", "fx"}), "depth_factor");
  EXPECT_EQ(closest_match("zzzzzz", {"fx", "fy"}), "");
}

TEST(Issues, FormatsEveryProblemWithLineAndExpectation) {
  Issues issues;
  issues.add("camera.fx", "abc", "a finite number", 4);
  issues.add_message("camera.fz", "unknown key", 7);
  const std::string text = issues.format("cam.yaml");
  EXPECT_NE(text.find("cam.yaml: 2 problems"), std::string::npos);
  EXPECT_NE(text.find("line 4: camera.fx = 'abc': expected a finite number"), std::string::npos);
  EXPECT_NE(text.find("line 7: camera.fz: unknown key"), std::string::npos);
  EXPECT_THROW(issues.throw_if_any("cam.yaml"), ConfigError);
  EXPECT_NO_THROW(Issues().throw_if_any("x"));
}

TEST(Spec, RangesDescribeWhatIsAccepted) {
  EXPECT_EQ(Spec("").range(1, 16).number_problem(4), "");
  EXPECT_EQ(Spec("").range(1, 16).number_problem(40), "a number in [1, 16]");
  EXPECT_EQ(Spec("").positive().number_problem(0), "a number > 0");
  EXPECT_EQ(Spec("").non_negative().number_problem(0), "");
  EXPECT_EQ(Spec("").min(1.0, true).max(2.0).number_problem(1.0), "a number in (1, 2]");
}

struct Inner {
  int n = 3;
  template <class V>
  void visit(V& v) {
    v("n", n, Spec("count").range(1, 5));
  }
  void check(Issues&, const std::string&) const {}
};

struct Outer {
  double scale = 1.5;
  Inner inner;
  template <class V>
  void visit(V& v) {
    v("scale", scale, Spec("scale").min(1.0, true));
    v.section("inner", inner, "nested");
  }
  void check(Issues& issues, const std::string& prefix) const {
    if (scale > 10 * inner.n) issues.add(key_path(prefix, "scale"), "", "at most 10 * inner.n");
  }
};

TEST(Validate, AppliesSpecsOfNestedSectionsAndCrossFieldChecks) {
  Outer good;
  Issues none;
  validate(good, none, "top");
  EXPECT_TRUE(none.empty());

  Outer bad;
  bad.scale = 100.0;
  bad.inner.n = 9;
  Issues issues;
  validate(bad, issues, "top");
  ASSERT_EQ(issues.size(), 2u);
  EXPECT_EQ(issues.items()[0].key, "top.inner.n");
  EXPECT_EQ(issues.items()[1].key, "top.scale");
}

TEST(Se3, RowMajorRoundTripAndReflectionRejected) {
  const SE3 T = se3_from_translation_quaternion({1, 2, 3}, Eigen::Quaterniond(0.9, 0.1, -0.3, 0.2));
  const SE3 back = se3_from_row_major(se3_to_row_major(T));
  EXPECT_LT((back.matrix() - T.matrix()).norm(), 1e-12);
  std::vector<double> reflection{-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
  EXPECT_THROW(se3_from_row_major(reflection), Error);
  EXPECT_THROW(se3_from_row_major({1, 2, 3}), Error);
}

TEST(BoundedQueue, BlocksWhenFullDrainsAfterCloseAndRefusesLatePushes) {
  BoundedQueue<int> queue(2);
  std::vector<int> received;
  std::thread consumer([&] {
    while (auto item = queue.pop()) received.push_back(*item);
  });
  for (int i = 0; i < 50; ++i) EXPECT_TRUE(queue.push(i));  // blocks while the consumer catches up
  queue.close();
  consumer.join();
  ASSERT_EQ(received.size(), 50u);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(received[static_cast<std::size_t>(i)], i);
  EXPECT_FALSE(queue.push(99));
  EXPECT_FALSE(queue.pop().has_value());
}

// The flag local BA yields on: true exactly while an item waits, also after popping one of two.
TEST(BoundedQueue, HasWaitingIsTrueExactlyWhileAnItemWaits) {
  BoundedQueue<int> queue(4);
  EXPECT_FALSE(queue.has_waiting());
  queue.push(1);
  queue.push(2);
  EXPECT_TRUE(queue.has_waiting());
  queue.pop();
  EXPECT_TRUE(queue.has_waiting());  // the second still waits
  queue.pop();
  EXPECT_FALSE(queue.has_waiting());
}

TEST(Timing, TimedLockCountsTheWaitForAHolderAndItsOwnHold) {
  std::shared_mutex mutex;
  std::mutex signal_mutex;
  std::condition_variable signal;
  bool held = false;
  constexpr auto kHeld = std::chrono::milliseconds(30);
  std::thread holder([&] {
    std::unique_lock lock(mutex);
    {
      std::lock_guard guard(signal_mutex);
      held = true;
    }
    signal.notify_one();
    std::this_thread::sleep_for(kHeld);
  });
  {
    std::unique_lock wait(signal_mutex);
    signal.wait(wait, [&] { return held; });
  }
  LockTimes times;
  { const TimedLock<std::shared_lock<std::shared_mutex>> lock(mutex, times); }
  holder.join();
  // The holder slept with the lock for 30 ms after signalling: the wait cannot be shorter than
  // what was left of that (a lower bound only; no upper bound on a loaded machine).
  EXPECT_GT(times.wait_ms, 5.0);
  EXPECT_GE(times.hold_ms, 0.0);
  LockTimes uncontended;
  { const TimedLock<std::unique_lock<std::shared_mutex>> lock(mutex, uncontended); }
  EXPECT_LT(uncontended.wait_ms, times.wait_ms);
}

// Holds add up; the longest single hold is kept apart (what another thread may wait for at once),
// and summing two records keeps the larger of their longest holds.
TEST(Timing, LockTimesSumHoldsAndKeepTheLongest) {
  LockTimes a;
  a.add_hold(2.0);
  a.add_hold(5.0);
  a.add_hold(1.0);
  EXPECT_DOUBLE_EQ(a.hold_ms, 8.0);
  EXPECT_DOUBLE_EQ(a.longest_hold_ms, 5.0);
  LockTimes b;
  b.add_hold(7.0);
  b.wait_ms = 1.5;
  a += b;
  EXPECT_DOUBLE_EQ(a.hold_ms, 15.0);
  EXPECT_DOUBLE_EQ(a.longest_hold_ms, 7.0);
  EXPECT_DOUBLE_EQ(a.wait_ms, 1.5);
}

TEST(Timing, ThreadCpuTimeGrowsWithWorkAndTheLedgerSumsPerName) {
  const double start = thread_cpu_ms();
  volatile double sink = 0.0;
  for (int i = 0; i < 5'000'000; ++i) sink = sink + 1e-9 * i;
  EXPECT_GT(thread_cpu_ms(), start);
  CpuLedger ledger;
  std::thread([&] { ledger.add_this_thread("worker"); }).join();
  std::thread([&] { ledger.add_this_thread("worker"); }).join();
  ledger.add_this_thread("main");
  const auto entries = ledger.entries();
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].first, "worker");
  EXPECT_EQ(entries[1].first, "main");
  EXPECT_GT(entries[1].second, 0.0);                           // this thread did the loop above
  EXPECT_LE(entries[1].second, thread_cpu_ms() * 1e-3);        // recorded before now
  EXPECT_GE(process_cpu_seconds(), entries[1].second * 0.99);  // the process includes this thread
}

}  // namespace
}  // namespace sp
