#include "app/studio/studio.h"

#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "app/command.h"
#include "app/studio/gl.h"
#include "app/studio/studio_state.h"
#include "facecap/core/assets.h"
#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/session/startup_script.h"

namespace facecap::app {
namespace {

Studio* g_studio = nullptr;  // for GLFW's C callbacks

void OnDrop(GLFWwindow*, int count, const char** paths) {
  if (g_studio && count > 0) SubmitLoadMesh(*g_studio, paths[0]);
}

void OnGlfwError(int code, const char* description) {
  std::fprintf(stderr, "facecap: GLFW error %d: %s\n", code, description);
}

void ApplyStyle() {
  ImGui::StyleColorsDark();
  ImGuiStyle& s = ImGui::GetStyle();
  s.WindowRounding = 0.f;
  s.FrameRounding = 3.f;
  s.GrabRounding = 3.f;
  s.WindowBorderSize = 1.f;
  s.FramePadding = ImVec2(6, 4);
  s.ItemSpacing = ImVec2(8, 6);
  ImVec4* c = s.Colors;
  c[ImGuiCol_WindowBg] = ImVec4(0.11f, 0.12f, 0.14f, 1.f);
  c[ImGuiCol_ChildBg] = ImVec4(0.09f, 0.10f, 0.11f, 1.f);
  c[ImGuiCol_Header] = ImVec4(0.26f, 0.36f, 0.52f, 0.8f);
  c[ImGuiCol_HeaderHovered] = ImVec4(0.30f, 0.42f, 0.60f, 0.9f);
  c[ImGuiCol_Button] = ImVec4(0.22f, 0.30f, 0.42f, 1.f);
  c[ImGuiCol_ButtonHovered] = ImVec4(0.28f, 0.40f, 0.56f, 1.f);
  c[ImGuiCol_TitleBgActive] = ImVec4(0.16f, 0.22f, 0.32f, 1.f);
}

// Reads the window's back buffer and writes it as a PNG. Returns false with a message on failure.
bool WriteScreenshot(int width, int height, const std::string& path, std::string* error) {
  cv::Mat rgba(height, width, CV_8UC4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  cv::Mat bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  cv::flip(bgr, bgr, 0);
  // Encoded in memory, then written atomically (issue 15): a full disk leaves any previous file.
  const std::string extension = std::filesystem::path(path).extension().string();
  std::vector<uchar> bytes;
  try {
    if (extension.empty() || !cv::imencode(extension, bgr, bytes)) {
      *error = path + ": cannot encode the screenshot (use a .png, .bmp or .jpg name)";
      return false;
    }
    WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
    return true;
  } catch (const cv::Exception& e) {
    *error = path + ": cannot encode the screenshot as '" + extension + "': " + e.what();
  } catch (const Error& e) {
    *error = std::string("cannot write the screenshot: ") + e.what();
  }
  return false;
}

// The start-up options as the session's script; the views' fields show the same values.
session::StartupOptions ScriptOptions(const StudioOptions& options, Studio* studio) {
  session::StartupOptions o;
  o.mesh_path = options.mesh_path;
  o.expression = options.expression;
  if (!options.source_spec.empty()) {
    SourceRequest request = session::ParseSourceRequest(options.source_spec);
    if (options.calibrate_demo) {  // brisker poses so the demo reaches its results quickly
      request.target_hold_frames = 8;
      request.target_move_frames = 3;
    }
    studio->capture.request = request;
    o.source = request;
  }
  o.markers = options.markers;
  if (options.markers != "synth" && options.markers != "live") studio->map.take_path_field = options.markers;
  o.setup_path = options.setup_path;
  if (!options.setup_path.empty()) studio->map.setup_path_field = options.setup_path;
  o.fit_actor = options.fit_actor;
  o.perform_frame = options.perform_frame;
  o.perform_run = options.perform_run;
  if (!options.stream_url.empty()) {
    const stream::OscUrl url = stream::ParseOscUrl(options.stream_url);
    const auto format = stream::ParseStreamFormat(options.stream_format);
    if (!format) throw Error("--stream-format must be vmc or facecap, got '" + options.stream_format + "'");
    session::StreamRequest request;
    request.host = url.host;
    request.port = url.port;
    request.format = *format;
    o.stream = request;
    std::snprintf(studio->perform.stream_host, sizeof(studio->perform.stream_host), "%s", url.host.c_str());
    studio->perform.stream_port = url.port;
    studio->perform.stream_format = *format;
  }
  if (!options.export_folder.empty()) {
    studio->export_step.options.folder = options.export_folder;
    o.export_all = studio->export_step.options;
  }
  return o;
}

}  // namespace

StudioOptions ParseStudioOptions(const std::vector<std::string>& args) {
  StudioOptions o;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw Error(a + " needs a value");
      return args[++i];
    };
    if (a == "--mesh")
      o.mesh_path = value();
    else if (a == "--screenshot")
      o.screenshot_path = value();
    else if (a == "--step")
      o.step = value();
    else if (a == "--track-mask") {
      o.track_mask = value();
      if (o.track_mask != "off" && o.track_mask != "overlay" && o.track_mask != "only")
        throw Error("--track-mask expects off, overlay or only, got '" + o.track_mask + "'");
    } else if (a == "--expression")
      o.expression = value();
    else if (a == "--markers")
      o.markers = value();
    else if (a == "--setup")
      o.setup_path = value();
    else if (a == "--export")
      o.export_folder = value();
    else if (a == "--perform-run")
      o.perform_run = true;
    else if (a == "--fit-actor")
      o.fit_actor = true;
    else if (a == "--stream")
      o.stream_url = value();
    else if (a == "--stream-format")
      o.stream_format = value();
    else if (a == "--perform-frame") {
      o.perform_frame = ParseIntOption(a, value(), 0, std::numeric_limits<int>::max());
    } else if (a == "--source") {
      o.source_spec = value();
      session::ParseSourceRequest(o.source_spec);  // a bad spec is refused before a window opens
    } else if (a == "--calibrate-demo")
      o.calibrate_demo = true;
    else if (a == "--seconds" || a == "--min-seconds") {
      o.min_seconds = ParseDoubleOption(a, value(), 0.0, 600.0);
    } else if (a == "--frames") {
      o.frames = ParseIntOption(a, value(), 1, 1000000);
    } else if (a == "--size") {
      const std::string v = value();
      const size_t x = v.find('x');
      if (x == std::string::npos) throw Error("--size expects WxH (e.g. 1600x900), got '" + v + "'");
      o.width_px = ParseIntOption("--size (width)", v.substr(0, x), 320, 16384);
      o.height_px = ParseIntOption("--size (height)", v.substr(x + 1), 240, 16384);
    } else {
      throw Error("unknown studio option '" + a + "' (facecap --help)");
    }
  }
  return o;
}

int RunStudio(const StudioOptions& options) {
  glfwSetErrorCallback(OnGlfwError);
  if (!glfwInit()) {
    std::fprintf(stderr,
                 "facecap: cannot open a window (no display?). On a headless machine run the "
                 "studio under xvfb-run, or use the command-line tools (facecap --help).\n");
    return 1;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GL_TRUE);
  const bool screenshot = !options.screenshot_path.empty();
  if (screenshot) glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
  GLFWwindow* window = glfwCreateWindow(options.width_px, options.height_px, "facecap studio", nullptr, nullptr);
  if (!window) {
    std::fprintf(stderr, "facecap: cannot create an OpenGL 3.3 window (driver too old?)\n");
    glfwTerminate();
    return 1;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(screenshot ? 0 : 1);

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // the layout is fixed; nothing to remember
  ApplyStyle();
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");

  auto studio = std::make_unique<Studio>();
  g_studio = studio.get();
  glfwSetDropCallback(window, OnDrop);
  studio->recent.Load();
  for (int s = 0; s < kStepCount; ++s)
    if (options.step == kStepNames[s]) studio->step = static_cast<Step>(s);
  if (options.track_mask == "overlay") studio->track.mask = TrackMaskMode::kOverlay;
  if (options.track_mask == "only") studio->track.mask = TrackMaskMode::kMaskOnly;
  studio->calibrate.demo = options.calibrate_demo;

  std::string error;
  studio->mesh_renderer = std::make_unique<MeshRenderer>();
  studio->overlay = std::make_unique<OverlayRenderer>();
  studio->viewport_target = std::make_unique<Framebuffer>();
  const std::string shader_dir = ShaderDirectory();
  studio->renderer_ok = studio->mesh_renderer->Init(shader_dir, &error) && studio->overlay->Init(shader_dir, &error);
  if (!studio->renderer_ok) studio->log.Error("the 3D viewport is off: " + error);

  // The start-up options as a script of session operations; the views show what they leave.
  session::StartupScript script;
  try {
    script = session::MakeStartupScript(ScriptOptions(options, studio.get()));
  } catch (const std::exception& e) {
    studio->log.Error(e.what());
    script = session::MakeStartupScript({});
  }
  const double start_time_s = glfwGetTime();
  double settled_time_s = -1;  // when the start-up script settled: --seconds counts from there

  int exit_code = 0;
  int frame = 0, settled_frames = 0;
  bool quit = false;
  while (!glfwWindowShouldClose(window) && !quit) {
    glfwPollEvents();
    studio->session.Poll();
    script.Poll(studio->session);
    PumpPreviewFrames(*studio);
    studio->stereo_hooks = {};
    studio->viewport_hooks = {};
    TickSteps(*studio);
    settled_frames = script.Settled() ? settled_frames + 1 : 0;
    if (settled_frames == 1 && settled_time_s < 0) settled_time_s = glfwGetTime();
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();

    int w = 0, h = 0;
    glfwGetFramebufferSize(window, &w, &h);
    DrawMenuBar(*studio, &quit);
    const float top = ImGui::GetFrameHeight();
    const float left_w = 340.f, bottom_h = 170.f;
    // The workflow column first: the active step sets this frame's hooks for the views.
    DrawWorkflowColumn(*studio, 0, top, left_w, h - top);
    const float centre_w = w - left_w, centre_h = h - top - bottom_h;
    switch (CentralViewFor(studio->step)) {
      case CentralView::kViewport: DrawViewport(*studio, left_w, top, centre_w, centre_h); break;
      case CentralView::kCameras: DrawStereoView(*studio, left_w, top, centre_w, centre_h); break;
      case CentralView::kCamerasAndViewport:
        DrawStereoView(*studio, left_w, top, centre_w, centre_h * 0.5f);
        DrawViewport(*studio, left_w, top + centre_h * 0.5f, centre_w, centre_h * 0.5f);
        break;
    }
    DrawLogStrip(*studio, left_w, h - bottom_h, w - left_w, bottom_h);
    if (!screenshot) DrawErrorModal(*studio);

    ImGui::Render();
    Framebuffer::BindDefault();
    glViewport(0, 0, w, h);
    glClearColor(0.08f, 0.08f, 0.09f, 1.f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    ++frame;
    // A screenshot waits for --seconds after the start-up script settled (at most 180 s for it to
    // settle), and with --calibrate-demo for the solve too (at most 180 s), so a loaded machine gets
    // the same picture, only later.
    const double now_s = glfwGetTime();
    const double elapsed_s = settled_time_s >= 0            ? now_s - settled_time_s
                             : now_s - start_time_s > 180.0 ? now_s - start_time_s
                                                            : 0.0;
    const bool demo_pending = options.calibrate_demo && !studio->calibrate.result && elapsed_s < 180.0;
    const bool waited = elapsed_s >= options.min_seconds && !demo_pending;
    if (screenshot && !waited) std::this_thread::sleep_for(std::chrono::milliseconds(10));  // let workers run
    // The picture waits for the start-up script (a few frames more to draw what it left).
    if (screenshot && frame >= options.frames && waited && (settled_frames >= 3 || frame >= options.frames + 3000)) {
      if (WriteScreenshot(w, h, options.screenshot_path, &error)) {
        std::printf("facecap: screenshot written to %s (%dx%d)\n", options.screenshot_path.c_str(), w, h);
      } else {
        std::fprintf(stderr, "facecap: error: %s\n", error.c_str());
        exit_code = 1;
      }
      quit = true;
    }
    glfwSwapBuffers(window);
  }

  studio.reset();  // cancels running jobs; GL objects go before the context
  g_studio = nullptr;
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  return exit_code;
}

}  // namespace facecap::app
