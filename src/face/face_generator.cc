#include "facecap/face/face_generator.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <string>

#include "facecap/core/error.h"

// The default face: a (theta, y) grid wrapped around the head's vertical axis. Each sample sits on
// an elliptic cylinder (half-width A(y), front depth B(y)), displaced along the cylinder's normal by
// a sum of smooth anatomical features defined over the frontal coordinates (x, y) in mm. Below the
// jaw line the surface blends into a neck cylinder. The eye openings are cut from the grid and
// their rims snapped onto almond outlines; the lids are then draped over the eyeballs. The mouth
// slit is a row whose interior vertices are duplicated (upper and lower lip), so the jaw can open.

namespace facecap::face {

void FaceGeneratorOptions::Check() const {
  auto check = [](int v, int lo, int hi, const char* name) {
    if (v < lo || v > hi)
      throw Error(std::string("face generator: ") + name + " = " + std::to_string(v) + " (must be " +
                  std::to_string(lo) + ".." + std::to_string(hi) + ")");
  };
  check(columns, 48, 400, "columns");
  check(rows, 48, 400, "rows");
  check(eyeball_rings, 8, 100, "eyeball_rings");
  check(eyeball_segments, 8, 200, "eyeball_segments");
}

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Face proportions, mm (an adult: ~145 mm wide, ~190 mm chin to hairline).
constexpr double kYBottom = -125.0;  // bottom of the neck strip
constexpr double kYTop = 112.0;      // hairline at the midline
constexpr double kThetaMax = 80.0 * kDeg;
constexpr double kMouthY = -42.0;
constexpr double kMouthHalfWidth = 25.0;
constexpr double kEyeX = 33.0;  // eye centres at x = +-kEyeX
constexpr double kEyeY = 29.0;
constexpr double kEyeHalfWidth = 13.0;  // half the palpebral fissure
constexpr double kEyeballRadius = 12.5;

double Clamp(double v, double lo, double hi) { return std::min(hi, std::max(lo, v)); }
double Smoothstep(double e0, double e1, double x) {
  const double t = Clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}
// A smooth (C2) elliptical bump: 1 at the centre, 0 beyond radii (rx, ry).
double Bump(double dx, double dy, double rx, double ry) {
  const double d2 = (dx / rx) * (dx / rx) + (dy / ry) * (dy / ry);
  if (d2 >= 1.0) return 0.0;
  const double s = 1.0 - d2;
  return s * s * s;
}
double Gauss(double d, double sigma) { return std::exp(-0.5 * (d / sigma) * (d / sigma)); }

// Monotone piecewise-cubic interpolation of a table (Fritsch & Carlson 1980): no overshoot.
class Profile {
 public:
  Profile(std::vector<double> x, std::vector<double> y) : x_(std::move(x)), y_(std::move(y)) {
    const size_t n = x_.size();
    std::vector<double> d(n - 1);
    for (size_t i = 0; i + 1 < n; ++i) d[i] = (y_[i + 1] - y_[i]) / (x_[i + 1] - x_[i]);
    m_.assign(n, 0.0);
    m_[0] = d[0];
    m_[n - 1] = d[n - 2];
    for (size_t i = 1; i + 1 < n; ++i) m_[i] = d[i - 1] * d[i] <= 0 ? 0.0 : 0.5 * (d[i - 1] + d[i]);
    for (size_t i = 0; i + 1 < n; ++i) {
      if (d[i] == 0) {
        m_[i] = m_[i + 1] = 0;
        continue;
      }
      const double a = m_[i] / d[i], b = m_[i + 1] / d[i], s = a * a + b * b;
      if (s > 9) {
        const double t = 3 / std::sqrt(s);
        m_[i] = t * a * d[i];
        m_[i + 1] = t * b * d[i];
      }
    }
  }
  double operator()(double x) const {
    if (x <= x_.front()) return y_.front();
    if (x >= x_.back()) return y_.back();
    const size_t i = std::upper_bound(x_.begin(), x_.end(), x) - x_.begin() - 1;
    const double h = x_[i + 1] - x_[i], t = (x - x_[i]) / h;
    const double t2 = t * t, t3 = t2 * t;
    return (2 * t3 - 3 * t2 + 1) * y_[i] + (t3 - 2 * t2 + t) * h * m_[i] + (-2 * t3 + 3 * t2) * y_[i + 1] +
           (t3 - t2) * h * m_[i + 1];
  }

 private:
  std::vector<double> x_, y_, m_;
};

// The eye opening (an almond) of the eye on side `sign` (+1 = subject's left, +X).
struct EyeOutline {
  // Upper and lower lid margins at frontal position (x, y); false when x is beyond the corners.
  static bool Inside(double x, double y) {
    const double dx = std::abs(x) - kEyeX;
    const double t = dx / kEyeHalfWidth;  // -1 at the inner (nasal) corner, +1 at the outer corner
    if (std::abs(t) >= 1.0) return false;
    const double yc = kEyeY + 1.3 * t;  // the outer corner sits a little higher
    const double s = 1.0 - t * t;
    const double up = yc + 6.6 * std::pow(s, 0.7) * (1.0 - 0.2 * t);
    const double lo = yc - 4.0 * std::pow(s, 0.85) * (1.0 + 0.15 * t);
    return y > lo && y < up;
  }
  // The outline point on the ray from the eye's centre through (x, y), by bisection.
  static Vector2d Snap(double x, double y) {
    const double sign = x >= 0 ? 1.0 : -1.0;
    const Vector2d c(sign * kEyeX, kEyeY + 0.6);
    const Vector2d d = Vector2d(x, y) - c;
    if (d.norm() < 1e-9) return Vector2d(x, y);
    double in = 0.0, out = 1.0;
    while (Inside(c.x() + out * d.x(), c.y() + out * d.y())) out *= 2.0;
    for (int k = 0; k < 50; ++k) {
      const double mid = 0.5 * (in + out);
      (Inside(c.x() + mid * d.x(), c.y() + mid * d.y()) ? in : out) = mid;
    }
    return c + 0.5 * (in + out) * d;
  }
};

class FaceShape {
 public:
  FaceShape()
      // Half-width of the head A(y) and depth of the face's midline B(y), mm.
      : half_width_({-125, -95, -75, -55, -30, 0, 30, 60, 90, 112}, {50, 52, 55, 60, 66, 71, 73, 72, 68, 63}),
        front_depth_({-125, -88, -75, -60, -40, -20, 0, 30, 45, 60, 80, 100, 112},
                     {90, 92, 93, 92, 95, 93, 91, 90, 93, 92, 86, 75, 64}),
        // Nose: height above the face (mm) and half-width along y.
        nose_height_({-19.5, -17, -14, -11, -8, -5, 0, 10, 24, 30, 36}, {0, 5, 14, 21, 23.5, 22.5, 18, 11, 4, 1.5, 0}),
        nose_width_({-20, -14, -8, 0, 10, 20, 30}, {13, 15, 13, 10.5, 8.5, 8, 10}) {
    // The eyeball's front (cornea apex) sits 1.5 mm in front of the undraped lid surface.
    const double theta = std::asin(kEyeX / half_width_(kEyeY));
    eyeball_centre_z_ = Undraped(theta, kEyeY + 0.6).z() - kEyeballRadius + 1.5;
  }

  double HalfWidth(double y) const { return half_width_(y); }
  double EyeballCentreZ() const { return eyeball_centre_z_; }
  Vector3d EyeballCentre(double sign) const { return Vector3d(sign * kEyeX, kEyeY + 0.6, eyeball_centre_z_); }

  // Frontal x of a grid sample.
  double FrontalX(double theta, double y) const { return half_width_(y) * std::sin(theta); }
  double ThetaOf(double x, double y) const { return std::asin(Clamp(x / half_width_(y), -1.0, 1.0)); }

  // The skin surface at grid parameters (theta, y), with the lids draped over the eyeballs.
  Vector3d Skin(double theta, double y) const {
    Vector3d p = Undraped(theta, y);
    const double x = FrontalX(theta, y);
    // Lids: near the opening the skin follows the eyeball (radius + lid thickness).
    const double dx = std::abs(x) - kEyeX, dy = y - (kEyeY + 0.6);
    const double rho = std::sqrt((dx / 19.0) * (dx / 19.0) + (dy / 14.0) * (dy / 14.0));
    const double w = 1.0 - Smoothstep(0.45, 0.85, rho);
    if (w > 0) {
      const double lid = 1.2 + 1.5 * Smoothstep(0.4, 0.9, rho);
      const double r = kEyeballRadius + lid;
      // Never deeper than 5.5 mm in front of the eyeball's centre, so the corners stay shallow.
      const double zs = eyeball_centre_z_ + std::max(5.5, std::sqrt(std::max(0.0, r * r - dx * dx - dy * dy)));
      p.z() += w * (zs - p.z());
    }
    return p;
  }

 private:
  // Skin before the lids are draped: cylinder + features, blended into the neck below the jaw.
  Vector3d Undraped(double theta, double y) const {
    const double a = half_width_(y), b = front_depth_(y);
    const double s = std::sin(theta), c = std::cos(theta);
    const Vector3d base(a * s, y, b * c);
    const Vector3d normal = Vector3d(s / a, 0.0, c / b).normalized();
    const double x = a * s;
    const Vector3d face = base + Features(x, y) * normal;
    // Neck: a cylinder centred behind the face, with a slight larynx.
    const double an = 49.0, bn = 58.0;
    const Vector3d neck_normal = Vector3d(s / an, 0, c / bn).normalized();
    const Vector3d neck = Vector3d(an * s, y, bn * c) + (2.5 * Bump(x, y + 112.0, 11.0, 14.0)) * neck_normal;
    // Jaw line: from the chin's underside up to the jaw angle (gonion) at |x| ~ 52.
    const double ax = std::min(std::abs(x), 52.0);
    const double jaw_y = -92.0 + 24.0 * (ax / 52.0) * (ax / 52.0) + 2.5 * std::max(0.0, std::abs(x) - 52.0);
    const double on_face = Smoothstep(jaw_y - 14.0, jaw_y + 4.0, y);
    return neck + on_face * (face - neck);
  }

  // Displacement along the cylinder normal (mm) of every anatomical feature, at frontal (x, y).
  double Features(double x, double y) const {
    const double ax = std::abs(x);
    double f = 0.0;
    // Forehead: frontal bossing; temples hollow.
    f += 2.5 * Bump(ax - 24.0, y - 78.0, 30.0, 30.0);
    f -= 3.0 * Bump(ax - 63.0, y - 42.0, 14.0, 28.0);
    // Brow ridge over each eye, and the glabella between them.
    f += 4.5 * Bump(ax - 30.0, y - 45.0, 27.0, 9.0);
    f += 2.0 * Bump(x, y - 42.0, 12.0, 9.0);
    // Eye sockets (the lids are draped over the eyeballs afterwards).
    f -= 8.0 * Bump(ax - kEyeX, y - 28.0, 23.0, 16.0);
    // Upper-lid crease.
    f -= 1.2 * Bump(ax - kEyeX, y - 37.0, 14.0, 2.5);
    // Nose: a ridge with a height profile along y, alae (wings) beside the tip, nostrils below.
    const double w = nose_width_(y);
    f += nose_height_(y) * std::exp(-2.2 * (x / w) * (x / w));
    f += 2.0 * Bump(x, y + 7.0, 8.0, 6.0);
    f += 6.0 * Bump(ax - 13.0, y + 12.5, 7.5, 6.5);
    f -= 1.5 * Bump(ax - 18.5, y + 9.0, 3.0, 8.0);  // alar crease
    f -= 3.5 * Bump(ax - 7.0, y + 16.0, 4.0, 2.5);  // nostrils
    // Cheeks and cheekbones; the tear trough under each eye.
    f += 5.0 * Bump(ax - 42.0, y + 2.0, 30.0, 28.0);
    f += 4.0 * Bump(ax - 52.0, y - 10.0, 22.0, 15.0);
    f -= 1.5 * Bump(ax - 26.0, y - 12.0, 10.0, 4.0);
    // Nasolabial fold: a crease from beside the nose wing down past the mouth corner.
    {
      const Vector2d a(19.0, -13.0), b(32.0, -47.0), p(ax, y);
      const double t = Clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      const double d = (p - (a + t * (b - a))).norm();
      f -= 1.0 * Gauss(d, 3.0) * std::sin(kPi * t);
      f += 1.0 * Gauss(d - 6.0, 4.0) * std::sin(kPi * t);  // the fuller cheek beside it
    }
    // The muzzle over the dental arch, the philtrum and the lips.
    f += 3.5 * Bump(x, y + 42.0, 40.0, 30.0);
    f -= 0.6 * Bump(x, y + 28.0, 4.0, 9.0);
    f += 0.4 * Bump(ax - 5.0, y + 28.0, 2.5, 9.0);
    const double lip_span = std::max(0.0, 1.0 - (x / 27.0) * (x / 27.0));
    // Upper lip: vermilion from the slit to a border with a cupid's bow.
    f += 4.2 * Bump(x, y - (kMouthY + 4.0), 27.0, 7.0);
    f += 1.0 * lip_span * Gauss(y - (kMouthY + 8.5 - 1.2 * Gauss(x, 3.0)), 0.9);
    // Lower lip: fuller, and the groove (labiomental fold) beneath it.
    f += 5.0 * Bump(x, y - (kMouthY - 5.5), 24.0, 7.5);
    f -= 2.5 * Bump(x, y + 58.0, 22.0, 5.5);
    // The lips roll inward at the slit; corners (modioli) are dimpled.
    f -= 5.0 * std::sqrt(lip_span) * Gauss(y - kMouthY, 1.6);
    f -= 1.8 * Bump(ax - 26.5, y - kMouthY, 4.5, 4.5);
    // Chin.
    f += 8.0 * Bump(x, y + 76.0, 22.0, 15.0);
    return f;
  }

  Profile half_width_, front_depth_, nose_height_, nose_width_;
  double eyeball_centre_z_ = 0.0;
};

// Parameters spaced by arc length: `speed(t)` is how fast the surface moves per unit of t.
std::vector<double> ArcLengthSamples(double t0, double t1, int n, const std::function<double(double)>& speed) {
  const int fine = 4000;
  std::vector<double> t(fine + 1), s(fine + 1, 0.0);
  for (int k = 0; k <= fine; ++k) t[k] = t0 + (t1 - t0) * k / fine;
  for (int k = 1; k <= fine; ++k) s[k] = s[k - 1] + 0.5 * (speed(t[k - 1]) + speed(t[k])) * (t[k] - t[k - 1]);
  std::vector<double> out(n);
  int j = 0;
  for (int i = 0; i < n; ++i) {
    const double target = s[fine] * i / (n - 1);
    while (j + 1 < fine && s[j + 1] < target) ++j;
    const double span = s[j + 1] - s[j];
    const double a = span > 0 ? (target - s[j]) / span : 0.0;
    out[i] = t[j] + a * (t[j + 1] - t[j]);
  }
  out.front() = t0;
  out.back() = t1;
  return out;
}

}  // namespace

GeneratedFace GenerateDefaultFace(const FaceGeneratorOptions& options) {
  options.Check();
  const FaceShape shape;
  // An odd column count puts a column on the midline (nose tip, lips, chin on exact x = 0).
  const int nc = options.columns | 1, nr = options.rows;

  // Rows and columns spaced by surface arc length (steep places - the nose, under the chin - get
  // more samples): speed = mix of the mean and the max over the other parameter.
  auto mixed_speed = [](const std::vector<double>& speeds) {
    double mx = 0, sum = 0;
    for (double v : speeds) mx = std::max(mx, v), sum += v;
    return 0.5 * mx + 0.5 * sum / speeds.size();
  };
  std::vector<double> ys = ArcLengthSamples(kYBottom, kYTop, nr, [&](double y) {
    std::vector<double> v;
    for (int k = 0; k <= 32; ++k) {
      const double th = -kThetaMax + 2 * kThetaMax * k / 32.0, h = 0.05;
      v.push_back((shape.Skin(th, y + h) - shape.Skin(th, y - h)).norm() / (2 * h));
    }
    return mixed_speed(v);
  });
  std::vector<double> thetas = ArcLengthSamples(-kThetaMax, kThetaMax, nc, [&](double th) {
    std::vector<double> v;
    for (int k = 0; k <= 40; ++k) {
      const double y = kYBottom + (kYTop - kYBottom) * k / 40.0, h = 1e-4;
      v.push_back((shape.Skin(th + h, y) - shape.Skin(th - h, y)).norm() / (2 * h));
    }
    return mixed_speed(v);
  });
  // Make the grid exactly symmetric, and put one row exactly on the mouth line.
  for (int i = 0; i < nc / 2; ++i) {
    const double t = 0.5 * (thetas[nc - 1 - i] - thetas[i]);
    thetas[i] = -t;
    thetas[nc - 1 - i] = t;
  }
  if (nc % 2 == 1) thetas[nc / 2] = 0.0;
  int slit_row = 0;
  for (int j = 0; j < nr; ++j)
    if (std::abs(ys[j] - kMouthY) < std::abs(ys[slit_row] - kMouthY)) slit_row = j;
  ys[slit_row] = kMouthY;

  // Node parameters (theta, y), adjustable (eye rims, mouth corners).
  auto node = [nc](int i, int j) { return j * nc + i; };
  std::vector<Vector2d> params(nc * nr);
  for (int j = 0; j < nr; ++j)
    for (int i = 0; i < nc; ++i) params[node(i, j)] = Vector2d(thetas[i], ys[j]);

  // Cells kept: inside the mask outline (hairline, sides, neck) and outside both eye openings.
  auto in_mask = [](double theta, double y) { return std::abs(theta) <= kThetaMax && y >= kYBottom && y <= kYTop; };
  std::vector<char> keep((nc - 1) * (nr - 1), 0), eye_cell((nc - 1) * (nr - 1), 0);
  auto cell = [nc](int i, int j) { return j * (nc - 1) + i; };
  for (int j = 0; j + 1 < nr; ++j)
    for (int i = 0; i + 1 < nc; ++i) {
      const double th = 0.5 * (thetas[i] + thetas[i + 1]), y = 0.5 * (ys[j] + ys[j + 1]);
      const bool eye = EyeOutline::Inside(shape.FrontalX(th, y), y);
      eye_cell[cell(i, j)] = eye;
      keep[cell(i, j)] = in_mask(th, y) && !eye;
    }
  // Remove "bow-tie" vertices (two cells touching only at a corner) by filling one of the gaps.
  for (bool changed = true; changed;) {
    changed = false;
    for (int j = 1; j + 1 < nr; ++j)
      for (int i = 1; i + 1 < nc; ++i) {
        const bool a = keep[cell(i - 1, j - 1)], b = keep[cell(i, j - 1)], c = keep[cell(i - 1, j)],
                   d = keep[cell(i, j)];
        if ((a && d && !b && !c) || (b && c && !a && !d)) {
          keep[cell(i, j - 1)] = keep[cell(i - 1, j)] = 1;
          changed = true;
        }
      }
  }

  // Snap the eye openings' rims onto the almond outlines (nodes shared by kept and removed eye cells).
  for (int j = 1; j + 1 < nr; ++j)
    for (int i = 1; i + 1 < nc; ++i) {
      bool kept = false, hole = false;
      for (int dj = -1; dj <= 0; ++dj)
        for (int di = -1; di <= 0; ++di) {
          const int c = cell(i + di, j + dj);
          kept |= keep[c] != 0;
          hole |= (eye_cell[c] && !keep[c]);
        }
      if (!kept || !hole) continue;
      Vector2d& p = params[node(i, j)];
      const Vector2d snapped = EyeOutline::Snap(shape.FrontalX(p.x(), p.y()), p.y());
      p = Vector2d(shape.ThetaOf(snapped.x(), snapped.y()), snapped.y());
    }
  // The mouth slit: nodes of the slit row strictly between the corners are duplicated; the node
  // nearest each corner is moved onto the corner.
  std::vector<int> slit_nodes;
  {
    const double hw = shape.HalfWidth(kMouthY);
    for (double sign : {-1.0, 1.0}) {
      int best = 0;
      const double corner_theta = sign * std::asin(kMouthHalfWidth / hw);
      for (int i = 0; i < nc; ++i)
        if (std::abs(thetas[i] - corner_theta) < std::abs(thetas[best] - corner_theta)) best = i;
      params[node(best, slit_row)].x() = corner_theta;
    }
    for (int i = 0; i < nc; ++i)
      if (std::abs(shape.FrontalX(params[node(i, slit_row)].x(), kMouthY)) < kMouthHalfWidth - 1e-6)
        slit_nodes.push_back(i);
  }

  // Emit vertices for used nodes (the slit nodes twice), then the triangles.
  GeneratedFace out;
  Mesh& mesh = out.mesh;
  std::vector<int> vid(nc * nr, -1), lower_vid(nc * nr, -1);
  std::vector<char> used(nc * nr, 0);
  for (int j = 0; j + 1 < nr; ++j)
    for (int i = 0; i + 1 < nc; ++i)
      if (keep[cell(i, j)])
        used[node(i, j)] = used[node(i + 1, j)] = used[node(i, j + 1)] = used[node(i + 1, j + 1)] = 1;
  std::vector<char> is_slit(nc, 0);
  for (int i : slit_nodes) is_slit[i] = 1;
  for (int j = 0; j < nr; ++j)
    for (int i = 0; i < nc; ++i) {
      const int n = node(i, j);
      if (!used[n]) continue;
      const Vector2d& p = params[n];
      if (j == slit_row && is_slit[i]) {
        // The lips part slightly at the slit (most in the middle, closed at the corners).
        const double x = shape.FrontalX(p.x(), p.y()) / kMouthHalfWidth;
        const double gap_mm = 0.9 * (1.0 - x * x);
        vid[n] = mesh.VertexCount();
        mesh.positions_mm.push_back(shape.Skin(p.x(), p.y() + gap_mm).cast<float>());
        out.upper_lip_slit_vertices.push_back(vid[n]);
        lower_vid[n] = mesh.VertexCount();
        mesh.positions_mm.push_back(shape.Skin(p.x(), p.y() - gap_mm).cast<float>());
        out.lower_lip_slit_vertices.push_back(lower_vid[n]);
      } else {
        vid[n] = mesh.VertexCount();
        mesh.positions_mm.push_back(shape.Skin(p.x(), p.y()).cast<float>());
      }
    }
  for (int j = 0; j + 1 < nr; ++j)
    for (int i = 0; i + 1 < nc; ++i) {
      if (!keep[cell(i, j)]) continue;
      // Corners counter-clockwise seen from outside: (i,j) (i+1,j) (i+1,j+1) (i,j+1).
      auto v = [&](int ii, int jj) {
        const int n = node(ii, jj);
        // The cell below the slit row uses the slit's lower copies.
        if (jj == slit_row && jj == j + 1 && is_slit[ii]) return lower_vid[n];
        return vid[n];
      };
      const int a = v(i, j), b = v(i + 1, j), c = v(i + 1, j + 1), d = v(i, j + 1);
      const auto& P = mesh.positions_mm;
      if ((P[a] - P[c]).squaredNorm() <= (P[b] - P[d]).squaredNorm()) {
        mesh.triangles.emplace_back(a, b, c);
        mesh.triangles.emplace_back(a, c, d);
      } else {
        mesh.triangles.emplace_back(a, b, d);
        mesh.triangles.emplace_back(b, c, d);
      }
    }
  // Linings: each eye opening's rim and the mouth slit get a strip of skin that turns inward (the
  // lids' inner surface tucking behind the eyeball; the lips' inner surface going into the mouth),
  // so no view looks through the openings into the empty inside of the mask.
  {
    std::map<int, int> next;  // directed boundary edges a -> b, as their triangle runs them
    std::map<std::pair<int, int>, int> uses;
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) ++uses[{std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3])}];
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];
        if (uses[{std::min(a, b), std::max(a, b)}] == 1) next[a] = b;
      }
    std::set<int> visited;
    for (const auto& [start, unused] : next) {
      if (visited.count(start)) continue;
      std::vector<int> loop;
      for (int v = start; !visited.count(v); v = next.at(v)) {
        visited.insert(v);
        loop.push_back(v);
      }
      Eigen::Vector3f mean = Eigen::Vector3f::Zero();
      for (int v : loop) mean += mesh.positions_mm[v];
      mean /= static_cast<float>(loop.size());
      const bool eye = std::abs(std::abs(mean.x()) - kEyeX) < 12 && std::abs(mean.y() - kEyeY) < 10;
      const bool mouth = std::abs(mean.x()) < 10 && std::abs(mean.y() - kMouthY) < 8;
      if (!eye && !mouth) continue;  // the mask's outer rim stays open
      const Vector3d centre = shape.EyeballCentre(mean.x() > 0 ? 1.0 : -1.0);
      std::vector<int> inner(loop.size());
      for (size_t k = 0; k < loop.size(); ++k) {
        const Vector3d p = mesh.positions_mm[loop[k]].cast<double>();
        Vector3d q;
        if (eye) {
          q = centre + (kEyeballRadius - 1.0) * (p - centre).normalized();  // just inside the eyeball
        } else {
          const double x = p.x() / kMouthHalfWidth, open = std::max(0.0, 1.0 - x * x);
          // The upper lining rises as it goes back (toward the palate), the lower one drops, so
          // each stays on its own side of the jaw's hinge plane and follows its own lip.
          const double depth = 3.0 + 5.0 * open;
          const double rise = p.y() > kMouthY + 1e-6 ? 1.0 : (p.y() < kMouthY - 1e-6 ? -0.3 : 0.0);
          q = p + Vector3d(-0.15 * p.x(), rise * depth, -depth);
        }
        inner[k] = mesh.VertexCount();
        mesh.positions_mm.push_back(q.cast<float>());
      }
      for (size_t k = 0; k < loop.size(); ++k) {
        const size_t k1 = (k + 1) % loop.size();
        const int a = loop[k], b = loop[k1], a2 = inner[k], b2 = inner[k1];
        mesh.triangles.emplace_back(b, a, a2);
        mesh.triangles.emplace_back(b, a2, b2);
      }
    }
  }
  out.regions.assign(mesh.VertexCount(), FaceRegion::kSkin);

  // Eyeballs: UV spheres with their poles on the gaze axis (+Z), a cornea bulging over the iris
  // and a shallow pupil, so shading shows where each eye looks.
  for (double sign : {1.0, -1.0}) {
    const Vector3d centre = shape.EyeballCentre(sign);
    const int rings = options.eyeball_rings, segs = options.eyeball_segments;
    const int first = mesh.VertexCount();
    auto radius = [](double alpha) {
      const double iris = 29.0 * kDeg, pupil = 11.0 * kDeg;
      double r = kEyeballRadius;
      if (alpha < iris) r += 0.9 * (1.0 - (alpha / iris) * (alpha / iris));
      r -= 0.35 * Gauss(alpha - iris, 1.5 * kDeg);  // the limbus groove
      if (alpha < pupil) r -= 0.25 * (1.0 - alpha / pupil);
      return r;
    };
    mesh.positions_mm.push_back((centre + Vector3d(0, 0, radius(0.0))).cast<float>());
    for (int k = 1; k < rings; ++k) {
      const double alpha = kPi * k / rings, r = radius(alpha);
      for (int m = 0; m < segs; ++m) {
        const double phi = 2 * kPi * m / segs;
        mesh.positions_mm.push_back(
            (centre + r * Vector3d(std::sin(alpha) * std::cos(phi), std::sin(alpha) * std::sin(phi), std::cos(alpha)))
                .cast<float>());
      }
    }
    mesh.positions_mm.push_back((centre - Vector3d(0, 0, kEyeballRadius)).cast<float>());
    const int back = mesh.VertexCount() - 1;
    auto ring = [&](int k, int m) { return first + 1 + (k - 1) * segs + (m % segs); };
    for (int m = 0; m < segs; ++m) {
      mesh.triangles.emplace_back(first, ring(1, m), ring(1, m + 1));
      for (int k = 1; k + 1 < rings; ++k) {
        mesh.triangles.emplace_back(ring(k, m), ring(k + 1, m), ring(k + 1, m + 1));
        mesh.triangles.emplace_back(ring(k, m), ring(k + 1, m + 1), ring(k, m + 1));
      }
      mesh.triangles.emplace_back(back, ring(rings - 1, m + 1), ring(rings - 1, m));
    }
    out.regions.resize(mesh.VertexCount(), sign > 0 ? FaceRegion::kEyeballLeft : FaceRegion::kEyeballRight);
    Landmark pupil;
    pupil.vertex = first;
    pupil.position_mm = mesh.positions_mm[first];
    out.landmarks.by_name[sign > 0 ? "pupil_l" : "pupil_r"] = pupil;
    Landmark eye_centre;
    eye_centre.position_mm = centre.cast<float>();
    out.landmarks.by_name[sign > 0 ? "eyeball_centre_l" : "eyeball_centre_r"] = eye_centre;
  }

  // Landmarks on the skin: the skin vertex nearest to the named anatomical point.
  auto skin_landmark = [&](const std::string& name, double x, double y) {
    const Eigen::Vector3f target = shape.Skin(shape.ThetaOf(x, y), y).cast<float>();
    int best = -1;
    float best_d = 1e30f;
    for (int v = 0; v < mesh.VertexCount(); ++v) {
      if (out.regions[v] != FaceRegion::kSkin) continue;
      const float d = (mesh.positions_mm[v] - target).squaredNorm();
      if (d < best_d) best_d = d, best = v;
    }
    Landmark lm;
    lm.vertex = best;
    lm.position_mm = mesh.positions_mm[best];
    out.landmarks.by_name[name] = lm;
  };
  auto both = [&](const std::string& name, double x, double y) {
    skin_landmark(name + "_l", x, y);
    skin_landmark(name + "_r", -x, y);
  };
  skin_landmark("forehead", 0, 78);
  skin_landmark("glabella", 0, 42);
  skin_landmark("nose_bridge", 0, 28);
  skin_landmark("nose_tip", 0, -8);
  skin_landmark("nose_base", 0, -20.5);  // subnasale, just below the nose
  skin_landmark("upper_lip", 0, kMouthY + 4.5);
  skin_landmark("lower_lip", 0, kMouthY - 5.5);
  skin_landmark("labiomental_fold", 0, -58);
  skin_landmark("chin", 0, -76);
  skin_landmark("chin_bottom", 0, -91);
  skin_landmark("throat", 0, -112);
  both("forehead", 30, 75);
  both("brow_inner", 15, 44);
  both("brow", 30, 47);
  both("brow_outer", 46, 44);
  both("eye_inner", kEyeX - kEyeHalfWidth, kEyeY - 1.3);
  both("eye_outer", kEyeX + kEyeHalfWidth, kEyeY + 1.3);
  both("upper_lid", kEyeX, kEyeY + 5.8);
  both("lower_lid", kEyeX, kEyeY - 3.6);
  both("temple", 63, 42);
  both("cheekbone", 52, 12);
  both("cheek", 40, -8);
  both("nose_wing", 14, -12.5);
  both("nasolabial", 28, -32);
  both("mouth", kMouthHalfWidth, kMouthY);  // mouth corners
  both("jaw_angle", 52, -66);
  both("jaw", 38, -80);
  // Skin sites for the paper's marker layout (markers sit beside, not in, the eye and mouth corners).
  both("eye_outer_skin", kEyeX + kEyeHalfWidth + 7.0, kEyeY + 2.0);
  both("brow_marker", 30, 50);
  both("cheek_marker", 42, -10);
  both("mouth_marker", kMouthHalfWidth + 3.0, kMouthY);
  skin_landmark("upper_lip_marker", 0, kMouthY + 5.0);
  skin_landmark("lower_lip_marker", 0, kMouthY - 6.5);
  // The slit's middle vertices (inner lip edges).
  {
    const size_t mid = out.upper_lip_slit_vertices.size() / 2;
    Landmark up, lo;
    up.vertex = out.upper_lip_slit_vertices[mid];
    up.position_mm = mesh.positions_mm[up.vertex];
    lo.vertex = out.lower_lip_slit_vertices[mid];
    lo.position_mm = mesh.positions_mm[lo.vertex];
    out.landmarks.by_name["upper_lip_inner"] = up;
    out.landmarks.by_name["lower_lip_inner"] = lo;
  }
  // Jaw hinges (temporomandibular joints): inside the head, in front of the ears.
  for (double sign : {1.0, -1.0}) {
    Landmark hinge;
    hinge.position_mm = Eigen::Vector3f(static_cast<float>(sign * 50.0), 2.0f, 8.0f);
    out.landmarks.by_name[sign > 0 ? "jaw_hinge_l" : "jaw_hinge_r"] = hinge;
  }
  return out;
}

}  // namespace facecap::face
