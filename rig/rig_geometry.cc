#include "rig/rig_geometry.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "rig/geometry_check.h"

namespace trigait::rig {
namespace {

double Dot(const core::Vec3& a, const core::Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
core::Vec3 Cross(const core::Vec3& a, const core::Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

}  // namespace

Eigen::Matrix3d CameraRotationMatrix(const core::SensorPlacement& placement) {
  double R[9];
  core::CameraRotation(placement, R);
  Eigen::Matrix3d R_WC;
  R_WC << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
  return R_WC;
}

double SensorDistance(const RigGeometry& geometry, int i, int j) {
  return (geometry.sensors.at(static_cast<std::size_t>(i)).p_WC_m -
          geometry.sensors.at(static_cast<std::size_t>(j)).p_WC_m)
      .Norm();
}

void ValidateRigGeometry(const RigGeometry& g) {
  // One set of rules for the loader and the server: rig/geometry_check.h.
  if (const std::string problem = CheckGeometry(g); !problem.empty()) {
    throw std::invalid_argument("rig geometry: " + problem);
  }
}

PlaneFrame MakePlaneFrame(const RigGeometry& g) {
  // x toward k2; y: the part of k1->k3 orthogonal to x; z = x cross y.
  PlaneFrame f;
  f.p_WT_m = g.sensors.at(0).p_WC_m;
  const core::Vec3 a = g.sensors.at(1).p_WC_m - f.p_WT_m;
  const core::Vec3 b = g.sensors.at(2).p_WC_m - f.p_WT_m;
  f.x_W = (1.0 / a.Norm()) * a;
  const core::Vec3 b_perp = b - Dot(b, f.x_W) * f.x_W;
  f.y_W = (1.0 / b_perp.Norm()) * b_perp;
  f.z_W = Cross(f.x_W, f.y_W);
  return f;
}

core::Vec3 PlaneFrame::ToWorld(const core::Vec3& p_T_m) const {
  return p_WT_m + p_T_m.x * x_W + p_T_m.y * y_W + p_T_m.z * z_W;
}

core::Vec3 PlaneFrame::ToFrame(const core::Vec3& p_W_m) const {
  const core::Vec3 d = p_W_m - p_WT_m;
  return {Dot(d, x_W), Dot(d, y_W), Dot(d, z_W)};
}

bool PointsOnPositiveZ(const RigGeometry& geometry, const PlaneFrame& frame) {
  // T's z is world up when z_W.z > 0; points above the plane are then on +z.
  const bool z_up = frame.z_W.z > 0.0;
  const bool above = geometry.point_side == PointSide::kAbovePlane;
  return z_up == above;
}

}  // namespace trigait::rig
