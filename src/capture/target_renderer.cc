#include "facecap/capture/target_renderer.h"

#include <Eigen/LU>
#include <cmath>
#include <memory>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "facecap/core/error.h"

namespace facecap::capture {
namespace {

// Undistorted normalised coordinates on a lattice of pixel positions u = -0.5 + k * step, shared
// by consecutive renders through the same camera. Between lattice nodes the (smooth) distortion is
// interpolated bilinearly: for webcam distortions the error is < 1e-3 px at step 2.
struct UndistortLattice {
  CameraIntrinsics camera;
  double step = 2.0;
  int nu = 0, nv = 0;
  std::vector<Eigen::Vector2d> normalised;  // nv x nu, row-major

  Eigen::Vector2d At(double u, double v) const {
    double fu = (u + 0.5) / step, fv = (v + 0.5) / step;
    int iu = std::min(std::max(static_cast<int>(fu), 0), nu - 2);
    int iv = std::min(std::max(static_cast<int>(fv), 0), nv - 2);
    const double a = fu - iu, b = fv - iv;
    const Eigen::Vector2d& p00 = normalised[iv * nu + iu];
    const Eigen::Vector2d& p10 = normalised[iv * nu + iu + 1];
    const Eigen::Vector2d& p01 = normalised[(iv + 1) * nu + iu];
    const Eigen::Vector2d& p11 = normalised[(iv + 1) * nu + iu + 1];
    return (1 - b) * ((1 - a) * p00 + a * p10) + b * ((1 - a) * p01 + a * p11);
  }
};

bool SameCamera(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.width_px == b.width_px && a.height_px == b.height_px && a.fx_px == b.fx_px && a.fy_px == b.fy_px &&
         a.cx_px == b.cx_px && a.cy_px == b.cy_px && a.dist == b.dist;
}

std::shared_ptr<const UndistortLattice> LatticeFor(const CameraIntrinsics& camera) {
  static std::mutex mutex;
  static std::vector<std::shared_ptr<const UndistortLattice>> cache;  // a few recent cameras
  {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& l : cache)
      if (SameCamera(l->camera, camera)) return l;
  }
  auto lattice = std::make_shared<UndistortLattice>();
  lattice->camera = camera;
  const bool distorted = camera.dist != std::array<double, 5>{0, 0, 0, 0, 0};
  lattice->step = distorted ? 2.0 : 64.0;  // without distortion the map is affine: exact anyway
  lattice->nu = static_cast<int>(std::ceil(camera.width_px / lattice->step)) + 2;
  lattice->nv = static_cast<int>(std::ceil(camera.height_px / lattice->step)) + 2;
  lattice->normalised.resize(static_cast<size_t>(lattice->nu) * lattice->nv);
  for (int j = 0; j < lattice->nv; ++j)
    for (int i = 0; i < lattice->nu; ++i) {
      const Eigen::Vector2d px(-0.5 + i * lattice->step, -0.5 + j * lattice->step);
      lattice->normalised[j * lattice->nu + i] =
          distorted ? camera.UndistortToNormalised(px)
                    : Eigen::Vector2d((px.x() - camera.cx_px) / camera.fx_px, (px.y() - camera.cy_px) / camera.fy_px);
    }
  std::lock_guard<std::mutex> lock(mutex);
  cache.insert(cache.begin(), lattice);
  if (cache.size() > 4) cache.pop_back();
  return lattice;
}

// Mean reflectance and hit count of an n x n grid of samples over pixel (u, v)'s area
// [u - 0.5, u + 0.5] x [v - 0.5, v + 0.5] (pixel centres at integer coordinates, OpenCV's convention).
struct PixelSamples {
  double sum = 0;
  int hits = 0;
  float min_value = 2, max_value = -2;
};

PixelSamples SamplePixel(const PlanarTarget& target, const UndistortLattice& lattice, const Eigen::Matrix3d& Hinv,
                         int u, int v, int n) {
  PixelSamples p;
  for (int j = 0; j < n; ++j) {
    const double sv = v - 0.5 + (j + 0.5) / n;
    for (int i = 0; i < n; ++i) {
      const double su = u - 0.5 + (i + 0.5) / n;
      const Eigen::Vector2d nrm = lattice.At(su, sv);
      const Eigen::Vector3d q = Hinv * Eigen::Vector3d(nrm.x(), nrm.y(), 1.0);
      float value = -1;
      if (q.z() > 1e-12) value = target.IntensityAt(q.x() / q.z(), q.y() / q.z());
      p.min_value = std::min(p.min_value, value);
      p.max_value = std::max(p.max_value, value);
      if (value < 0) continue;
      p.sum += value;
      ++p.hits;
    }
  }
  return p;
}

// Samples one image: per pixel, the mean reflectance over s x s samples and the fraction of
// samples that hit the sheet. Pixels whose s x s samples disagree (an ink edge or the sheet's
// border crosses them) are sampled again at edge_s x edge_s: a regular s x s grid quantises an
// edge's position to 1/s px, a structured corner error (0.03 px RMS at s = 4) that calibration
// would otherwise read as lens parameters.
void SampleTarget(const PlanarTarget& target, const CameraIntrinsics& camera, const Rigid3d& camera_from_target, int s,
                  int edge_s, cv::Mat1f* reflectance, cv::Mat1f* coverage) {
  const auto lattice = LatticeFor(camera);
  // Plane z_t = 0 maps to normalised coordinates by H = [r1 r2 t]; its inverse takes a viewing ray
  // (x, y, 1) to (a, b, 1) / depth, positive in front of the camera.
  Eigen::Matrix3d H;
  H.col(0) = camera_from_target.R.col(0);
  H.col(1) = camera_from_target.R.col(1);
  H.col(2) = camera_from_target.t_mm;
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(H);
  const int w = camera.width_px, h = camera.height_px;
  *reflectance = cv::Mat1f(h, w, 0.0f);
  *coverage = cv::Mat1f(h, w, 0.0f);
  if (!lu.isInvertible()) return;  // the plane passes through the optical centre: seen edge-on
  const Eigen::Matrix3d Hinv = lu.inverse();
  // Pass 1: s x s per pixel, and each pixel's sample range.
  cv::Mat2f range(h, w);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const PixelSamples p = SamplePixel(target, *lattice, Hinv, u, v, s);
      (*coverage)(v, u) = static_cast<float>(p.hits / static_cast<double>(s * s));
      (*reflectance)(v, u) = p.hits > 0 ? static_cast<float>(p.sum / p.hits) : 0.0f;
      range(v, u) = cv::Vec2f(p.min_value, p.max_value);
    }
  if (edge_s <= s) return;
  // Pass 2: an edge crosses a pixel whose samples disagree, or one whose neighbour saw something
  // else (the edge passed between the samples).
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const cv::Vec2f r = range(v, u);
      bool edge = r[0] != r[1];
      for (int dv = -1; dv <= 1 && !edge; ++dv)
        for (int du = -1; du <= 1 && !edge; ++du) {
          const int uu = u + du, vv = v + dv;
          if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
          edge = range(vv, uu) != r;
        }
      if (!edge) continue;
      const PixelSamples p = SamplePixel(target, *lattice, Hinv, u, v, edge_s);
      (*coverage)(v, u) = static_cast<float>(p.hits / static_cast<double>(edge_s * edge_s));
      (*reflectance)(v, u) = p.hits > 0 ? static_cast<float>(p.sum / p.hits) : 0.0f;
    }
}

void BlurAndNoise(cv::Mat1f& grey, const TargetRenderOptions& options) {
  if (options.blur_sigma_px > 0)
    cv::GaussianBlur(grey, grey, cv::Size(0, 0), options.blur_sigma_px, options.blur_sigma_px, cv::BORDER_REPLICATE);
  if (options.noise_sigma > 0) {
    std::mt19937_64 rng(options.noise_seed);
    std::normal_distribution<float> noise(0.0f, static_cast<float>(options.noise_sigma));
    for (int v = 0; v < grey.rows; ++v) {
      float* row = grey.ptr<float>(v);
      for (int u = 0; u < grey.cols; ++u) row[u] += noise(rng);
    }
  }
}

void CheckCamera(const CameraIntrinsics& camera) {
  if (!camera.IsValid())
    throw Error("RenderTarget: camera intrinsics are invalid (image size and focal lengths must be positive)");
  if (camera.width_px > 20000 || camera.height_px > 20000) throw Error("RenderTarget: image larger than 20000 px");
}

}  // namespace

void TargetRenderOptions::Check() const {
  if (supersample < 1 || supersample > 16)
    throw Error("TargetRenderOptions: supersample must be 1..16, got " + std::to_string(supersample));
  if (edge_supersample < 1 || edge_supersample > 32)
    throw Error("TargetRenderOptions: edge_supersample must be 1..32, got " + std::to_string(edge_supersample));
  auto grey = [](double g) { return std::isfinite(g) && g >= 0 && g <= 255; };
  if (!grey(ink_level) || !grey(paper_level) || !grey(background_level))
    throw Error("TargetRenderOptions: ink, paper and background levels must be in 0..255");
  if (!(blur_sigma_px >= 0) || blur_sigma_px > 50) throw Error("TargetRenderOptions: blur_sigma_px must be in [0, 50]");
  if (!(noise_sigma >= 0) || noise_sigma > 255) throw Error("TargetRenderOptions: noise_sigma must be in [0, 255]");
}

cv::Mat RenderTarget(const PlanarTarget& target, const CameraIntrinsics& camera, const Rigid3d& camera_from_target,
                     const TargetRenderOptions& options) {
  options.Check();
  CheckCamera(camera);
  cv::Mat1f reflectance, coverage;
  SampleTarget(target, camera, camera_from_target, options.supersample, options.edge_supersample, &reflectance,
               &coverage);
  cv::Mat1f grey(camera.height_px, camera.width_px);
  const float ink = static_cast<float>(options.ink_level);
  const float span = static_cast<float>(options.paper_level - options.ink_level);
  const float bg = static_cast<float>(options.background_level);
  for (int v = 0; v < grey.rows; ++v)
    for (int u = 0; u < grey.cols; ++u) {
      const float c = coverage(v, u);
      grey(v, u) = c * (ink + span * reflectance(v, u)) + (1 - c) * bg;
    }
  BlurAndNoise(grey, options);
  cv::Mat out;
  grey.convertTo(out, CV_8U);  // rounds and saturates
  if (options.colour) cv::cvtColor(out, out, cv::COLOR_GRAY2BGR);
  return out;
}

void RenderTargetInto(const PlanarTarget& target, const CameraIntrinsics& camera, const Rigid3d& camera_from_target,
                      cv::Mat& image, const TargetRenderOptions& options) {
  options.Check();
  CheckCamera(camera);
  if (image.rows != camera.height_px || image.cols != camera.width_px)
    throw Error("RenderTargetInto: image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                ", camera is " + std::to_string(camera.width_px) + "x" + std::to_string(camera.height_px));
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3)
    throw Error("RenderTargetInto: image must be CV_8UC1 or CV_8UC3");
  cv::Mat1f reflectance, coverage;
  SampleTarget(target, camera, camera_from_target, options.supersample, options.edge_supersample, &reflectance,
               &coverage);
  const int channels = image.channels();
  cv::Mat canvas;
  image.convertTo(canvas, CV_MAKETYPE(CV_32F, channels));
  const float ink = static_cast<float>(options.ink_level);
  const float span = static_cast<float>(options.paper_level - options.ink_level);
  for (int v = 0; v < canvas.rows; ++v) {
    float* row = canvas.ptr<float>(v);
    for (int u = 0; u < canvas.cols; ++u) {
      const float c = coverage(v, u);
      if (c <= 0) continue;
      const float target_grey = ink + span * reflectance(v, u);
      for (int k = 0; k < channels; ++k) row[u * channels + k] = c * target_grey + (1 - c) * row[u * channels + k];
    }
  }
  if (options.blur_sigma_px > 0 || options.noise_sigma > 0) {
    std::vector<cv::Mat> planes;
    cv::split(canvas, planes);
    for (size_t k = 0; k < planes.size(); ++k) {
      cv::Mat1f plane = planes[k];
      TargetRenderOptions per_plane = options;
      per_plane.noise_seed = options.noise_seed + k;
      BlurAndNoise(plane, per_plane);
      planes[k] = plane;
    }
    cv::merge(planes, canvas);
  }
  canvas.convertTo(image, CV_MAKETYPE(CV_8U, channels));
}

}  // namespace facecap::capture
