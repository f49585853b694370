// `facecap track` end to end on a small rendered take: image sequences, a rig file, a layout.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "facecap/calib/rig_file.h"
#include "facecap/io/c3d_reader.h"
#include "facecap/io/marker_csv.h"
#include "tracking/synthetic_take.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

int RunFacecap(const std::string& args, const std::string& log) {
  return std::system((std::string(FACECAP_EXE) + " " + args + " > " + log + " 2>&1").c_str());
}

TEST(TrackCommand, WritesCsvC3dAndTrcFromImageSequences) {
  const fs::path dir = fs::path(FACECAP_TEST_TMP) / "track_command";
  fs::remove_all(dir);
  fs::create_directories(dir / "left");
  fs::create_directories(dir / "right");
  const StereoRig rig = testing::TestRig(true);
  const MarkerLayout layout = testing::PaperLayout();
  const int frames = 8;
  std::vector<testing::TakeFrame> truth;
  for (int f = 0; f < frames; ++f) {
    truth.push_back(testing::RenderTakeFrame(rig, layout, f, {}));
    char name[32];
    std::snprintf(name, sizeof name, "%04d.png", f);
    cv::imwrite((dir / "left" / name).string(), truth.back().left);
    cv::imwrite((dir / "right" / name).string(), truth.back().right);
  }
  calib::RigFile rf;
  rf.rig = rig;
  rf.method = "truth";
  calib::SaveRig((dir / "rig.yml").string(), rf);
  std::ofstream((dir / "layout.json").string()) << MarkerLayoutToJson(layout).dump(1);

  const std::string args = "track --rig " + (dir / "rig.yml").string() + " --left '" + (dir / "left/*.png").string() +
                           "' --right '" + (dir / "right/*.png").string() + "' --layout " +
                           (dir / "layout.json").string() + " --filter none --neutral-frames 3 --out " +
                           (dir / "m.csv").string() + " --c3d " + (dir / "m.c3d").string() + " --trc " +
                           (dir / "m.trc").string();
  ASSERT_EQ(RunFacecap(args, (dir / "log.txt").string()), 0);
  const auto rows = ReadMarkerCsv((dir / "m.csv").string());
  ASSERT_EQ(rows.size(), static_cast<size_t>(frames * layout.size()));
  double err = 0;
  for (const auto& r : rows) {
    ASSERT_EQ(r.status, "tracked") << r.marker << " frame " << r.frame;
    err += (*r.point_in_left_mm - truth[r.frame].in_camera[*layout.IndexOf(r.marker)]).norm();
  }
  EXPECT_LT(err / rows.size(), 0.1);
  const C3dFile c3d = ReadC3d((dir / "m.c3d").string());
  EXPECT_EQ(c3d.trajectories.labels, layout.Names());
  EXPECT_EQ(c3d.trajectories.frame_count(), frames);
  EXPECT_NEAR(c3d.trajectories.frames[3][0].position_mm->z(), rows[3 * layout.size()].point_in_left_mm->z(), 1e-3);
  EXPECT_TRUE(fs::exists(dir / "m.trc"));

  // Bad input: a missing rig, an unknown filter.
  EXPECT_NE(RunFacecap("track --rig /nonexistent.yml --left a --right b --out x.csv", (dir / "log2.txt").string()), 0);
  EXPECT_NE(RunFacecap("track --rig " + (dir / "rig.yml").string() + " --left '" + (dir / "left/*.png").string() +
                           "' --right '" + (dir / "right/*.png").string() + "' --filter kalman --out " +
                           (dir / "y.csv").string(),
                       (dir / "log3.txt").string()),
            0);
}

}  // namespace
}  // namespace facecap
