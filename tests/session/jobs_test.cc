// The job system: every submission's handle says how it ended (ok, failed with the message,
// cancelled), `done` runs only after success and on the polling thread, progress is visible, and
// overlapping jobs never read each other's outcome.
#include "facecap/session/jobs.h"

#include "facecap/core/error.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

namespace facecap::session {
namespace {

TEST(Jobs, ASucceedingJobRunsDoneOnThePollingThreadAndReadsOk) {
  Log log;
  JobQueue jobs(&log);
  int value = 0;
  std::thread::id done_thread;
  const JobHandle h = jobs.Submit(
      "add", [&](JobContext& c) { c.progress = 0.5f; },
      [&] {
        value = 42;
        done_thread = std::this_thread::get_id();
      });
  EXPECT_TRUE(h.valid());
  EXPECT_EQ(h.name(), "add");
  jobs.Wait(h);
  EXPECT_TRUE(h.ok());
  EXPECT_FALSE(h.running());
  EXPECT_TRUE(h.finished());
  EXPECT_EQ(value, 42);
  EXPECT_EQ(done_thread, std::this_thread::get_id());
  EXPECT_FLOAT_EQ(h.progress(), 1.f);
  EXPECT_TRUE(h.message().empty());
  EXPECT_TRUE(jobs.Idle());
  EXPECT_TRUE(log.Snapshot().empty());
}

TEST(Jobs, AFailingJobKeepsItsMessageLogsItAndSkipsDone) {
  Log log;
  JobQueue jobs(&log);
  bool done = false;
  const JobHandle h = jobs.Submit(
      "load", [](JobContext&) { throw std::runtime_error("x.obj: no such file"); }, [&] { done = true; });
  jobs.Wait(h);
  EXPECT_TRUE(h.failed());
  EXPECT_FALSE(h.ok());
  EXPECT_EQ(h.message(), "x.obj: no such file");
  EXPECT_FALSE(done);
  const auto entries = log.Snapshot();
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].level, LogLevel::kError);
  EXPECT_EQ(entries[0].text, "load: x.obj: no such file");
  EXPECT_EQ(log.TakePendingError(), "load: x.obj: no such file");
}

TEST(Jobs, AThrowingDoneFailsTheJob) {
  Log log;
  JobQueue jobs(&log);
  const JobHandle h = jobs.Submit(
      "apply", [](JobContext&) {}, [] { throw std::runtime_error("stale"); });
  jobs.Wait(h);
  EXPECT_TRUE(h.failed());
  EXPECT_EQ(h.message(), "stale");
}

TEST(Jobs, OverlappingJobsEachReportTheirOwnOutcome) {
  // The old queue's callers guessed a failure from "the whole queue is idle": wrong while another
  // job still runs. Here a slow success and a quick failure overlap.
  Log log;
  JobQueue jobs(&log);
  std::atomic<bool> release{false};
  const JobHandle slow = jobs.Submit("slow", [&](JobContext&) {
    while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  const JobHandle quick = jobs.Submit("quick", [](JobContext&) { throw std::runtime_error("bad input"); });
  jobs.Wait(quick);
  EXPECT_TRUE(quick.failed());
  EXPECT_TRUE(slow.running());
  EXPECT_FALSE(jobs.Idle());
  ASSERT_EQ(jobs.Running().size(), 1u);
  EXPECT_EQ(jobs.Running()[0].name(), "slow");
  release = true;
  jobs.Wait(slow);
  EXPECT_TRUE(slow.ok());
  EXPECT_TRUE(quick.failed());
}

TEST(Jobs, CancelStopsTheWorkAndDoneDoesNotRun) {
  Log log;
  JobQueue jobs(&log);
  bool done = false;
  std::atomic<int> steps{0};
  const JobHandle h = jobs.Submit(
      "long",
      [&](JobContext& c) {
        while (!c.cancelled) {
          ++steps;
          c.SetStage("step " + std::to_string(steps.load()));
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
      },
      [&] { done = true; });
  while (steps < 3) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(h.stage().rfind("step ", 0), 0u);
  h.Cancel();
  jobs.Wait(h);
  EXPECT_TRUE(h.cancelled());
  EXPECT_FALSE(done);
  EXPECT_TRUE(log.Snapshot().empty());
}

TEST(Jobs, DoneMaySubmitMoreAndWaitAllWaitsForThem) {
  Log log;
  JobQueue jobs(&log);
  int chain = 0;
  JobHandle second;
  jobs.Submit(
      "first", [](JobContext&) {},
      [&] {
        ++chain;
        second = jobs.Submit(
            "second", [](JobContext&) {}, [&] { ++chain; });
      });
  jobs.WaitAll();
  EXPECT_EQ(chain, 2);
  EXPECT_TRUE(second.ok());
  EXPECT_TRUE(jobs.Idle());
}

TEST(Jobs, ADefaultHandleIsNoJobAndFinishedHandlesNeedNoWork) {
  Log log;
  JobQueue jobs(&log);
  const JobHandle none;
  EXPECT_FALSE(none.valid());
  EXPECT_FALSE(none.running());
  EXPECT_FALSE(none.ok());
  EXPECT_FALSE(none.finished());
  jobs.Wait(none);  // returns at once
  none.Cancel();    // no effect
  const JobHandle ok = jobs.Finished("nothing to do");
  EXPECT_TRUE(ok.ok());
  const JobHandle refused = jobs.Finished("Fit RBF", "needs at least 4 pairs");
  EXPECT_TRUE(refused.failed());
  EXPECT_EQ(refused.message(), "needs at least 4 pairs");
  ASSERT_EQ(log.Snapshot().size(), 1u);
  EXPECT_EQ(log.Snapshot()[0].text, "Fit RBF: needs at least 4 pairs");
}

TEST(Jobs, DestroyingTheQueueCancelsRunningJobs) {
  Log log;
  JobHandle h;
  bool done = false;
  {
    JobQueue jobs(&log);
    h = jobs.Submit(
        "forever",
        [](JobContext& c) {
          while (!c.cancelled) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        },
        [&] { done = true; });
  }
  EXPECT_FALSE(done);
  EXPECT_TRUE(h.cancelled());
}

}  // namespace
}  // namespace facecap::session

namespace facecap::session {
namespace {

// A failed job rethrows what its work threw (type and text), a refused one a facecap::Error with
// its message, a cancelled one says so; an ok or default handle throws nothing. The command-line
// tools rely on it to report as if the work had run inline.
TEST(Jobs, RethrowIfFailedGivesTheWorksOwnException) {
  Log log;
  log.SetEcho(false);
  JobQueue jobs(&log);
  const JobHandle bad_range = jobs.Submit("range", [](JobContext&) { throw std::out_of_range("index 7 of 3"); });
  jobs.Wait(bad_range);
  EXPECT_THROW(bad_range.RethrowIfFailed(), std::out_of_range);
  try {
    bad_range.RethrowIfFailed();
  } catch (const std::out_of_range& e) {
    EXPECT_STREQ(e.what(), "index 7 of 3");
  }
  const JobHandle refused = jobs.Finished("Fit RBF", "needs at least 4 pairs");
  try {
    refused.RethrowIfFailed();
    ADD_FAILURE() << "no exception";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "needs at least 4 pairs");
  }
  const JobHandle cancelled = jobs.Submit("slow", [](JobContext& c) {
    while (!c.cancelled) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  cancelled.Cancel();
  jobs.Wait(cancelled);
  EXPECT_THROW(cancelled.RethrowIfFailed(), Error);
  const JobHandle fine = jobs.Submit("fine", [](JobContext&) {});
  jobs.Wait(fine);
  EXPECT_NO_THROW(fine.RethrowIfFailed());
  EXPECT_NO_THROW(JobHandle().RethrowIfFailed());
  // With the echo off the log still keeps every entry (the failures above).
  EXPECT_EQ(log.Snapshot().size(), 2u);
}

}  // namespace
}  // namespace facecap::session
