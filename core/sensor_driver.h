#pragma once
#include <optional>
#include <string>

#include "core/sensor_frame.h"

namespace trigait::core {

/// A depth sensor with a body tracker, as a client sees it (the fourth seam). Real: a Kinect
/// or OpenNI2 device (rig/drivers); simulated: a rendered mannequin (sim/). A client cannot
/// tell which it was given. Called only from the client's event-loop thread.
class SensorDriver {
 public:
  virtual ~SensorDriver() = default;

  /// The depth camera's intrinsics.
  virtual const CameraIntrinsics& intrinsics() const = 0;

  /// Returns the newest frame the host had received by `host_time_ns` (on the host clock the
  /// driver was given; not later than now), or nullopt if none yet. The driver keeps at least
  /// the last few frames, so asking for a moment up to 100 ms in the past works.
  virtual std::optional<SensorFrame> NewestFrameReceivedBy(TimeNs host_time_ns) = 0;

  /// A short description for logs ("simulated k1", "kinect2 serial ...").
  virtual std::string Describe() const = 0;
};

}  // namespace trigait::core
