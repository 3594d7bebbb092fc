#pragma once
#include <memory>
#include <string>

#include "core/sensor_frame.h"

namespace trigait::core {

/// Which pixels of each frame's depth image the client will read, so that a driver that makes
/// its frames (the simulated sensor) can leave out the rest (DepthImage: the contract).
struct DepthDemand {
  /// kAll: every pixel. kAroundJoints: the window_px x window_px patch around each joint's
  /// pixel (centred at its rounded position, as the rig's measurement reads it). kNone: no
  /// pixel (the client takes the tracker's joints alone).
  enum class Kind { kAll, kAroundJoints, kNone } kind = Kind::kAll;
  int window_px = 0;
};

/// A depth sensor with a body tracker, as a client sees it (the fourth seam). Real: a Kinect
/// or OpenNI2 device (rig/drivers); simulated: a rendered mannequin (sim/). A client cannot
/// tell which it was given. Called only from the client's event-loop thread.
class SensorDriver {
 public:
  virtual ~SensorDriver() = default;

  /// The depth camera's intrinsics.
  virtual const CameraIntrinsics& intrinsics() const = 0;

  /// Returns the newest frame the host had received by `host_time_ns` (on the host clock the
  /// driver was given; not later than now), or nullptr if none yet. The driver keeps at least
  /// the last few frames, so asking for a moment up to 100 ms in the past works.
  /// Shared, not copied: a depth image is 434 KB, and its copy was a tenth of a simulated run.
  virtual std::shared_ptr<const SensorFrame> NewestFrameReceivedBy(TimeNs host_time_ns) = 0;

  /// What the client reads of each frame's depth image (kAll until called). A driver may
  /// deliver more than asked; real drivers deliver every pixel and need not override this.
  virtual void SetDepthDemand(const DepthDemand& demand) { (void)demand; }

  /// A short description for logs ("simulated k1", "kinect2 serial ...").
  virtual std::string Describe() const = 0;
};

}  // namespace trigait::core
