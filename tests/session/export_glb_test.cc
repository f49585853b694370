// The Export step's .glb (Session::Export / WriteExport): by default the compact deformation basis
// (io::CompactGlbWriter, as `facecap perform` writes), the head's motion on the node when the
// recording measured it; --max-keyframes style per-key targets when asked.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "facecap/core/error.h"
#include "facecap/session/export.h"
#include "facecap/session/session.h"
#include "test_util.h"

namespace facecap::session {
namespace {

namespace fs = std::filesystem;

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// The glb's JSON chunk (header 12 bytes, then chunk length, type, data).
std::string GlbJson(const std::string& glb) {
  if (glb.size() < 20 || glb.compare(0, 4, "glTF") != 0) return "";
  uint32_t length = 0;
  std::memcpy(&length, glb.data() + 12, 4);
  return glb.substr(20, length);
}

void ProcessSyntheticTake(Session& s) {
  ASSERT_TRUE(s.Wait(s.LoadMesh(DefaultFacePath())));
  ASSERT_TRUE(s.Wait(s.LoadTake("synth")));
  ASSERT_TRUE(s.Wait(s.Suggest()));
  s.AcceptAllPairs();
  ASSERT_TRUE(s.FitRbf().converged);
  ASSERT_TRUE(s.Wait(s.ProcessTake()));
}

TEST(SessionExportGlb, TheDefaultIsTheCompactBasisAndFarSmallerThanATargetPerFrame) {
  Session s;
  ProcessSyntheticTake(s);
  ExportOptions options;
  options.folder = testing::ScratchDir("session_export_glb");
  options.base_name = "compact";
  const JobHandle compact = s.Export(ExportKind::kGlb, options);
  ASSERT_TRUE(s.Wait(compact)) << compact.message();
  const std::string summary = s.exports().last[static_cast<int>(ExportKind::kGlb)].summary;
  EXPECT_NE(summary.find("compact"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("head motion"), std::string::npos) << summary;  // a marker take measures no head
  const std::string compact_glb = ReadAll(ExportPath(options, ExportKind::kGlb));
  const std::string json = GlbJson(compact_glb);
  ASSERT_FALSE(json.empty());
  EXPECT_NE(json.find("\"weights\""), std::string::npos);
  EXPECT_EQ(json.find("\"rotation\""), std::string::npos);

  options.base_name = "per_key";
  options.max_keyframes = 1000;  // every frame a key
  ASSERT_TRUE(s.Wait(s.Export(ExportKind::kGlb, options)));
  const std::string per_key_glb = ReadAll(ExportPath(options, ExportKind::kGlb));
  EXPECT_NE(s.exports().last[static_cast<int>(ExportKind::kGlb)].summary.find("keyframes"), std::string::npos);
  // 128 frames: 65 components vs 128 targets (a minute of take amortises the basis far more).
  EXPECT_LT(compact_glb.size() * 2, per_key_glb.size()) << compact_glb.size() << " vs " << per_key_glb.size();
}

TEST(SessionExportGlb, AMeasuredHeadBecomesTheNodesAnimation) {
  Session s;
  ASSERT_TRUE(s.Wait(s.LoadMesh(DefaultFacePath())));
  const auto& model = *s.face().model;
  PerformanceRecording rec;
  for (int d = 0; d < model.DofCount(); ++d) rec.dof_names.push_back(model.DofName(d));
  for (int f = 0; f < 20; ++f) {
    RecordedFrame r;
    r.index = f;
    r.time_s = f / 30.0;
    r.dofs = model.RestDofs();
    r.dofs[0] = 0.5 * f / 19.0;  // one muscle contracts over the take
    r.head_tracked = true;
    r.head_rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * f, Eigen::Vector3d::UnitY()));
    r.head_translation_mm = Eigen::Vector3d(0.5 * f, 0, 0);
    rec.frames.push_back(r);
  }
  ExportOptions options;
  options.folder = testing::ScratchDir("session_export_glb_head");
  JobContext context;
  const std::string summary = WriteExport(ExportKind::kGlb, rec, &model, {}, options, context).summary;
  EXPECT_NE(summary.find("head motion"), std::string::npos) << summary;
  const std::string json = GlbJson(ReadAll(ExportPath(options, ExportKind::kGlb)));
  EXPECT_NE(json.find("\"rotation\""), std::string::npos);
  EXPECT_NE(json.find("\"translation\""), std::string::npos);
}

TEST(SessionExportGlb, NoRigOrAMissingFolderFailsAndWritesNothing) {
  PerformanceRecording rec;
  rec.frames.resize(2);
  rec.frames[1].time_s = 0.1;
  ExportOptions options;
  options.folder = testing::ScratchDir("session_export_glb_bad") + "/missing";
  JobContext context;
  EXPECT_THROW(WriteExport(ExportKind::kGlb, rec, nullptr, {}, options, context), Error);
  EXPECT_FALSE(fs::exists(options.folder));
  Session s;
  const JobHandle h = s.Export(ExportKind::kGlb, options);  // nothing recorded
  EXPECT_FALSE(s.Wait(h));
  EXPECT_NE(h.message().find("nothing recorded"), std::string::npos);
}

}  // namespace
}  // namespace facecap::session
