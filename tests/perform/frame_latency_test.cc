#include "facecap/perform/frame_latency.h"

#include <gtest/gtest.h>

#include <cmath>

#include "facecap/core/error.h"

namespace facecap::perform {
namespace {

TEST(CaptureClock, ALiveCameraStampsOnTheHostClock) {
  CaptureClock clock;
  EXPECT_TRUE(std::isnan(clock.ToHost(1.0)));  // nothing observed yet
  const double t0 = 5000.0;                    // steady-clock seconds, as UVC frames carry
  for (int k = 0; k < 30; ++k) clock.Observe(t0 + k / 30.0, t0 + k / 30.0 + 0.012 + 0.004 * (k % 3));
  EXPECT_TRUE(clock.SourceIsHostClock());
  // The timestamp is used as is: the 12-20 ms of delivery stay in the latency.
  EXPECT_DOUBLE_EQ(clock.ToHost(t0 + 1.0), t0 + 1.0);
  EXPECT_TRUE(std::isnan(clock.ToHost(std::nan(""))));
}

TEST(CaptureClock, ATakeIsMappedByItsSoonestDelivery) {
  CaptureClock clock;
  const double host0 = 7000.0;  // the take's clock starts at 0 s, the host's at 7000 s
  // Frames at 30 Hz delivered 5 ms after their time, but two of them 30 ms late.
  for (int k = 0; k < 30; ++k) clock.Observe(k / 30.0, host0 + k / 30.0 + (k == 4 || k == 9 ? 0.030 : 0.005));
  EXPECT_FALSE(clock.SourceIsHostClock());
  EXPECT_NEAR(clock.ToHost(0.5), host0 + 0.5 + 0.005, 1e-9);
  // A seek back 10 s (or a loop): the offset starts afresh rather than put frames 10 s in the past.
  clock.Observe(0.0, host0 + 10.0 + 0.006);
  EXPECT_NEAR(clock.ToHost(0.0), host0 + 10.006, 1e-9);
  // Non-finite input is ignored.
  clock.Observe(std::nan(""), host0);
  EXPECT_NEAR(clock.ToHost(0.0), host0 + 10.006, 1e-9);
  clock.Reset();
  EXPECT_FALSE(clock.HasObserved());
}

TEST(CaptureClock, NowIsTheSteadyClock) {
  const double a = SteadyClockNowS(), b = SteadyClockNowS();
  EXPECT_GE(b, a);
  EXPECT_GT(a, 0.0);
}

TEST(LatencyWindow, MedianAndWorstOfTheLastFrames) {
  LatencyWindow w(5);
  EXPECT_TRUE(w.empty());
  EXPECT_TRUE(std::isnan(w.MedianMs()));
  EXPECT_TRUE(std::isnan(w.WorstMs()));
  for (double l : {30.0, 10.0, 20.0}) w.Add(l);
  EXPECT_DOUBLE_EQ(w.MedianMs(), 20.0);
  EXPECT_DOUBLE_EQ(w.WorstMs(), 30.0);
  w.Add(40.0);
  EXPECT_DOUBLE_EQ(w.MedianMs(), 25.0);  // even count: the mean of the middle two
  w.Add(std::nan(""));                   // ignored
  EXPECT_EQ(w.size(), 4u);
  // Past the capacity the oldest drop out: 30 and 10 leave, a spike of 90 enters.
  w.Add(15.0);
  w.Add(90.0);
  w.Add(16.0);
  EXPECT_EQ(w.size(), 5u);
  EXPECT_DOUBLE_EQ(w.MedianMs(), 20.0);  // of 20 40 15 90 16
  EXPECT_DOUBLE_EQ(w.WorstMs(), 90.0);
  EXPECT_DOUBLE_EQ(w.LatestMs(), 16.0);
  w.Clear();
  EXPECT_TRUE(w.empty());
}

TEST(LatencyWindow, RejectsAZeroCapacity) { EXPECT_THROW(LatencyWindow(0), Error); }

}  // namespace
}  // namespace facecap::perform
