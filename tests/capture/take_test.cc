// Take format: round trip, malformed metadata, a writer killed mid-way, a full disk, drops,
// playback (seek, loop, recorded rate), image sequences and video pairs.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <random>
#include <thread>

#include "facecap/capture/image_sequence_source.h"
#include "facecap/capture/rig_json.h"
#include "facecap/capture/take_format.h"
#include "facecap/capture/take_source.h"
#include "facecap/capture/take_writer.h"
#include "facecap/capture/video_pair_source.h"
#include "facecap/core/error.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;
using Code = SourceStatus::Code;

std::string FreshDir(const std::string& name) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/capture_take/" + name;
  fs::remove_all(dir);
  fs::create_directories(fs::path(dir).parent_path());
  return dir;
}

// Deterministic frame `i`: random pixels (incompressible, so PNG must be exactly lossless).
StereoFrame MakeFrame(int64_t i, int w = 64, int h = 48) {
  StereoFrame f;
  std::mt19937 rng(static_cast<uint32_t>(1000 + i));
  f.left.create(h, w, CV_8UC3);
  f.right.create(h, w, CV_8UC3);
  for (auto* m : {&f.left, &f.right})
    for (auto it = m->begin<cv::Vec3b>(); it != m->end<cv::Vec3b>(); ++it)
      *it = cv::Vec3b(rng() & 255, rng() & 255, rng() & 255);
  f.index = i;
  f.left_time_s = 100.0 + i / 30.0;
  f.right_time_s = f.left_time_s + 0.0005;
  return f;
}

bool SameImage(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

TakeMetadata SmallMetadata(int w = 64, int h = 48) {
  TakeMetadata m;
  m.source_kind = SourceKind::kSynthetic;
  m.source_description = "test frames";
  m.width_px = w;
  m.height_px = h;
  m.rate_hz = 30;
  return m;
}

StereoRig TestRig() {
  StereoRig rig;
  rig.left = {640, 480, 770, 771, 320.5, 240.5, {-0.1, 0.02, 0.001, -0.001, 0}};
  rig.right = rig.left;
  rig.right_from_left.R = Eigen::AngleAxisd(-0.08, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rig.right_from_left.t_mm = {-119.5, 0.3, 5.0};
  return rig;
}

TEST(TakeTest, WriteReadRoundTripIsBitExact) {
  const std::string dir = FreshDir("roundtrip");
  TakeMetadata meta = SmallMetadata();
  meta.rig = TestRig();
  meta.extra = {{"seed", 7}};
  TakeWriter writer({dir, 64, 1, false, 2}, meta);
  writer.Open();
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(writer.Push(MakeFrame(i), i == 2 ? nlohmann::json{{"marker", i}} : nlohmann::json()));
  }
  const TakeWriterStats stats = writer.Close();
  EXPECT_EQ(stats.frames_written, 6);
  EXPECT_EQ(stats.frames_dropped, 0);
  EXPECT_FALSE(stats.failed);

  TakeSource source(dir);
  ASSERT_TRUE(source.Open().ok());
  EXPECT_TRUE(source.metadata().complete);
  EXPECT_EQ(source.metadata().frame_count, 6);
  ASSERT_TRUE(source.metadata().rig.has_value());
  EXPECT_NEAR(source.metadata().rig->right_from_left.t_mm.x(), -119.5, 1e-12);
  EXPECT_NEAR(source.metadata().rig->left.dist[0], -0.1, 1e-12);
  EXPECT_EQ(source.metadata().extra["seed"], 7);
  EXPECT_EQ(source.Info().frame_count, 6);
  ASSERT_TRUE(source.Start().ok());
  for (int i = 0; i < 6; ++i) {
    StereoFrame f;
    ASSERT_TRUE(source.Read(&f).ok()) << i;
    const StereoFrame want = MakeFrame(i);
    EXPECT_TRUE(SameImage(f.left, want.left)) << i;
    EXPECT_TRUE(SameImage(f.right, want.right)) << i;
    EXPECT_EQ(f.index, i);
    EXPECT_NEAR(f.left_time_s, want.left_time_s, 1e-9);
    EXPECT_NEAR(f.SkewS(), 0.0005, 1e-8);
  }
  StereoFrame f;
  EXPECT_EQ(source.Read(&f).code, Code::kEndOfStream);
  ASSERT_TRUE(source.Truth(2).has_value());
  EXPECT_EQ((*source.Truth(2))["marker"], 2);
  EXPECT_FALSE(source.Truth(1).has_value());
}

TEST(TakeTest, SeekLoopAndRecordedRate) {
  const std::string dir = FreshDir("seek");
  TakeWriter writer({dir}, SmallMetadata());
  writer.Open();
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(writer.Push(MakeFrame(i)));
  writer.Close();

  TakeSource source(dir, {true, PlaybackRate::kAsFastAsPossible});
  ASSERT_TRUE(source.Open().ok());
  ASSERT_TRUE(source.Start().ok());
  ASSERT_TRUE(source.Seek(2).ok());
  StereoFrame f;
  std::vector<int64_t> order;
  std::vector<double> times;
  for (int k = 0; k < 6; ++k) {
    ASSERT_TRUE(source.Read(&f).ok());
    order.push_back(f.index);
    times.push_back(f.left_time_s);
    EXPECT_TRUE(SameImage(f.left, MakeFrame(f.index).left));
  }
  EXPECT_EQ(order, (std::vector<int64_t>{2, 3, 0, 1, 2, 3}));
  for (size_t k = 1; k < times.size(); ++k) EXPECT_NEAR(times[k] - times[k - 1], 1 / 30.0, 1e-6);
  EXPECT_EQ(source.Seek(4).code, Code::kInvalidInput);
  EXPECT_EQ(source.Seek(-1).code, Code::kInvalidInput);

  // Recorded rate: 4 frames at 30 Hz span 0.1 s; playback cannot be faster than that.
  TakeSource paced(dir, {false, PlaybackRate::kRecorded});
  ASSERT_TRUE(paced.Open().ok());
  ASSERT_TRUE(paced.Start().ok());
  const auto t0 = std::chrono::steady_clock::now();
  while (paced.Read(&f).ok()) {
  }
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(elapsed_s, 0.095);
}

TEST(TakeTest, ReadBeforeOpenOrStartIsAStatus) {
  TakeSource source(FreshDir("notopen"));
  StereoFrame f;
  EXPECT_EQ(source.Read(&f).code, Code::kNotOpen);
  EXPECT_EQ(source.Start().code, Code::kNotOpen);
  const SourceStatus s = source.Open();
  EXPECT_EQ(s.code, Code::kInvalidInput);
  EXPECT_NE(s.message.find("no take metadata"), std::string::npos) << s.message;
}

void WriteText(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
}

TEST(TakeTest, MalformedMetadataNamesTheField) {
  const nlohmann::json good = TakeMetadataToJson(SmallMetadata());
  struct Case {
    std::string key;
    nlohmann::json value;  // null = remove the key
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"rate_hz", "fast", "'rate_hz'"},  {"rate_hz", nullptr, "'rate_hz' is missing"},
      {"width_px", 0, "'width_px'"},     {"frame_count", 1.5, "'frame_count'"},
      {"format", "other", "'format'"},   {"version", 99, "'version'"},
      {"complete", "yes", "'complete'"}, {"start_time_utc", 3, "'start_time_utc'"},
  };
  for (const Case& c : cases) {
    nlohmann::json j = good;
    if (c.value.is_null())
      j.erase(c.key);
    else
      j[c.key] = c.value;
    const std::string dir = FreshDir("malformed_" + c.key);
    WriteText(TakeMetadataPath(dir), j.dump());
    TakeSource source(dir);
    const SourceStatus s = source.Open();
    EXPECT_EQ(s.code, Code::kInvalidInput) << c.key;
    EXPECT_NE(s.message.find(c.expect), std::string::npos) << s.message;
    EXPECT_NE(s.message.find("take.json"), std::string::npos) << s.message;
  }
  // Source kind, rig fields, and text that is not JSON at all.
  nlohmann::json j = good;
  j["source"]["kind"] = "betamax";
  EXPECT_THROW(TakeMetadataFromJson(j, "take.json"), Error);
  try {
    TakeMetadataFromJson(j, "take.json");
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("source.kind"), std::string::npos) << e.what();
  }
  j = good;
  j["rig"] = RigToJson(TestRig());
  j["rig"]["left"].erase("fx_px");
  try {
    TakeMetadataFromJson(j, "take.json");
    ADD_FAILURE() << "missing rig.left.fx_px accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("left.fx_px"), std::string::npos) << e.what();
  }
  const std::string dir = FreshDir("notjson");
  WriteText(TakeMetadataPath(dir), "{ \"format\": ");
  TakeSource source(dir);
  const SourceStatus s = source.Open();
  EXPECT_NE(s.message.find("not valid JSON"), std::string::npos) << s.message;
}

TEST(TakeTest, TimestampsPartialLastLineIgnoredGapRejected) {
  const std::string dir = FreshDir("timestamps");
  WriteText(TakeTimestampsPath(dir),
            "take_index,source_index,left_time_s,right_time_s\n0,5,1.0,1.001\n1,6,1.033,1.034\n2,7,1.0");
  const std::vector<TakeTimestamp> t = ReadTakeTimestamps(dir);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].source_index, 6);
  EXPECT_DOUBLE_EQ(t[1].right_time_s, 1.034);
  WriteText(TakeTimestampsPath(dir), "0,0,1,1\n2,1,2,2\n");
  EXPECT_THROW(ReadTakeTimestamps(dir), Error);
  WriteText(TakeTimestampsPath(dir), "0,0,1,1\nbanana\n");
  EXPECT_THROW(ReadTakeTimestamps(dir), Error);
  EXPECT_TRUE(ReadTakeTimestamps(FreshDir("no_timestamps")).empty());
}

TEST(TakeTest, RigJsonRoundTripAndRejectsNonRotation) {
  const StereoRig rig = TestRig();
  const StereoRig back = RigFromJson(RigToJson(rig), "rig");
  EXPECT_LT((back.right_from_left.R - rig.right_from_left.R).norm(), 1e-15);
  EXPECT_EQ(back.left.width_px, 640);
  nlohmann::json j = RigToJson(rig);
  j["right_from_left"]["R"][0] = 2.0;
  EXPECT_THROW(RigFromJson(j, "rig"), Error);
  j = RigToJson(rig);
  j["right"]["dist"] = {1, 2};
  EXPECT_THROW(RigFromJson(j, "rig"), Error);
}

TEST(TakeTest, WriterRefusesExistingTakeAndWrongFrames) {
  const std::string dir = FreshDir("existing");
  {
    TakeWriter writer({dir}, SmallMetadata());
    writer.Open();
    EXPECT_THROW(writer.Push(MakeFrame(0, 32, 32)), Error);  // wrong size
    EXPECT_THROW(writer.Push(StereoFrame{}), Error);         // empty
    writer.Close();
  }
  TakeWriter again({dir}, SmallMetadata());
  EXPECT_THROW(again.Open(), Error);
  EXPECT_THROW(TakeWriter({dir, 0}, SmallMetadata()), Error);
  EXPECT_THROW(TakeWriter({""}, SmallMetadata()), Error);
  TakeWriter closed({FreshDir("never_opened")}, SmallMetadata());
  EXPECT_FALSE(closed.Push(MakeFrame(0)));  // not open: dropped, counted
  EXPECT_EQ(closed.Stats().frames_dropped, 1);
}

TEST(TakeTest, FullQueueDropsAndCountsWithoutBlocking) {
  const std::string dir = FreshDir("drops");
  TakeWriter writer({dir, 1, 9}, SmallMetadata(320, 240));
  writer.Open();
  const StereoFrame big = MakeFrame(0, 320, 240);
  int accepted = 0;
  for (int i = 0; i < 40; ++i) accepted += writer.Push(big) ? 1 : 0;
  const TakeWriterStats stats = writer.Close();
  EXPECT_EQ(stats.frames_pushed, 40);
  EXPECT_EQ(stats.frames_written, accepted);
  EXPECT_EQ(stats.frames_written + stats.frames_dropped, 40);
  EXPECT_GT(stats.frames_dropped, 0);  // 40 pushes in microseconds vs ~ms per PNG
  TakeSource source(dir);
  ASSERT_TRUE(source.Open().ok());
  EXPECT_EQ(source.Info().frame_count, accepted);
  EXPECT_EQ(source.metadata().dropped_frames, stats.frames_dropped);
}

TEST(TakeTest, BlockingWriterForOfflineSourcesNeverDrops) {
  const std::string dir = FreshDir("blocking");
  TakeWriterOptions options{dir, 1, 9};
  options.block_when_full = true;
  TakeWriter writer(options, SmallMetadata(320, 240));
  writer.Open();
  const StereoFrame big = MakeFrame(0, 320, 240);
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(writer.Push(big));
  const TakeWriterStats stats = writer.Close();
  EXPECT_EQ(stats.frames_written, 10);
  EXPECT_EQ(stats.frames_dropped, 0);
}

TEST(TakeTest, WriterKilledMidwayReopensWithEveryFlushedFrame) {
  const std::string dir = FreshDir("killed");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // Child: record forever (never dropping), until killed.
    TakeWriter writer({dir, 4, 1, false, 3}, SmallMetadata());
    writer.Open();
    for (int64_t i = 0;; ++i) {
      while (!writer.Push(MakeFrame(i))) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    _exit(0);
  }
  // Parent: wait until a dozen frames are on disk, then SIGKILL the writer mid-stream.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  size_t seen = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    try {
      seen = ReadTakeTimestamps(dir).size();
    } catch (const Error&) {
    }
    if (seen >= 12) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_EQ(kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_GE(seen, 12u) << "child did not write frames in time";

  TakeSource source(dir);
  const SourceStatus open = source.Open();
  ASSERT_TRUE(open.ok()) << open.message;
  EXPECT_FALSE(source.metadata().complete);
  const int64_t n = source.Info().frame_count;
  EXPECT_GE(n, static_cast<int64_t>(seen));     // every line seen before the kill is readable
  EXPECT_LE(source.metadata().frame_count, n);  // take.json may lag, never leads
  ASSERT_TRUE(source.Start().ok());
  for (int64_t i = 0; i < n; ++i) {
    StereoFrame f;
    const SourceStatus s = source.Read(&f);
    ASSERT_TRUE(s.ok()) << i << ": " << s.message;
    EXPECT_TRUE(SameImage(f.left, MakeFrame(i).left)) << i;
    EXPECT_TRUE(SameImage(f.right, MakeFrame(i).right)) << i;
  }
}

TEST(TakeTest, FullDiskStopsWithMessageAndKeepsWrittenFrames) {
  const std::string dir = FreshDir("fulldisk");
  TakeWriter writer({dir, 64}, SmallMetadata());
  writer.Open();
  // The 4th left image goes to /dev/full: the kernel answers ENOSPC exactly as a full disk does.
  fs::create_symlink("/dev/full", TakeImagePath(dir, true, 3) + ".part");
  for (int i = 0; i < 8; ++i) writer.Push(MakeFrame(i));
  const TakeWriterStats stats = writer.Close();
  EXPECT_TRUE(stats.failed);
  EXPECT_NE(stats.error.find("disk full"), std::string::npos) << stats.error;
  EXPECT_NE(stats.error.find("000003.png"), std::string::npos) << stats.error;
  EXPECT_EQ(stats.frames_written, 3);
  EXPECT_EQ(stats.frames_written + stats.frames_dropped, 8);
  TakeSource source(dir);
  ASSERT_TRUE(source.Open().ok());
  EXPECT_EQ(source.Info().frame_count, 3);
  EXPECT_FALSE(source.metadata().complete);
  EXPECT_NE(source.metadata().error.find("disk full"), std::string::npos);
  ASSERT_TRUE(source.Start().ok());
  StereoFrame f;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(source.Read(&f).ok());
    EXPECT_TRUE(SameImage(f.left, MakeFrame(i).left));
  }
}

TEST(ImageSequenceTest, PrintfAndWildcardPatterns) {
  const std::string dir = FreshDir("sequence");
  fs::create_directories(dir + "/l");
  fs::create_directories(dir + "/r");
  for (int i = 1; i <= 3; ++i) {
    const StereoFrame f = MakeFrame(i);
    char name[64];
    std::snprintf(name, sizeof name, "/l/img_%04d.png", i);
    cv::imwrite(dir + name, f.left);
    std::snprintf(name, sizeof name, "/r/cam1_%02d.png", i);
    cv::imwrite(dir + name, f.right);
  }
  EXPECT_EQ(ExpandImagePattern(dir + "/l/img_%04d.png", 1).size(), 3u);
  EXPECT_TRUE(ExpandImagePattern(dir + "/l/img_%04d.png", 0).empty());  // numbering starts at 1
  EXPECT_THROW(ExpandImagePattern(dir + "/l/%d_%d.png"), Error);
  EXPECT_THROW(ExpandImagePattern(dir + "/l/%s.png"), Error);
  EXPECT_EQ(ExpandImagePattern(dir + "/r/*.png").size(), 3u);

  ImageSequenceSource source(dir + "/l/*.png", dir + "/r/cam1_*.png", 15.0);
  ASSERT_TRUE(source.Open().ok());
  EXPECT_EQ(source.Info().frame_count, 3);
  EXPECT_EQ(source.Info().width_px, 64);
  ASSERT_TRUE(source.Start().ok());
  StereoFrame f;
  for (int i = 1; i <= 3; ++i) {
    ASSERT_TRUE(source.Read(&f).ok());
    EXPECT_TRUE(SameImage(f.left, MakeFrame(i).left));
    EXPECT_TRUE(SameImage(f.right, MakeFrame(i).right));
    EXPECT_NEAR(f.left_time_s, (i - 1) / 15.0, 1e-12);
  }
  EXPECT_EQ(source.Read(&f).code, Code::kEndOfStream);

  ImageSequenceSource missing(dir + "/nothing/*.png", dir + "/r/*.png");
  EXPECT_EQ(missing.Open().code, Code::kUnavailable);
  cv::imwrite(dir + "/small.png", cv::Mat(10, 10, CV_8UC3, cv::Scalar(1, 2, 3)));
  ImageSequenceSource mismatched(dir + "/small.png", dir + "/r/cam1_01.png");
  EXPECT_EQ(mismatched.Open().code, Code::kInvalidInput);
}

TEST(ImageSequenceTest, ADamagedImageCostsItsFrameOnly) {
  const std::string dir = FreshDir("damaged_sequence");
  for (const char* side : {"l", "r"}) fs::create_directories(dir + "/" + side);
  for (int i = 0; i < 4; ++i) {
    const StereoFrame f = MakeFrame(i);
    cv::imwrite(dir + "/l/" + std::to_string(i) + ".png", f.left);
    cv::imwrite(dir + "/r/" + std::to_string(i) + ".png", f.right);
  }
  // Frame 1's left image cut short (a copy that failed), frame 2's right one not an image at all.
  fs::resize_file(dir + "/l/1.png", 60);
  std::ofstream(dir + "/r/2.png") << "not a png";
  ImageSequenceSource source(dir + "/l/*.png", dir + "/r/*.png", 30.0);
  ASSERT_TRUE(source.Open().ok());
  ASSERT_TRUE(source.Start().ok());
  StereoFrame f;
  ASSERT_TRUE(source.Read(&f).ok());
  EXPECT_TRUE(SameImage(f.left, MakeFrame(0).left));
  for (const char* bad : {"/l/1.png", "/r/2.png"}) {
    const SourceStatus st = source.Read(&f);
    EXPECT_EQ(st.code, Code::kIoError);
    EXPECT_NE(st.message.find(bad), std::string::npos) << st.message;
  }
  ASSERT_TRUE(source.Read(&f).ok());  // the stream goes on after the damaged frames
  EXPECT_EQ(f.index, 3);
  EXPECT_TRUE(SameImage(f.right, MakeFrame(3).right));
  EXPECT_EQ(source.Read(&f).code, Code::kEndOfStream);
  EXPECT_EQ(source.Counters().frames_delivered, 2);
  EXPECT_EQ(source.Counters().frames_dropped, 4);  // two pairs
}

// Checks whether OpenCV's FFmpeg backend writes FFV1 here, and whether it is lossless for BGR.
// The result is recorded in docs/capture.md; the take format uses PNG either way.
TEST(VideoPairTest, Ffv1WriteAndPairPlayback) {
  const std::string dir = FreshDir("video");
  fs::create_directories(dir);
  const int n = 5;
  bool wrote = true;
  for (const char* side : {"left", "right"}) {
    cv::VideoWriter out(dir + "/" + side + ".mkv", cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 30.0,
                        cv::Size(64, 48));
    if (!out.isOpened()) {
      wrote = false;
      break;
    }
    for (int i = 0; i < n; ++i) out.write(side[0] == 'l' ? MakeFrame(i).left : MakeFrame(i).right);
  }
  if (!wrote) GTEST_SKIP() << "OpenCV's FFmpeg cannot write FFV1 on this machine";
  VideoPairSource source(dir + "/left.mkv", dir + "/right.mkv");
  const SourceStatus open = source.Open();
  ASSERT_TRUE(open.ok()) << open.message;
  EXPECT_EQ(source.Info().width_px, 64);
  EXPECT_NEAR(source.Info().rate_hz, 30.0, 1e-6);
  ASSERT_TRUE(source.Start().ok());
  StereoFrame f;
  double max_error = 0;
  int read = 0;
  while (source.Read(&f).ok()) {
    max_error = std::max(max_error, cv::norm(f.left, MakeFrame(f.index).left, cv::NORM_INF));
    ++read;
  }
  EXPECT_EQ(read, n);
  RecordProperty("ffv1_max_abs_error", std::to_string(max_error));
  std::printf("FFV1 round trip through OpenCV: max abs pixel error %.0f\n", max_error);
  ASSERT_TRUE(source.Seek(3).ok());
  ASSERT_TRUE(source.Read(&f).ok());
  EXPECT_EQ(f.index, 3);
  EXPECT_NEAR(f.left_time_s, 0.1, 1e-9);
  VideoPairSource missing(dir + "/none.mkv", dir + "/right.mkv");
  EXPECT_EQ(missing.Open().code, Code::kUnavailable);
}

}  // namespace
}  // namespace facecap
