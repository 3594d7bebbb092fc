#include "core/camera.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace trigait::core {

ConfigProblems CameraIntrinsics::Problems() const {
  // Sizes one renderer can draw, focal lengths the pinhole model can divide by, and a principal
  // point on the image.
  ConfigCheck check;
  check.IntRange("width_px", width_px, 16, 4096)
      .IntRange("height_px", height_px, 16, 4096)
      .Range("fx_px", fx_px, 1.0, 1e5)
      .Range("fy_px", fy_px, 1.0, 1e5)
      .Range("cx_px", cx_px, 0.0, static_cast<double>(width_px))
      .Range("cy_px", cy_px, 0.0, static_cast<double>(height_px))
      .Range("k1", k1, -10.0, 10.0)
      .Range("k2", k2, -10.0, 10.0)
      .Range("k3", k3, -10.0, 10.0)
      .Range("p1", p1, -1.0, 1.0)
      .Range("p2", p2, -1.0, 1.0);
  // The radial map rho(r) = r (1 + k1 r^2 + k2 r^4 + k3 r^6) must be invertible over the
  // image: g(s) = d rho / dr = 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3 > 0 (s = r^2) out to 1.5 corner
  // radii. g is a cubic in s: its minimum over [0, s_max] is at an end or where
  // g'(s) = 3 k1 + 10 k2 s + 21 k3 s^2 = 0 (checked exactly, at no cost: clients check their
  // intrinsics on every frame).
  if (check.problems().empty() && HasDistortion()) {
    const double corner_x = std::max(cx_px + 0.5, width_px - 0.5 - cx_px) / fx_px;
    const double corner_y = std::max(cy_px + 0.5, height_px - 0.5 - cy_px) / fy_px;
    const double r_max = 1.5 * std::hypot(corner_x, corner_y);
    const double s_max = r_max * r_max;
    auto slope = [&](double s) {
      return 1.0 + 3.0 * k1 * s + 5.0 * k2 * s * s + 7.0 * k3 * s * s * s;
    };
    double lowest = std::min(slope(0.0), slope(s_max));
    const double a = 21.0 * k3, b = 10.0 * k2, c = 3.0 * k1;
    double turning[2] = {-1.0, -1.0};  // g' = 0 (none: outside the interval)
    if (a == 0.0) {
      if (b != 0.0) turning[0] = -c / b;
    } else if (const double discriminant = b * b - 4.0 * a * c; discriminant >= 0.0) {
      turning[0] = (-b + std::sqrt(discriminant)) / (2.0 * a);
      turning[1] = (-b - std::sqrt(discriminant)) / (2.0 * a);
    }
    for (const double s : turning) {
      if (s > 0.0 && s < s_max) lowest = std::min(lowest, slope(s));
    }
    check.Require(lowest > 0.0, "k1",
                  "the radial distortion (k1, k2, k3) folds back within the image: it cannot be "
                  "undone");
  }
  return check.problems();
}

void DistortNormalized(const CameraIntrinsics& k, double x, double y, double& x_d, double& y_d) {
  const double r2 = x * x + y * y;
  const double radial = 1.0 + k.k1 * r2 + k.k2 * r2 * r2 + k.k3 * r2 * r2 * r2;
  x_d = x * radial + 2.0 * k.p1 * x * y + k.p2 * (r2 + 2.0 * x * x);
  y_d = y * radial + k.p1 * (r2 + 2.0 * y * y) + 2.0 * k.p2 * x * y;
}

void UndistortNormalized(const CameraIntrinsics& k, double x_d, double y_d, double& x, double& y) {
  x = x_d;
  y = y_d;
  if (!k.HasDistortion()) return;
  // Newton on F(x, y) = D(x, y) - (x_d, y_d), D = DistortNormalized: with r2 = x^2 + y^2,
  // radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3 and s = d radial / d r2 = k1 + 2 k2 r2 + 3 k3 r2^2,
  //   dx_d/dx = radial + 2 s x^2 + 2 p1 y + 6 p2 x,   dx_d/dy = 2 s x y + 2 p1 x + 2 p2 y,
  //   dy_d/dx = 2 s x y + 2 p1 x + 2 p2 y,             dy_d/dy = radial + 2 s y^2 + 6 p1 y + 2 p2
  //   x.
  for (int iteration = 0; iteration < 30; ++iteration) {
    const double r2 = x * x + y * y;
    const double radial = 1.0 + k.k1 * r2 + k.k2 * r2 * r2 + k.k3 * r2 * r2 * r2;
    const double s = k.k1 + 2.0 * k.k2 * r2 + 3.0 * k.k3 * r2 * r2;
    double fx = 0.0, fy = 0.0;
    DistortNormalized(k, x, y, fx, fy);
    fx -= x_d;
    fy -= y_d;
    const double a = radial + 2.0 * s * x * x + 2.0 * k.p1 * y + 6.0 * k.p2 * x;
    const double b = 2.0 * s * x * y + 2.0 * k.p1 * x + 2.0 * k.p2 * y;
    const double d = radial + 2.0 * s * y * y + 6.0 * k.p1 * y + 2.0 * k.p2 * x;
    const double determinant = a * d - b * b;
    if (!(std::abs(determinant) > 1e-300)) return;
    const double step_x = (d * fx - b * fy) / determinant;
    const double step_y = (a * fy - b * fx) / determinant;
    x -= step_x;
    y -= step_y;
    if (std::abs(step_x) + std::abs(step_y) < 1e-15) return;
  }
}

void ProjectToPixel(const CameraIntrinsics& k, const Vec3& p_C_m, double& u_px, double& v_px) {
  double x_d = 0.0, y_d = 0.0;
  DistortNormalized(k, p_C_m.x / p_C_m.z, p_C_m.y / p_C_m.z, x_d, y_d);
  u_px = k.fx_px * x_d + k.cx_px;
  v_px = k.fy_px * y_d + k.cy_px;
}

ConfigProblems SensorPlacement::Problems() const {
  ConfigCheck check;
  check.Require(!name.empty(), "name", "every sensor needs a name");
  const double limit_m = 1000.0;
  check.Require(p_WC_m.IsFinite() && std::abs(p_WC_m.x) <= limit_m &&
                    std::abs(p_WC_m.y) <= limit_m && std::abs(p_WC_m.z) <= limit_m,
                "position_m", "coordinates must be finite and within 1000 m");
  check.Range("yaw_deg", yaw_deg, -360.0, 720.0)
      .Range("pitch_deg", pitch_deg, -89.0, 89.0)
      .Range("roll_deg", roll_deg, -180.0, 180.0)
      .Nested("intrinsics", intrinsics.Problems());
  return check.problems();
}

void CameraRotation(const SensorPlacement& sensor, double R_WC[9]) {
  // Camera axes in W: forward f = z_C, right r = x_C, down d = y_C (r x d = f).
  // Level camera with heading psi: f = (cos psi, sin psi, 0), r = (sin psi, -cos psi, 0),
  // d = (0, 0, -1).
  const double psi = sensor.yaw_deg * std::numbers::pi / 180.0;
  const Vec3 f0{std::cos(psi), std::sin(psi), 0.0};
  const Vec3 r0{std::sin(psi), -std::cos(psi), 0.0};
  const Vec3 d0{0.0, 0.0, -1.0};
  // Pitch theta about r (positive up): f1 = cos theta f0 - sin theta d0,
  // d1 = cos theta d0 + sin theta f0.
  const double theta = sensor.pitch_deg * std::numbers::pi / 180.0;
  const double ct = std::cos(theta);
  const double st = std::sin(theta);
  const Vec3 f1 = ct * f0 - st * d0;
  const Vec3 d1 = ct * d0 + st * f0;
  // Roll phi about f1 (positive: r turns toward d): r2 = cos phi r0 + sin phi d1,
  // d2 = cos phi d1 - sin phi r0.
  const double phi = sensor.roll_deg * std::numbers::pi / 180.0;
  const double cp = std::cos(phi);
  const double sp = std::sin(phi);
  const Vec3 r2 = cp * r0 + sp * d1;
  const Vec3 d2 = cp * d1 - sp * r0;
  // R_WC's columns are the camera axes x_C = r2, y_C = d2, z_C = f1.
  const Vec3 columns[3] = {r2, d2, f1};
  for (int col = 0; col < 3; ++col) {
    R_WC[0 * 3 + col] = columns[col].x;
    R_WC[1 * 3 + col] = columns[col].y;
    R_WC[2 * 3 + col] = columns[col].z;
  }
}

CameraFrame::CameraFrame(const SensorPlacement& sensor) : p_WC_m_(sensor.p_WC_m) {
  CameraRotation(sensor, R_WC_);
}

Vec3 CameraFrame::ToWorld(const Vec3& p_C_m) const {
  const double* R = R_WC_;
  return {p_WC_m_.x + R[0] * p_C_m.x + R[1] * p_C_m.y + R[2] * p_C_m.z,
          p_WC_m_.y + R[3] * p_C_m.x + R[4] * p_C_m.y + R[5] * p_C_m.z,
          p_WC_m_.z + R[6] * p_C_m.x + R[7] * p_C_m.y + R[8] * p_C_m.z};
}

Vec3 CameraFrame::ToCamera(const Vec3& p_W_m) const {
  const double* R = R_WC_;
  const Vec3 d = p_W_m - p_WC_m_;
  // p_C = R_WC^T (p_W - p_WC).
  return {R[0] * d.x + R[3] * d.y + R[6] * d.z, R[1] * d.x + R[4] * d.y + R[7] * d.z,
          R[2] * d.x + R[5] * d.y + R[8] * d.z};
}

Vec3 CameraToWorld(const SensorPlacement& sensor, const Vec3& p_C_m) {
  return CameraFrame(sensor).ToWorld(p_C_m);
}

Vec3 WorldToCamera(const SensorPlacement& sensor, const Vec3& p_W_m) {
  return CameraFrame(sensor).ToCamera(p_W_m);
}

}  // namespace trigait::core
