#pragma once
// What a depth-sensor driver hands to a client: exactly what a real Kinect v2 driver gives
// (uint16 depth in whole mm with 0 = no return, a device timestamp, a frame counter whose gaps
// are drops, and the SDK body tracker's joints), whether the sensor is real or simulated.
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/joint.h"
#include "core/time.h"
#include "core/vec3.h"

namespace trigait::core {

/// A rectangle of pixels, bounds included: columns u0..u1, rows v0..v1.
struct PixelRect {
  int u0 = 0, v0 = 0, u1 = -1, v1 = -1;

  bool Empty() const { return u1 < u0 || v1 < v0; }
  bool Contains(int u_px, int v_px) const {
    return u_px >= u0 && u_px <= u1 && v_px >= v0 && v_px <= v1;
  }
  bool Contains(const PixelRect& other) const {
    return other.Empty() || (Contains(other.u0, other.v0) && Contains(other.u1, other.v1));
  }
  /// This rectangle grown by `margin_px` on every side, then cut to a width x height image.
  PixelRect Grown(int margin_px, int width_px, int height_px) const;
  /// The smallest rectangle holding both.
  PixelRect Union(const PixelRect& other) const;
  /// The whole width x height image.
  static PixelRect Whole(int width_px, int height_px) {
    return {0, 0, width_px - 1, height_px - 1};
  }
};

/// One depth image, row-major, row 0 at the top, uint16 millimetres, 0 = no return.
/// A real sensor delivers every pixel. A driver told that its client reads only some pixels
/// (SensorDriver::SetDepthDemand) may deliver only those: then `windows` lists the pixels it
/// produced (every pixel outside them is 0), or the image is empty (0 x 0) when the client
/// reads none. Empty `windows` with a non-empty image: every pixel was produced.
struct DepthImage {
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint16_t> depth_mm;
  std::vector<PixelRect> windows;

  std::uint16_t At(int u_px, int v_px) const {
    return depth_mm[static_cast<std::size_t>(v_px) * static_cast<std::size_t>(width_px) +
                    static_cast<std::size_t>(u_px)];
  }
};

/// The Kinect SDK's joint tracking states.
enum class TrackingState : std::uint8_t { kNotTracked = 0, kInferred = 1, kTracked = 2 };

/// One joint of the body tracker's skeleton.
struct TrackedJoint {
  JointId joint = JointId::kHipLeft;
  TrackingState state = TrackingState::kNotTracked;
  /// Position in depth-image pixels (sub-pixel, like the SDK's DepthSpacePoint).
  double u_px = 0.0;
  double v_px = 0.0;
  /// Position in the camera frame C (x right, y down, z along the optical axis), metres.
  Vec3 p_CJ_m;
};

/// A device timestamp tick: 0.125 ms (libfreenect2; frames are 266 or 267 ticks apart).
inline constexpr TimeNs kDeviceTickNs = 125'000;

/// One depth frame and the body frame computed from it.
struct SensorFrame {
  /// Device frame counter; a gap means frames were dropped.
  std::uint64_t sequence = 0;
  /// Device clock in 0.125 ms ticks (independent per sensor, wraps at 2^32).
  std::uint32_t device_timestamp_ticks = 0;
  /// When the host received the frame from the device, on the host's clock.
  TimeNs host_receive_time_ns = 0;
  DepthImage depth;
  /// The tracked body's joints (empty when no body is in view).
  std::vector<TrackedJoint> joints;
};

}  // namespace trigait::core
