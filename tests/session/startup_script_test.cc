// The studio's start-up options as a script of session operations, played with no display: each
// step waits for the one before, a failure ends the script with the reason in the log, and the
// end state is what the screenshots show.
#include "facecap/session/startup_script.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "test_util.h"

namespace facecap::session {
namespace {

namespace fs = std::filesystem;

// Plays `script` to its end (at most `limit_s` seconds).
void Play(Session& s, StartupScript& script, double limit_s = 120) {
  const auto start = std::chrono::steady_clock::now();
  while (!script.Done() && std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < limit_s) {
    s.Poll();
    script.Poll(s);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

TEST(StartupScript, MarkersSynthMapsTheTakeAndPerformFrameShowsIt) {
  StartupOptions o;
  o.markers = "synth";
  o.perform_frame = 18;
  StartupScript script = MakeStartupScript(o);
  // Load mesh, carry the rig (skipped: it has one), load take, suggest, accept, fit, process, show.
  EXPECT_EQ(script.size(), 8u);
  Session s;
  Play(s, script);
  ASSERT_TRUE(script.Done());
  EXPECT_FALSE(script.Failed());
  EXPECT_TRUE(script.Settled());
  EXPECT_EQ(script.Report().size(), 8u);
  EXPECT_TRUE(s.mapping().Ready());
  EXPECT_EQ(s.mapping().CountIn(PairState::kAccepted), 12);
  ASSERT_NE(s.recording().recording, nullptr);
  EXPECT_EQ(s.recording().recording->frame_count(), 128);
  EXPECT_EQ(s.recording().shown_frame, 18);
  EXPECT_EQ(s.pose().dofs, s.recording().recording->frames[18].dofs);
}

TEST(StartupScript, AMissingMarkerFileEndsTheScriptAndSaysWhy) {
  StartupOptions o;
  o.markers = testing::ScratchDir("script_missing") + "/no_such_markers.csv";
  o.perform_frame = 0;
  StartupScript script = MakeStartupScript(o);
  Session s;
  Play(s, script);
  EXPECT_TRUE(script.Done());
  EXPECT_TRUE(script.Failed());
  ASSERT_FALSE(script.Report().empty());
  EXPECT_EQ(script.Report().back(), "Load take: failed");
  bool named = false;
  for (const LogEntry& e : s.log().Snapshot()) named |= e.text.find("no_such_markers.csv") != std::string::npos;
  EXPECT_TRUE(named);
  EXPECT_EQ(s.recording().recording, nullptr);  // nothing after the failure ran
  EXPECT_NE(s.face().model, nullptr);           // what ran before it stays
}

TEST(StartupScript, StreamOpensBeforeTheRunAndAnUnknownHostEndsTheScript) {
  StartupOptions o;
  o.markers = "synth";
  o.stream = StreamRequest{};
  o.stream->port = 39642;  // nobody listens: UDP sends still succeed
  {
    StartupScript script = MakeStartupScript(o);
    Session s;
    Play(s, script);
    EXPECT_FALSE(script.Failed());
    EXPECT_TRUE(s.streaming().on());
    EXPECT_EQ(s.streaming().url.port, 39642);
  }
  o.stream->host = "no-such-host.invalid";
  o.perform_run = true;
  StartupScript script = MakeStartupScript(o);
  Session s;
  Play(s, script);
  EXPECT_TRUE(script.Failed());
  ASSERT_FALSE(script.Report().empty());
  EXPECT_EQ(script.Report().back(), "Stream: failed");
  EXPECT_NE(s.streaming().error.find("no-such-host.invalid"), std::string::npos);
  EXPECT_FALSE(s.run().Active());    // the run after it never started
  EXPECT_TRUE(s.mapping().Ready());  // what ran before it stays
}

TEST(StartupScript, ExportsRunEvenWhenOneFailsAndWriteEveryKind) {
  const std::string dir = testing::ScratchDir("script_export");
  StartupOptions o;
  o.markers = "synth";
  o.export_all = ExportOptions{};
  o.export_all->folder = dir + "/missing";
  {
    StartupScript script = MakeStartupScript(o);
    Session s;
    Play(s, script);
    EXPECT_TRUE(script.Done());
    const auto report = script.Report();
    ASSERT_GE(report.size(), 3u);
    for (size_t i = report.size() - 3; i < report.size(); ++i) EXPECT_NE(report[i].find("failed"), std::string::npos);
    EXPECT_FALSE(fs::exists(dir + "/missing"));
  }
  o.export_all->folder = dir;
  StartupScript script = MakeStartupScript(o);
  Session s;
  Play(s, script);
  EXPECT_FALSE(script.Failed());
  for (ExportKind kind : kExportKinds) EXPECT_TRUE(fs::exists(ExportPath(*o.export_all, kind)));
}

TEST(StartupScript, ALiveNeutralIsABackgroundWait) {
  StartupOptions o;
  o.markers = "live";
  StartupScript script = MakeStartupScript(o);
  Session s;
  for (int i = 0; i < 5000 && !script.Settled(); ++i) {
    s.Poll();
    script.Poll(s);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_TRUE(script.Settled());  // a picture need not wait for a neutral that may never come
  EXPECT_FALSE(script.Done());
  EXPECT_NE(s.face().model, nullptr);
}

TEST(StartupScript, AnEmptyScriptIsDoneAtOnce) {
  StartupScript script;
  Session s;
  script.Poll(s);
  EXPECT_TRUE(script.Done());
  EXPECT_TRUE(script.Settled());
  EXPECT_FALSE(script.Failed());
}

}  // namespace
}  // namespace facecap::session
