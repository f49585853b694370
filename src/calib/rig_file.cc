#include "facecap/calib/rig_file.h"

#include <fstream>

#include <algorithm>
#include <cstdio>

#include <cmath>
#include <ctime>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "facecap/calib/rig_yaml_subset.h"
#include "facecap/core/error.h"
#include "facecap/core/file_io.h"

namespace facecap::calib {
namespace {

cv::Mat CameraMatrix(const CameraIntrinsics& k) {
  return (cv::Mat_<double>(3, 3) << k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
}

cv::Mat DistRow(const CameraIntrinsics& k) {
  return (cv::Mat_<double>(1, 5) << k.dist[0], k.dist[1], k.dist[2], k.dist[3], k.dist[4]);
}

cv::Mat ReadMatrix(const cv::FileStorage& fs, const std::string& path, const std::string& key, const std::string& what,
                   int rows, int cols) {
  const cv::FileNode node = fs[key];
  if (node.empty()) throw Error(path + ": missing '" + key + "' (" + what + ")");
  // The declared size is checked before OpenCV allocates it: a file may declare 2^31 rows.
  if (node.isMap()) {
    const cv::FileNode r = node["rows"], c = node["cols"];
    if (!r.isInt() || !c.isInt()) throw Error(path + ": '" + key + "' (" + what + ") has no whole rows and cols");
    const int declared_rows = static_cast<int>(r), declared_cols = static_cast<int>(c);
    if (declared_rows < 1 || declared_cols < 1 || declared_rows > 16 || declared_cols > 16)
      throw Error(path + ": '" + key + "' (" + what + ") declares " + std::to_string(declared_rows) + "x" +
                  std::to_string(declared_cols) + ", expected " + std::to_string(rows) + "x" + std::to_string(cols));
  }
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception&) {
    throw Error(path + ": '" + key + "' (" + what + ") is not a matrix");
  }
  if (m.empty()) throw Error(path + ": '" + key + "' (" + what + ") is not a matrix");
  if (m.total() == static_cast<size_t>(rows) * static_cast<size_t>(cols) && (m.rows == 1 || m.cols == 1) &&
      (rows == 1 || cols == 1))
    m = m.reshape(1, rows);
  if (m.rows != rows || m.cols != cols)
    throw Error(path + ": '" + key + "' (" + what + ") must be " + std::to_string(rows) + "x" + std::to_string(cols) +
                ", got " + std::to_string(m.rows) + "x" + std::to_string(m.cols));
  m.convertTo(m, CV_64F);
  for (int i = 0; i < m.rows; ++i)
    for (int j = 0; j < m.cols; ++j)
      if (!std::isfinite(m.at<double>(i, j))) throw Error(path + ": '" + key + "' has a non-finite entry");
  return m;
}

CameraIntrinsics ReadCamera(const cv::FileStorage& fs, const std::string& path, const std::string& k_key,
                            const std::string& d_key, const std::string& side, int w, int h) {
  const cv::Mat K = ReadMatrix(fs, path, k_key, side + " camera matrix", 3, 3);
  const cv::Mat D = ReadMatrix(fs, path, d_key, side + " distortion k1 k2 p1 p2 k3", 1, 5);
  CameraIntrinsics c;
  c.width_px = w, c.height_px = h;
  c.fx_px = K.at<double>(0, 0), c.fy_px = K.at<double>(1, 1);
  c.cx_px = K.at<double>(0, 2), c.cy_px = K.at<double>(1, 2);
  for (int i = 0; i < 5; ++i) c.dist[i] = D.at<double>(0, i);
  if (!c.IsValid() || std::abs(K.at<double>(0, 1)) > 1e-9 || K.at<double>(2, 2) != 1.0)
    throw Error(path + ": '" + k_key + "' (" + side +
                " camera matrix) must be [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  return c;
}

double ReadReal(const cv::FileNode& node, const std::string& path, const std::string& key, double fallback) {
  const cv::FileNode n = node[key];
  if (n.empty()) return fallback;
  if (!n.isReal() && !n.isInt()) throw Error(path + ": 'errors." + key + "' must be a number");
  return static_cast<double>(n);
}

}  // namespace

std::string UtcTimestamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void SaveRig(const std::string& path, const RigFile& r) {
  if (!r.rig.left.IsValid() || !r.rig.right.IsValid())
    throw Error(path + ": cannot save a rig with invalid intrinsics");
  if (r.rig.left.width_px != r.rig.right.width_px || r.rig.left.height_px != r.rig.right.height_px)
    throw Error(path + ": left and right image sizes differ");
  // Written to memory first, then to disk atomically (a full disk keeps the old rig).
  cv::FileStorage fs;
  try {
    fs.open(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    throw Error(path + ": cannot write (" + e.msg + ")");
  }
  if (!fs.isOpened()) throw Error(path + ": cannot write");
  fs.writeComment("facecap stereo rig. World = left camera frame, millimetres.");
  fs.writeComment("x_right = R * x_left + T (T in mm). K1/D1: left camera, K2/D2: right camera.");
  fs << "facecap_rig_version" << 1;
  fs << "method" << r.method;
  fs << "date" << (r.date.empty() ? UtcTimestamp() : r.date);
  fs << "target" << r.target;
  fs << "image_width" << r.rig.left.width_px << "image_height" << r.rig.left.height_px;
  fs << "K1" << CameraMatrix(r.rig.left) << "D1" << DistRow(r.rig.left);
  fs << "K2" << CameraMatrix(r.rig.right) << "D2" << DistRow(r.rig.right);
  cv::Mat R, T;
  cv::eigen2cv(r.rig.right_from_left.R, R);
  cv::eigen2cv(r.rig.right_from_left.t_mm, T);
  fs << "R" << R << "T" << T;
  fs << "baseline_mm" << r.rig.BaselineMm();
  fs << "errors"
     << "{";
  fs << "left_rms_px" << r.errors.left_rms_px << "right_rms_px" << r.errors.right_rms_px;
  fs << "stereo_rms_px" << r.errors.stereo_rms_px << "epipolar_rms_px" << r.errors.epipolar_rms_px;
  fs << "target_error_mean_mm" << r.errors.target_error_mean_mm;
  fs << "target_error_std_mm" << r.errors.target_error_std_mm;
  fs << "views_used" << r.errors.views_used << "views_rejected" << r.errors.views_rejected;
  fs << "}";
  WriteFileAtomically(path, fs.releaseAndGetString());
}

std::string RigDoubts(const StereoRig& rig) {
  // x_right = R x_left + T: the right camera's centre in the left frame is -R^T T.
  const Eigen::Vector3d right_centre_mm = -rig.right_from_left.R.transpose() * rig.right_from_left.t_mm;
  std::string out;
  char buf[200];
  if (right_centre_mm.x() < 0) {
    std::snprintf(buf, sizeof buf,
                  "the rig puts the right camera %.0f mm to the left of the left camera: "
                  "are the left and right images swapped?",
                  -right_centre_mm.x());
    out += buf;
  }
  const Eigen::Vector3d right_axis_in_left = rig.right_from_left.R.transpose() * Eigen::Vector3d::UnitZ();
  if (right_axis_in_left.z() < 0.5) {
    std::snprintf(buf, sizeof buf, "%sthe cameras' viewing directions differ by %.0f deg", out.empty() ? "" : "; ",
                  std::acos(std::clamp(right_axis_in_left.z(), -1.0, 1.0)) * 180 / M_PI);
    out += buf;
  }
  return out;
}

namespace {
// LoadRig without the translation of OpenCV's and the standard library's exceptions.
RigFile LoadRigUnchecked(const std::string& path) {
  // OpenCV's YAML parser can hang on malformed text: check the subset a rig file uses first.
  const std::string text = ReadFileText(path);
  CheckRigYamlSubset(text, path);
  cv::FileStorage fs;
  bool opened = false;
  try {
    opened = fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception& e) {
    throw Error(path + ": not a readable YAML/XML rig file (" + e.msg + ")");
  } catch (const std::exception& e) {  // OpenCV's parser lets std::length_error through on some garbage
    throw Error(path + ": not a readable YAML/XML rig file (" + e.what() + ")");
  }
  if (!opened) throw Error(path + ": cannot open rig file");
  RigFile r;
  const cv::FileNode wn = fs["image_width"], hn = fs["image_height"];
  if (wn.empty() || !wn.isInt()) throw Error(path + ": missing or non-integer 'image_width'");
  if (hn.empty() || !hn.isInt()) throw Error(path + ": missing or non-integer 'image_height'");
  const int w = static_cast<int>(wn), h = static_cast<int>(hn);
  if (w <= 0 || h <= 0) throw Error(path + ": 'image_width' and 'image_height' must be positive");
  r.rig.left = ReadCamera(fs, path, "K1", "D1", "left", w, h);
  r.rig.right = ReadCamera(fs, path, "K2", "D2", "right", w, h);
  const cv::Mat R = ReadMatrix(fs, path, "R", "rotation right_from_left", 3, 3);
  const cv::Mat T = ReadMatrix(fs, path, "T", "translation right_from_left, mm", 3, 1);
  Eigen::Matrix3d Re;
  Eigen::Vector3d Te;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(T, Te);
  if ((Re.transpose() * Re - Eigen::Matrix3d::Identity()).norm() > 1e-6 || Re.determinant() < 0)
    throw Error(path + ": 'R' is not a rotation matrix");
  r.rig.right_from_left.R = Re;
  r.rig.right_from_left.t_mm = Te;
  // A stereo rig triangulates only with the cameras apart: refuse a zero (or NaN) baseline here
  // rather than fail every frame later with no marker found.
  if (!Te.allFinite()) throw Error(path + ": 'T' holds a NaN or infinite value");
  if (!(Te.norm() >= 1.0))
    throw Error(path + ": the baseline is " + std::to_string(Te.norm()) +
                " mm ('T'); a stereo rig needs its cameras at least 1 mm apart");
  if (w > 65536 || h > 65536)
    throw Error(path + ": image size " + std::to_string(w) + "x" + std::to_string(h) +
                " is beyond facecap's limit of 65536");
  if (!fs["method"].empty()) r.method = static_cast<std::string>(fs["method"]);
  if (!fs["date"].empty()) r.date = static_cast<std::string>(fs["date"]);
  if (!fs["target"].empty()) r.target = static_cast<std::string>(fs["target"]);
  const cv::FileNode e = fs["errors"];
  if (!e.empty()) {
    if (!e.isMap()) throw Error(path + ": 'errors' must be a map");
    r.errors.left_rms_px = ReadReal(e, path, "left_rms_px", -1);
    r.errors.right_rms_px = ReadReal(e, path, "right_rms_px", -1);
    r.errors.stereo_rms_px = ReadReal(e, path, "stereo_rms_px", -1);
    r.errors.epipolar_rms_px = ReadReal(e, path, "epipolar_rms_px", -1);
    r.errors.target_error_mean_mm = ReadReal(e, path, "target_error_mean_mm", -1);
    r.errors.target_error_std_mm = ReadReal(e, path, "target_error_std_mm", -1);
    r.errors.views_used = static_cast<int>(ReadReal(e, path, "views_used", 0));
    r.errors.views_rejected = static_cast<int>(ReadReal(e, path, "views_rejected", 0));
  }
  return r;
}
}  // namespace

RigFile LoadRig(const std::string& path) {
  // A malformed file can make OpenCV's FileNode accessors assert (a root that is not a map, a scalar
  // where a map is expected): every such failure is reported as this file's error.
  try {
    return LoadRigUnchecked(path);
  } catch (const Error&) {
    throw;
  } catch (const cv::Exception& e) {
    throw Error(path + ": malformed rig file (" + e.msg + ")");
  } catch (const std::exception& e) {
    throw Error(path + ": malformed rig file (" + e.what() + ")");
  }
}

}  // namespace facecap::calib
