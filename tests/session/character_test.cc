// Session::LoadCharacter (issue 13): a character with its own ARKit-named blendshapes (baked from the
// default face's muscles) opened as the face; the run solves its weights every frame, the face shown
// is its blended mesh, the stream carries the weights under its own names, the .glb export writes
// its own targets with the animated weights, and the setup file records it as the character.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "facecap/io/character_glb.h"
#include "facecap/io/gltf_export.h"
#include "facecap/perform/face_loading.h"
#include "facecap/session/session.h"

namespace facecap::session {
namespace {

namespace fs = std::filesystem;

std::string Dir() {
  const fs::path d = fs::path(FACECAP_TEST_TMP) / "session_character";
  fs::create_directories(d);
  return d.string();
}

// The default face's muscles baked into ARKit-named shapes, written as a character .glb.
const perform::Character& Baked() {
  static const perform::Character c = [] {
    const auto model = perform::LoadFaceModel();
    return perform::BakeArkitCharacter(*model);
  }();
  return c;
}

std::string BakedGlb() {
  const std::string path = Dir() + "/baked.glb";
  if (!fs::exists(path)) {
    io::CharacterAnimation still;
    still.times_s = {0.0};
    still.weights = {std::vector<double>(Baked().target_names.size(), 0.0)};
    io::ExportCharacterGlb(Baked(), still, path);
  }
  return path;
}

int ReceiverSocket(int* port) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  socklen_t len = sizeof(a);
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  *port = ntohs(a.sin_port);
  fcntl(fd, F_SETFL, O_NONBLOCK);
  return fd;
}

void Map(Session& s) {
  ASSERT_TRUE(s.Wait(s.LoadTake("synth")));
  ASSERT_TRUE(s.Wait(s.Suggest()));
  s.AcceptAllPairs();
  ASSERT_TRUE(s.FitRbf().converged);
}

TEST(SessionCharacter, ACharactersOwnShapesAreSolvedShownStreamedAndExported) {
  Session s;
  ASSERT_TRUE(s.Wait(s.LoadCharacter(BakedGlb())));
  ASSERT_TRUE(s.character().loaded());
  const perform::Character& c = *s.character().character;
  EXPECT_EQ(c.target_names, Baked().target_names);
  ASSERT_TRUE(s.face().model);  // the default rig carried onto the character's neutral
  EXPECT_EQ(s.face().rest.VertexCount(), static_cast<int>(Baked().neutral.positions_mm.size()));
  Map(s);

  int port = 0;
  const int fd = ReceiverSocket(&port);
  StreamRequest request;
  request.port = port;
  ASSERT_TRUE(s.StartStream(request).ok);
  RunOptions run;
  run.speed = 6.0;
  ASSERT_TRUE(s.StartRun(run).ok);
  std::vector<std::string> got;
  bool shown_blend = false;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (s.run().Active() && std::chrono::steady_clock::now() < give_up) {
    s.Poll();
    if (s.run().current && !s.pose().positions_mm.empty()) {
      // The face shown is the character's own blend of its weights.
      const auto want = c.PositionsFor(s.run().current->character_weights);
      double worst = 0;
      for (size_t i = 0; i < want.size(); ++i)
        worst = std::max(worst, double((want[i] - s.pose().positions_mm[i]).norm()));
      EXPECT_LT(worst, 1e-5);
      shown_blend = true;
    }
    char buf[65536];
    for (ssize_t n; (n = recv(fd, buf, sizeof(buf), 0)) > 0;) got.emplace_back(buf, static_cast<size_t>(n));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  char buf[65536];
  for (ssize_t n; (n = recv(fd, buf, sizeof(buf), 0)) > 0;) got.emplace_back(buf, static_cast<size_t>(n));
  close(fd);
  EXPECT_TRUE(shown_blend);

  const PerformanceRecording& rec = *s.recording().recording;
  ASSERT_GT(rec.frame_count(), 10);
  EXPECT_EQ(rec.character.get(), &c);
  double peak_smile = 0;
  const size_t smile =
      std::find(c.target_names.begin(), c.target_names.end(), "mouthSmileLeft") - c.target_names.begin();
  ASSERT_LT(smile, c.target_names.size());
  for (const RecordedFrame& f : rec.frames) {
    ASSERT_EQ(f.character_weights.size(), c.target_names.size());
    for (double w : f.character_weights) EXPECT_TRUE(w >= 0.0 && w <= 1.0);
    peak_smile = std::max(peak_smile, f.character_weights[smile]);
  }
  EXPECT_GT(peak_smile, 0.2);  // the synthetic take smiles
  // Streamed by the character's own names, one bundle per frame.
  EXPECT_EQ(static_cast<int>(got.size()), rec.frame_count());
  for (const std::string& d : got) {
    EXPECT_NE(d.find("/VMC/Ext/Blend/Val"), std::string::npos);
    EXPECT_NE(d.find(c.target_names.back()), std::string::npos);
  }
  s.StopStream();

  // Export: the character's own targets and one weight per target per frame.
  ExportOptions options;
  options.folder = Dir();
  options.base_name = "driven";
  ASSERT_TRUE(s.Wait(s.Export(ExportKind::kGlb, options)));
  const std::string glb = ExportPath(options, ExportKind::kGlb);
  EXPECT_EQ(io::LoadCharacterGlb(glb).target_names, c.target_names);
  const io::GlbAnimation g = io::ReadAnimatedGlb(glb);
  ASSERT_EQ(g.key_times_s.size(), static_cast<size_t>(rec.frame_count()));
  for (size_t k = 0; k < c.target_names.size(); ++k)
    EXPECT_NEAR(g.key_weights[5 * c.target_names.size() + k], rec.frames[5].character_weights[k], 1e-6);
  EXPECT_LT(fs::file_size(glb), fs::file_size(BakedGlb()) + 200u * rec.frame_count());

  // The setup records the character, and a new session opens it from there.
  const std::string setup = Dir() + "/setup.json";
  ASSERT_TRUE(s.SaveSetup(setup).ok);
  std::ifstream in(setup);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["mesh_path"], "");
  EXPECT_EQ(fs::path(j["character"]["path"].get<std::string>()).filename(), "baked.glb");
  Session again;
  ASSERT_TRUE(again.Wait(again.LoadSetup(setup)));
  ASSERT_TRUE(again.character().loaded());
  EXPECT_EQ(again.character().character->target_names, c.target_names);
  // The pairs come back; the RBF is fitted again on the (new) mesh, as after any mesh load.
  EXPECT_EQ(again.mapping().correspondences.AssignedCount(), s.mapping().correspondences.AssignedCount());
  EXPECT_TRUE(again.FitRbf().converged);
  EXPECT_TRUE(again.mapping().Ready());
}

TEST(SessionCharacter, BadCharactersFailWithTheReasonAndKeepTheFace) {
  Session s;
  ASSERT_TRUE(s.Wait(s.LoadMesh(DefaultFacePath())));
  const int revision = s.face().revision;
  // An OBJ with no shapes beside it is not a character.
  JobHandle h = s.LoadCharacter(DefaultFacePath());
  EXPECT_FALSE(s.Wait(h));
  EXPECT_NE(h.message().find("not a character"), std::string::npos) << h.message();
  // A .glb without morph targets.
  io::MeshAnimation bare;
  bare.rest_positions_mm = Baked().neutral.positions_mm;
  bare.triangles = Baked().neutral.triangles;
  bare.times_s = {0.0};
  bare.frames_mm = {bare.rest_positions_mm};
  const std::string path = Dir() + "/bare.glb";
  io::ExportCompactGlb(bare, path);
  h = s.LoadCharacter(path);
  EXPECT_FALSE(s.Wait(h));
  EXPECT_NE(h.message().find("no morph targets"), std::string::npos) << h.message();
  h = s.LoadCharacter(Dir() + "/missing.glb");
  EXPECT_FALSE(s.Wait(h));
  EXPECT_NE(h.message().find("missing.glb"), std::string::npos) << h.message();
  EXPECT_EQ(s.face().revision, revision);
  EXPECT_FALSE(s.character().loaded());
  ASSERT_TRUE(s.face().model);
  // Opening a plain mesh after a character drops the character.
  ASSERT_TRUE(s.Wait(s.LoadCharacter(BakedGlb())));
  EXPECT_TRUE(s.character().loaded());
  ASSERT_TRUE(s.Wait(s.LoadMesh(DefaultFacePath())));
  EXPECT_FALSE(s.character().loaded());
  EXPECT_TRUE(IsCharacterPath(BakedGlb()));
  EXPECT_FALSE(IsCharacterPath(DefaultFacePath()));
}

}  // namespace
}  // namespace facecap::session
