// The studio's OpenGL 3.3 drawing: shader programs loaded from shaders/ at run time, the face
// mesh, overlays (lines and points), and the offscreen framebuffer the viewport shows.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "app/studio/gl.h"
#include "facecap/core/assets.h"

namespace facecap::app {

class ShaderProgram {
 public:
  ~ShaderProgram();
  // Compiles NAME.vert + NAME.frag from `dir`. Returns false with a message naming the file and
  // the compiler's log when a file is missing or does not compile.
  bool Load(const std::string& dir, const std::string& name, std::string* error);
  void Use() const;
  void SetMatrix(const char* uniform, const Eigen::Matrix4f& m) const;
  void SetVector(const char* uniform, const Eigen::Vector3f& v) const;
  void SetFloat(const char* uniform, float v) const;
  void SetInt(const char* uniform, int v) const;
  bool IsLoaded() const { return program_ != 0; }

 private:
  GLuint program_ = 0;
};

class MeshRenderer {
 public:
  ~MeshRenderer();
  bool Init(const std::string& shader_dir, std::string* error);
  // Uploads a mesh; later frames may update positions/normals only (same vertex count).
  void SetMesh(const std::vector<Eigen::Vector3f>& positions_mm, const std::vector<Eigen::Vector3f>& normals,
               const std::vector<Eigen::Vector3i>& triangles);
  void UpdateGeometry(const std::vector<Eigen::Vector3f>& positions_mm, const std::vector<Eigen::Vector3f>& normals);
  // Per-vertex tint (0 = none), e.g. the vertices a hovered muscle moves.
  void SetTint(const std::vector<Eigen::Vector3f>& tint_rgb);
  void Draw(const Eigen::Matrix4f& camera_from_mesh, const Eigen::Matrix4f& clip_from_camera, bool wireframe) const;

 private:
  ShaderProgram shaded_, lines_;
  GLuint vao_ = 0, position_vbo_ = 0, normal_vbo_ = 0, tint_vbo_ = 0, ebo_ = 0;
  GLsizei index_count_ = 0;
  size_t vertex_count_ = 0;
};

// Immediate-style overlay: fill with lines and points each frame, then draw once.
class OverlayRenderer {
 public:
  ~OverlayRenderer();
  bool Init(const std::string& shader_dir, std::string* error);
  void Clear();
  void Line(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector4f& rgba);
  void Point(const Eigen::Vector3f& p, const Eigen::Vector4f& rgba, float size_px);
  // Draws with a small depth bias so overlays on the surface are not hidden by it.
  void Draw(const Eigen::Matrix4f& camera_from_mesh, const Eigen::Matrix4f& clip_from_camera, bool depth_test);

 private:
  struct Vertex {
    float x, y, z, r, g, b, a, size;
  };
  ShaderProgram program_;
  GLuint vao_ = 0, vbo_ = 0;
  std::vector<Vertex> lines_, points_;
};

// A camera image (BGR, grey or BGRA cv::Mat) as a GL texture, for ImGui::Image.
class ImageTexture {
 public:
  ~ImageTexture();
  void Upload(const cv::Mat& image);  // empty images are ignored
  GLuint Id() const { return texture_; }
  int Width() const { return width_; }
  int Height() const { return height_; }
  bool Empty() const { return width_ == 0; }

 private:
  GLuint texture_ = 0;
  int width_ = 0, height_ = 0;
};

// An offscreen colour + depth target, shown in the viewport window as an ImGui image.
class Framebuffer {
 public:
  ~Framebuffer();
  void Resize(int width_px, int height_px);
  void Bind() const;
  static void BindDefault();
  GLuint ColourTexture() const { return colour_; }
  int Width() const { return width_; }
  int Height() const { return height_; }

 private:
  GLuint fbo_ = 0, colour_ = 0, depth_ = 0;
  int width_ = 0, height_ = 0;
};

}  // namespace facecap::app
