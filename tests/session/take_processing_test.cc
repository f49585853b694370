// The operations `facecap perform` runs on the session (and the studio's Map and Perform steps):
// a tracker CSV with its camera-frame columns, correspondences from a file, the mapping's layout,
// a setup laid onto loaded markers, and ProcessTake's full record (ARKit channels, the head's
// motion, the corrective layer) with its exports by file name. Known truth: the default face
// performing a smile and the jaw in a head frame turned from the mesh frame.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "facecap/core/assets.h"
#include "facecap/core/error.h"
#include "facecap/io/arkit_csv.h"
#include "facecap/io/contraction_csv.h"
#include "facecap/io/gltf_export.h"
#include "facecap/perform/face_loading.h"
#include "facecap/session/session.h"
#include "performed_take.h"
#include "test_util.h"

namespace facecap::session {
namespace {

namespace fs = std::filesystem;

struct Fixture {
  std::string dir, csv;
  std::vector<std::vector<double>> truth;
};

Fixture MakeTake(const std::string& name, int frames = 12) {
  Fixture f;
  f.dir = testing::ScratchDir(name);
  f.csv = testing::WritePerformedTake(*perform::LoadFaceModel(), f.dir, frames, &f.truth);
  return f;
}

void MapTake(Session& s, const std::string& csv) {
  ASSERT_TRUE(s.Wait(s.LoadMesh(DefaultFacePath())));
  ASSERT_TRUE(s.Wait(s.LoadTake(csv)));
  ASSERT_TRUE(s.Wait(s.Suggest()));
  s.AcceptAllPairs();
  ASSERT_TRUE(s.FitRbf().converged);
}

TEST(TakeProcessing, ATrackerCsvKeepsEveryRowsPositionsAndStatus) {
  const Fixture f = MakeTake("take_processing_csv");
  const MarkerTake take = LoadMarkerTake(f.csv);
  ASSERT_EQ(take.in_left_mm.size(), 12u);
  ASSERT_EQ(take.status.size(), 12u);
  EXPECT_EQ(take.status[7][3], "lost");
  EXPECT_FALSE(take.in_head_mm[7][3].has_value());  // not IK input
  EXPECT_EQ(take.status[6][3], "tracked");
  ASSERT_TRUE(take.in_left_mm[6][3] && take.seen_in_head_mm[6][3]);
  EXPECT_NEAR((*take.in_left_mm[6][3] - *take.seen_in_head_mm[6][3]).z(), 600.0, 1e-3);
  // A synthetic take has no camera-frame columns.
  EXPECT_TRUE(
      MakeSyntheticTake(*perform::LoadFaceModel(), face::LoadExpressions(AssetPath("expressions/universal.json")), 2, 4)
          .in_left_mm.empty());
}

TEST(TakeProcessing, ATakeTrackedInMemoryMapsAsItsCsvDoes) {
  const Fixture f = MakeTake("take_processing_in_memory");
  auto tracked = std::make_shared<TrackedTake>();
  std::vector<std::vector<double>> truth;
  tracked->frames = testing::PerformedTakeFrames(*perform::LoadFaceModel(), 12, &truth);
  tracked->names = LoadDefaultTrackingLayout().Names();
  Session s;
  ASSERT_TRUE(s.Wait(s.UseTrackedTake(tracked, "the take in memory")));
  const MarkerTake& in_memory = *s.mapping().take;
  const MarkerTake from_csv = LoadMarkerTake(f.csv);
  ASSERT_EQ(in_memory.names, from_csv.names);
  ASSERT_EQ(in_memory.frame_count(), from_csv.frame_count());
  EXPECT_EQ(in_memory.source, "the take in memory");
  EXPECT_EQ(in_memory.status, from_csv.status);
  for (int m = 0; m < in_memory.marker_count(); ++m)
    EXPECT_LT((in_memory.neutral_in_head_mm[m] - from_csv.neutral_in_head_mm[m]).norm(), 1e-3) << m;
  EXPECT_FALSE(in_memory.in_head_mm[7][3].has_value());  // the lost marker is no IK input
  ASSERT_TRUE(in_memory.in_head_mm[6][3] && from_csv.in_head_mm[6][3]);
  EXPECT_LT((*in_memory.in_head_mm[6][3] - *from_csv.in_head_mm[6][3]).norm(), 1e-3);
  EXPECT_EQ(s.mapping().names, from_csv.names);  // the Map step's markers are the take's

  // No frames, or a frame whose markers are not the layout's: refused, the take in use stays.
  EXPECT_FALSE(s.Wait(s.UseTrackedTake(std::make_shared<TrackedTake>(), "an empty take")));
  auto short_take = std::make_shared<TrackedTake>(*tracked);
  short_take->frames[2].markers.pop_back();
  const JobHandle refused = s.UseTrackedTake(short_take, "a short frame");
  EXPECT_FALSE(s.Wait(refused));
  EXPECT_NE(refused.message().find("frame 2 has 11 markers"), std::string::npos) << refused.message();
  EXPECT_EQ(s.mapping().take->source, "the take in memory");
}

TEST(TakeProcessing, ProcessTakeRecordsArkitHeadAndCorrectiveAndExportsByName) {
  const Fixture f = MakeTake("take_processing_record");
  Session s;
  MapTake(s, f.csv);
  ProcessOptions process;
  process.corrective = true;
  ASSERT_TRUE(s.Wait(s.ProcessTake(process)));
  const PerformanceRecording& rec = *s.recording().recording;
  ASSERT_EQ(rec.frame_count(), 12);
  ASSERT_NE(rec.corrective, nullptr);  // the default surface layer ran
  EXPECT_EQ(rec.skins, nullptr);       // geometric: no skins kept
  for (const RecordedFrame& r : rec.frames) {
    ASSERT_TRUE(r.arkit.has_value());
    EXPECT_TRUE(r.head_tracked);  // measured from the camera-frame columns
    EXPECT_EQ(r.corrective_used.size(), 12u);
    EXPECT_EQ(r.skin_frame, -1);
  }
  EXPECT_EQ(rec.frames[7].markers_used, 11);
  // The head did not move (a fixed head frame): the same pose in every frame, no translation.
  EXPECT_LT(rec.frames.back().head_rotation.angularDistance(rec.frames.front().head_rotation), 1e-3);
  EXPECT_LT(rec.frames.back().head_translation_mm.norm(), 0.05);
  // The smile at the peak is in the ARKit channels and in the contractions.
  const int peak = 8;
  EXPECT_GT((*rec.frames[peak].arkit)[*perform::ArkitChannelIndex("mouthSmileLeft")], 0.3);
  const int smile = s.face().model->FindDof("zygomatic_major_l");
  EXPECT_NEAR(rec.frames[peak].dofs[smile], f.truth[peak][smile], 0.15);

  ExportOptions options;
  options.path = f.dir + "/named_arkit.csv";
  ASSERT_TRUE(s.Wait(s.Export(ExportKind::kArkitCsv, options)));
  const io::ArkitTake arkit = io::ReadArkitCsv(options.path, 30);
  ASSERT_EQ(arkit.values.size(), 12u);
  EXPECT_NEAR(arkit.values[peak][*perform::ArkitChannelIndex("mouthSmileLeft")],
              (*rec.frames[peak].arkit)[*perform::ArkitChannelIndex("mouthSmileLeft")], 1e-6);
  options.path = f.dir + "/named_curves.csv";
  ASSERT_TRUE(s.Wait(s.Export(ExportKind::kCurves, options)));
  EXPECT_EQ(io::ReadContractionCsv(options.path).extra_names, io::CurvesExtraColumns());
  // A frame's output mesh is made again from its record (the exports' mesh); a frame outside the
  // recording is refused.
  std::vector<Eigen::Vector3f> mesh;
  OutputMesh(rec, *s.face().model, peak, &mesh);
  EXPECT_EQ(mesh.size(), s.face().rest.positions_mm.size());
  EXPECT_THROW(OutputMesh(rec, *s.face().model, rec.frame_count(), &mesh), Error);
  options.path = f.dir + "/missing/x.glb";  // a folder that does not exist: refused, nothing written
  EXPECT_FALSE(s.Wait(s.Export(ExportKind::kGlb, options)));
  EXPECT_FALSE(fs::exists(options.path));

  // Without the corrective layer (the Perform view's Process take): the muscles alone.
  ASSERT_TRUE(s.Wait(s.ProcessTake()));
  EXPECT_EQ(s.recording().recording->corrective, nullptr);
  EXPECT_TRUE(s.recording().recording->frames[peak].corrective_used.empty());

  // A recording without ARKit channels has no ARKit CSV to write.
  PerformanceRecording bare;
  bare.frames.resize(2);
  bare.frames[1].time_s = 0.1;
  JobContext context;
  options.path = f.dir + "/bare_arkit.csv";
  EXPECT_THROW(WriteExport(ExportKind::kArkitCsv, bare, s.face().model.get(), {}, options, context), Error);
  EXPECT_FALSE(fs::exists(options.path));
}

TEST(TakeProcessing, PhysicalModeKeepsEachSimulatedSkinOnDiskAndExportsIt) {
  const Fixture f = MakeTake("take_processing_physical", 4);
  Session s;
  MapTake(s, f.csv);
  s.SetDeformMode(perform::DeformMode::kPhysical);
  ProcessOptions process;
  process.simulate_tissue = true;
  ASSERT_TRUE(s.Wait(s.ProcessTake(process)));
  const PerformanceRecording& rec = *s.recording().recording;
  ASSERT_NE(rec.skins, nullptr);
  const size_t vertices = s.face().model->rest().positions_mm.size();
  EXPECT_EQ(rec.skins->frame_count(), 4);
  EXPECT_EQ(rec.skins->bytes(), 4 * vertices * 12);  // on disk, not in the recording
  std::vector<Eigen::Vector3f> skin(vertices);
  for (int k = 0; k < rec.frame_count(); ++k) {
    EXPECT_EQ(rec.frames[k].skin_frame, k);
    rec.skins->Read(k, skin.data()->data());
    ASSERT_TRUE(skin[0].allFinite());
  }
  // The glb's last frame is that skin (within the compact basis' tolerance).
  ExportOptions options;
  options.path = f.dir + "/physical.glb";
  ASSERT_TRUE(s.Wait(s.Export(ExportKind::kGlb, options)));
  const std::vector<Eigen::Vector3f> played = io::ReadAnimatedGlb(options.path).PositionsAt(rec.frames[3].time_s);
  ASSERT_EQ(played.size(), vertices);
  double worst_mm = 0;
  for (size_t v = 0; v < vertices; ++v)
    worst_mm = std::max(worst_mm, static_cast<double>((played[v] - skin[v]).norm()));
  EXPECT_LT(worst_mm, 0.06);
}

TEST(TakeProcessing, CorrespondencesFromAFileGoOntoTheMarkersByName) {
  const Fixture f = MakeTake("take_processing_pairs");
  Session s;
  MapTake(s, f.csv);
  const perform::Correspondences suggested = s.mapping().correspondences;
  // The file lists the markers in reverse order, one of them unknown to the take.
  std::vector<std::string> names(suggested.marker_names().rbegin(), suggested.marker_names().rend());
  names.push_back("no_such_marker");
  perform::Correspondences file(names);
  for (size_t i = 0; i + 1 < names.size(); ++i)
    file.Set(static_cast<int>(i), *suggested.VertexOf(suggested.marker_count() - 1 - static_cast<int>(i)));
  file.Set(static_cast<int>(names.size()) - 1, 5);
  ASSERT_TRUE(s.UseCorrespondences(file, "pairs.json").ok);
  EXPECT_EQ(s.mapping().correspondences.AssignedCount(), 12);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(s.mapping().correspondences.VertexOf(i), suggested.VertexOf(i));
  EXPECT_EQ(s.mapping().CountIn(PairState::kAccepted), 12);
  EXPECT_FALSE(s.mapping().rbf.has_value());  // the pairs changed: fit again
  // None of the file's markers among the take's: refused with the file's name, the pairs stay.
  perform::Correspondences other(std::vector<std::string>{"a", "b"});
  other.Set(0, 1);
  const Status refused = s.UseCorrespondences(other, "other.json");
  EXPECT_FALSE(refused.ok);
  EXPECT_NE(refused.message.find("other.json"), std::string::npos) << refused.message;
  EXPECT_EQ(s.mapping().correspondences.AssignedCount(), 12);
}

TEST(TakeProcessing, TheMappingLayoutIsKeptAndABadOneRefused) {
  const Fixture f = MakeTake("take_processing_layout");
  Session s;
  MapTake(s, f.csv);
  std::ofstream(f.dir + "/bad.json") << "{\"markers\": 3}";
  const Status bad = s.UseMappingLayout(f.dir + "/bad.json");
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.message.find("bad.json"), std::string::npos) << bad.message;
  EXPECT_EQ(s.mapping().layout, nullptr);
  MarkerLayout mine = LoadDefaultTrackingLayout();
  mine.name = "mine";
  std::ofstream(f.dir + "/mine.json") << MarkerLayoutToJson(mine).dump(1);
  ASSERT_TRUE(s.UseMappingLayout(f.dir + "/mine.json").ok);
  ASSERT_TRUE(s.Wait(s.Suggest()));  // the same places: the same pairs
  EXPECT_EQ(s.mapping().correspondences.AssignedCount(), 12);
  ASSERT_TRUE(s.SaveSetup(f.dir + "/setup.json").ok);
  EXPECT_EQ(perform::LoadSetup(f.dir + "/setup.json").marker_layout["name"], "mine");
}

TEST(TakeProcessing, ASetupGoesOntoLoadedMarkers) {
  const Fixture f = MakeTake("take_processing_setup");
  Session a;
  MapTake(a, f.csv);
  perform::IkOptions ik;
  ik.solver = perform::IkSolverKind::kJacobianTranspose;
  ik.max_iterations = 77;
  a.SetIkOptions(ik);
  perform::CorrectiveOptions none;
  none.kind = perform::CorrectiveKind::kNone;
  a.SetCorrective(none);
  ASSERT_TRUE(a.SaveSetup(f.dir + "/setup.json").ok);
  // Before any markers: nothing to lay the setup onto.
  Session empty;
  const JobHandle refused = empty.LoadSetup(f.dir + "/setup.json", {true});
  EXPECT_FALSE(empty.Wait(refused));
  EXPECT_NE(refused.message().find("markers"), std::string::npos) << refused.message();
  // After the take: its markers stay, the setup's pairs, RBF, IK options and face come with it.
  Session b;
  ASSERT_TRUE(b.Wait(b.LoadTake(f.csv)));
  ASSERT_TRUE(b.Wait(b.LoadSetup(f.dir + "/setup.json", {true})));
  EXPECT_EQ(b.mapping().names, a.mapping().names);
  EXPECT_TRUE(b.mapping().Ready());
  EXPECT_EQ(b.ik().solver, perform::IkSolverKind::kJacobianTranspose);
  EXPECT_EQ(b.ik().options.max_iterations, 77);
  EXPECT_EQ(b.ik().corrective.kind, perform::CorrectiveKind::kNone);
  ASSERT_TRUE(b.face().model);
  EXPECT_EQ(b.face().rest.VertexCount(), a.face().rest.VertexCount());
  // A setup without pairs is fine onto loaded markers (Suggest comes next).
  perform::SetupFile bare;
  perform::SaveSetup(bare, f.dir + "/bare.json");
  Session c;
  ASSERT_TRUE(c.Wait(c.LoadTake(f.csv)));
  ASSERT_TRUE(c.Wait(c.LoadSetup(f.dir + "/bare.json", {true})));
  EXPECT_EQ(c.mapping().correspondences.AssignedCount(), 0);
  ASSERT_TRUE(c.Wait(c.Suggest()));
  EXPECT_EQ(c.mapping().correspondences.AssignedCount(), 12);
}

}  // namespace
}  // namespace facecap::session
