// Source specs as typed on the command line and picked in the studio.
#include <gtest/gtest.h>

#include "facecap/capture/source_spec.h"
#include "facecap/core/error.h"

namespace facecap {
namespace {

TEST(SourceSpecTest, BuildsEachKind) {
  EXPECT_EQ(MakeSourceFromSpec("uvc:0,2")->Info().kind, SourceKind::kUvc);
  EXPECT_NE(MakeSourceFromSpec("uvc:0,2")->Info().description.find("/dev/video2"), std::string::npos);
  EXPECT_EQ(MakeSourceFromSpec("dc1394")->Info().kind, SourceKind::kDc1394);
  EXPECT_EQ(MakeSourceFromSpec("dc1394:814436102aa2f1d,814436102aa2f1e")->Info().kind, SourceKind::kDc1394);
  EXPECT_EQ(MakeSourceFromSpec("files:a.mkv,b.mkv")->Info().kind, SourceKind::kVideoFiles);
  EXPECT_EQ(MakeSourceFromSpec("files:l/%04d.png,r/%04d.png")->Info().kind, SourceKind::kImageSequence);
  EXPECT_EQ(MakeSourceFromSpec("take:/tmp/some_take")->Info().kind, SourceKind::kTake);
  // A missing take is a status at Open, not an exception here.
  EXPECT_EQ(MakeSourceFromSpec("take:/nonexistent")->Open().code, SourceStatus::Code::kInvalidInput);
}

TEST(SourceSpecTest, MalformedSpecsThrowWithTheSpec) {
  for (const char* bad : {"uvc:0", "uvc:a,b", "uvc:1,1", "dc1394:zz,1", "files:onlyone", "take:", "webcam", ""}) {
    try {
      MakeSourceFromSpec(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_FALSE(std::string(e.what()).empty());
    }
  }
  for (const CaptureDeviceEntry& d : ListCaptureDevices()) EXPECT_NO_THROW(MakeSourceFromSpec(d.spec));
}

}  // namespace
}  // namespace facecap
