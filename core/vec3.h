#pragma once
#include <cmath>

namespace trigait::core {

/// A 3-vector of doubles for value types that cross module boundaries (core depends on the
/// standard library only; the math folders convert to Eigen). The frame and unit are in the
/// name of every variable of this type (p_WJ_m: joint J in world W, metres).
struct Vec3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;

  friend Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend Vec3 operator*(double s, const Vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
  friend bool operator==(const Vec3&, const Vec3&) = default;
  double Norm() const { return std::sqrt(x * x + y * y + z * z); }
  double Dot(const Vec3& b) const { return x * b.x + y * b.y + z * b.z; }
  Vec3 Cross(const Vec3& b) const {
    return {y * b.z - z * b.y, z * b.x - x * b.z, x * b.y - y * b.x};
  }
  bool IsFinite() const { return std::isfinite(x) && std::isfinite(y) && std::isfinite(z); }
};

}  // namespace trigait::core
