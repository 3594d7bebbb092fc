#include "rig/rig_geometry.h"

#include <cmath>
#include <numbers>

namespace trigait::rig {

void CameraRotation(const SensorPlacement& sensor, double R_WC[9]) {
  // Camera axes in W for a horizontal camera with heading psi:
  //   z_C = (cos psi, sin psi, 0), x_C = (sin psi, -cos psi, 0) (image right), y_C = (0, 0, -1).
  const double psi = sensor.yaw_deg * std::numbers::pi / 180.0;
  const double c = std::cos(psi);
  const double s = std::sin(psi);
  const double columns[3][3] = {{s, -c, 0.0}, {0.0, 0.0, -1.0}, {c, s, 0.0}};
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) R_WC[row * 3 + col] = columns[col][row];
  }
}

core::Vec3 CameraToWorld(const SensorPlacement& sensor, const core::Vec3& p_C_m) {
  double R[9];
  CameraRotation(sensor, R);
  return {sensor.p_WC_m.x + R[0] * p_C_m.x + R[1] * p_C_m.y + R[2] * p_C_m.z,
          sensor.p_WC_m.y + R[3] * p_C_m.x + R[4] * p_C_m.y + R[5] * p_C_m.z,
          sensor.p_WC_m.z + R[6] * p_C_m.x + R[7] * p_C_m.y + R[8] * p_C_m.z};
}

core::Vec3 WorldToCamera(const SensorPlacement& sensor, const core::Vec3& p_W_m) {
  double R[9];
  CameraRotation(sensor, R);
  const core::Vec3 d = p_W_m - sensor.p_WC_m;
  // p_C = R_WC^T (p_W - p_WC).
  return {R[0] * d.x + R[3] * d.y + R[6] * d.z, R[1] * d.x + R[4] * d.y + R[7] * d.z,
          R[2] * d.x + R[5] * d.y + R[8] * d.z};
}

}  // namespace trigait::rig
