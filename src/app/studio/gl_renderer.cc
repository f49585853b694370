#include "app/studio/gl_renderer.h"

#include <cstdlib>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace facecap::app {
namespace {

bool ReadText(const std::string& path, std::string* text) {
  std::ifstream in(path);
  if (!in) return false;
  std::stringstream ss;
  ss << in.rdbuf();
  *text = ss.str();
  return true;
}

GLuint Compile(GLenum type, const std::string& path, std::string* error) {
  std::string source;
  if (!ReadText(path, &source)) {
    *error = "shader file missing: " + path + " (set FACECAP_SHADERS to the shaders/ folder)";
    return 0;
  }
  GLuint shader = glCreateShader(type);
  const char* src = source.c_str();
  glShaderSource(shader, 1, &src, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    *error = path + ": does not compile: " + log;
    glDeleteShader(shader);
    return 0;
  }
  return shader;
}

}  // namespace

ShaderProgram::~ShaderProgram() {
  if (program_) glDeleteProgram(program_);
}

bool ShaderProgram::Load(const std::string& dir, const std::string& name, std::string* error) {
  GLuint vs = Compile(GL_VERTEX_SHADER, dir + "/" + name + ".vert", error);
  if (!vs) return false;
  GLuint fs = Compile(GL_FRAGMENT_SHADER, dir + "/" + name + ".frag", error);
  if (!fs) {
    glDeleteShader(vs);
    return false;
  }
  GLuint program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(program, sizeof(log), nullptr, log);
    *error = dir + "/" + name + ": does not link: " + log;
    glDeleteProgram(program);
    return false;
  }
  if (program_) glDeleteProgram(program_);
  program_ = program;
  return true;
}

void ShaderProgram::Use() const { glUseProgram(program_); }
void ShaderProgram::SetMatrix(const char* u, const Eigen::Matrix4f& m) const {
  glUniformMatrix4fv(glGetUniformLocation(program_, u), 1, GL_FALSE, m.data());  // column-major
}
void ShaderProgram::SetVector(const char* u, const Eigen::Vector3f& v) const {
  glUniform3f(glGetUniformLocation(program_, u), v.x(), v.y(), v.z());
}
void ShaderProgram::SetFloat(const char* u, float v) const { glUniform1f(glGetUniformLocation(program_, u), v); }
void ShaderProgram::SetInt(const char* u, int v) const { glUniform1i(glGetUniformLocation(program_, u), v); }

MeshRenderer::~MeshRenderer() {
  GLuint buffers[] = {position_vbo_, normal_vbo_, tint_vbo_, ebo_};
  glDeleteBuffers(4, buffers);
  if (vao_) glDeleteVertexArrays(1, &vao_);
}

bool MeshRenderer::Init(const std::string& dir, std::string* error) {
  if (!shaded_.Load(dir, "mesh", error)) return false;
  if (!lines_.Load(dir, "overlay", error)) return false;
  glGenVertexArrays(1, &vao_);
  glGenBuffers(1, &position_vbo_);
  glGenBuffers(1, &normal_vbo_);
  glGenBuffers(1, &tint_vbo_);
  glGenBuffers(1, &ebo_);
  glBindVertexArray(vao_);
  auto attribute = [](GLuint vbo, GLuint location) {
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glEnableVertexAttribArray(location);
    glVertexAttribPointer(location, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
  };
  attribute(position_vbo_, 0);
  attribute(normal_vbo_, 1);
  attribute(tint_vbo_, 2);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_);
  glBindVertexArray(0);
  return true;
}

void MeshRenderer::SetMesh(const std::vector<Eigen::Vector3f>& positions, const std::vector<Eigen::Vector3f>& normals,
                           const std::vector<Eigen::Vector3i>& triangles) {
  vertex_count_ = positions.size();
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, position_vbo_);
  glBufferData(GL_ARRAY_BUFFER, positions.size() * 12, positions.data(), GL_DYNAMIC_DRAW);
  glBindBuffer(GL_ARRAY_BUFFER, normal_vbo_);
  glBufferData(GL_ARRAY_BUFFER, normals.size() * 12, normals.data(), GL_DYNAMIC_DRAW);
  SetTint(std::vector<Eigen::Vector3f>(positions.size(), Eigen::Vector3f::Zero()));
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, triangles.size() * 12, triangles.data(), GL_STATIC_DRAW);
  index_count_ = static_cast<GLsizei>(triangles.size() * 3);
  glBindVertexArray(0);
}

void MeshRenderer::UpdateGeometry(const std::vector<Eigen::Vector3f>& positions,
                                  const std::vector<Eigen::Vector3f>& normals) {
  if (positions.size() != vertex_count_ || normals.size() != vertex_count_) return;
  glBindBuffer(GL_ARRAY_BUFFER, position_vbo_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, positions.size() * 12, positions.data());
  glBindBuffer(GL_ARRAY_BUFFER, normal_vbo_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, normals.size() * 12, normals.data());
}

void MeshRenderer::SetTint(const std::vector<Eigen::Vector3f>& tint) {
  if (tint.size() != vertex_count_) return;
  glBindBuffer(GL_ARRAY_BUFFER, tint_vbo_);
  glBufferData(GL_ARRAY_BUFFER, tint.size() * 12, tint.data(), GL_DYNAMIC_DRAW);
}

void MeshRenderer::Draw(const Eigen::Matrix4f& view, const Eigen::Matrix4f& proj, bool wireframe) const {
  if (index_count_ == 0) return;
  glEnable(GL_DEPTH_TEST);
  glBindVertexArray(vao_);
  shaded_.Use();
  shaded_.SetMatrix("u_camera_from_mesh", view);
  shaded_.SetMatrix("u_clip_from_camera", proj);
  shaded_.SetVector("u_base_colour", Eigen::Vector3f(0.86f, 0.66f, 0.56f));
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(1.f, 1.f);
  glDrawElements(GL_TRIANGLES, index_count_, GL_UNSIGNED_INT, nullptr);
  glDisable(GL_POLYGON_OFFSET_FILL);
  if (wireframe) {
    // The same triangles as lines, in a constant dark colour (attribute 1 disabled = constant).
    lines_.Use();
    lines_.SetMatrix("u_camera_from_mesh", view);
    lines_.SetMatrix("u_clip_from_camera", proj);
    lines_.SetFloat("u_depth_bias", 0.f);
    lines_.SetInt("u_round_points", 0);
    glDisableVertexAttribArray(1);
    glDisableVertexAttribArray(2);
    glVertexAttrib4f(1, 0.25f, 0.18f, 0.16f, 1.f);
    glVertexAttrib1f(2, 1.f);
    glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
    glDrawElements(GL_TRIANGLES, index_count_, GL_UNSIGNED_INT, nullptr);
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    glEnableVertexAttribArray(1);
    glEnableVertexAttribArray(2);
  }
  glBindVertexArray(0);
}

OverlayRenderer::~OverlayRenderer() {
  if (vbo_) glDeleteBuffers(1, &vbo_);
  if (vao_) glDeleteVertexArrays(1, &vao_);
}

bool OverlayRenderer::Init(const std::string& dir, std::string* error) {
  if (!program_.Load(dir, "overlay", error)) return false;
  glGenVertexArrays(1, &vao_);
  glGenBuffers(1, &vbo_);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  const GLsizei stride = sizeof(Vertex);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(12));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(28));
  glBindVertexArray(0);
  return true;
}

void OverlayRenderer::Clear() {
  lines_.clear();
  points_.clear();
}

void OverlayRenderer::Line(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector4f& c) {
  lines_.push_back({a.x(), a.y(), a.z(), c[0], c[1], c[2], c[3], 1.f});
  lines_.push_back({b.x(), b.y(), b.z(), c[0], c[1], c[2], c[3], 1.f});
}

void OverlayRenderer::Point(const Eigen::Vector3f& p, const Eigen::Vector4f& c, float size) {
  points_.push_back({p.x(), p.y(), p.z(), c[0], c[1], c[2], c[3], size});
}

void OverlayRenderer::Draw(const Eigen::Matrix4f& view, const Eigen::Matrix4f& proj, bool depth_test) {
  if (lines_.empty() && points_.empty()) return;
  if (depth_test)
    glEnable(GL_DEPTH_TEST);
  else
    glDisable(GL_DEPTH_TEST);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glEnable(GL_PROGRAM_POINT_SIZE);
  program_.Use();
  program_.SetMatrix("u_camera_from_mesh", view);
  program_.SetMatrix("u_clip_from_camera", proj);
  program_.SetFloat("u_depth_bias", 0.002f);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  std::vector<Vertex> all(lines_);
  all.insert(all.end(), points_.begin(), points_.end());
  glBufferData(GL_ARRAY_BUFFER, all.size() * sizeof(Vertex), all.data(), GL_STREAM_DRAW);
  program_.SetInt("u_round_points", 0);
  glLineWidth(2.f);
  glDrawArrays(GL_LINES, 0, static_cast<GLsizei>(lines_.size()));
  program_.SetInt("u_round_points", 1);
  glDrawArrays(GL_POINTS, static_cast<GLint>(lines_.size()), static_cast<GLsizei>(points_.size()));
  glBindVertexArray(0);
  glDisable(GL_BLEND);
  glEnable(GL_DEPTH_TEST);
}

ImageTexture::~ImageTexture() {
  if (texture_) glDeleteTextures(1, &texture_);
}

void ImageTexture::Upload(const cv::Mat& image) {
  if (image.empty()) return;
  cv::Mat rgba;
  if (image.channels() == 1)
    cv::cvtColor(image, rgba, cv::COLOR_GRAY2RGBA);
  else if (image.channels() == 4)
    cv::cvtColor(image, rgba, cv::COLOR_BGRA2RGBA);
  else
    cv::cvtColor(image, rgba, cv::COLOR_BGR2RGBA);
  if (!texture_) glGenTextures(1, &texture_);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  if (rgba.cols != width_ || rgba.rows != height_) {
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, rgba.cols, rgba.rows, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    width_ = rgba.cols;
    height_ = rgba.rows;
  } else {
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, rgba.cols, rgba.rows, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  }
}

Framebuffer::~Framebuffer() {
  if (fbo_) glDeleteFramebuffers(1, &fbo_);
  if (colour_) glDeleteTextures(1, &colour_);
  if (depth_) glDeleteRenderbuffers(1, &depth_);
}

void Framebuffer::Resize(int w, int h) {
  w = w < 1 ? 1 : w;
  h = h < 1 ? 1 : h;
  if (w == width_ && h == height_ && fbo_) return;
  width_ = w;
  height_ = h;
  if (!fbo_) {
    glGenFramebuffers(1, &fbo_);
    glGenTextures(1, &colour_);
    glGenRenderbuffers(1, &depth_);
  }
  glBindTexture(GL_TEXTURE_2D, colour_);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, colour_, 0);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

void Framebuffer::Bind() const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, width_, height_);
}

void Framebuffer::BindDefault() { glBindFramebuffer(GL_FRAMEBUFFER, 0); }

}  // namespace facecap::app
