// The stereo preview: the latest left and right images side by side, with per-step 2D overlays
// (detections, labels, epipolar lines) and clicks mapped back to image pixels.
#pragma once

#include <imgui.h>

#include <Eigen/Core>
#include <functional>

#include "facecap/capture/stereo_frame.h"

namespace facecap::app {

struct Studio;

// Where an image is drawn on screen: image pixel (x, y) -> screen min + scale * (x, y).
struct ImagePlacement {
  ImVec2 min;
  float scale = 1.f;
  int width_px = 0, height_px = 0;
  ImVec2 ToScreen(const Eigen::Vector2d& px) const {
    return ImVec2(min.x + scale * static_cast<float>(px.x()), min.y + scale * static_cast<float>(px.y()));
  }
  Eigen::Vector2d ToImage(const ImVec2& screen) const {
    return Eigen::Vector2d((screen.x - min.x) / scale, (screen.y - min.y) / scale);
  }
  bool Contains(const ImVec2& screen) const {
    return screen.x >= min.x && screen.y >= min.y && screen.x < min.x + scale * width_px &&
           screen.y < min.y + scale * height_px;
  }
};

enum class View { kLeft = 0, kRight = 1 };

// Set by the active step each frame (or left empty): draws over an image, and takes a click on it.
struct StereoViewHooks {
  std::function<void(ImDrawList*, View, const ImagePlacement&)> overlay;
  std::function<void(View, const Eigen::Vector2d& pixel, int mouse_button)> clicked;
  std::function<void(View, const Eigen::Vector2d& pixel)> dragged;  // left button held and moving
};

// Draws the stereo pair in the rectangle; when there is no frame yet, a hint.
void DrawStereoView(Studio& studio, float x, float y, float width, float height);

}  // namespace facecap::app
