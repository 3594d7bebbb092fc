#pragma once
// The `openni2` sensor driver: a depth device or an .oni recording through Debian's OpenNI2
// (libopenni2 2.2; ../shared/DRIVERS.md). Depth only: uint16 millimetres at the stream's
// resolution (PIXEL_FORMAT_DEPTH_1_MM; a 100 um stream is converted), the device timestamp in
// timestamp_unit_us units (OpenNI2's own drivers: microseconds; libfreenect2's Kinect v2 driver
// passes 0.125 ms ticks through: 125), intrinsics from the stream's field of view (pinhole,
// principal point at the centre, no distortion). A recording is stepped by hand (playback speed
// -1: as fast as asked, deterministic), its first frame received when the driver was opened and
// each next one its device-time interval later, on the host clock; after the last frame the
// newest one ages (the client counts it missing) and end_of_stream() says so. OpenNI2 has no
// body tracker: frames carry no joints (a joint source is issue 13's next part).
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "core/clock.h"
#include "core/sensor_driver.h"

namespace trigait::rig::drivers {

struct OpenNi2Config {
  /// A device URI ("" : the first device) or an .oni file's path.
  std::string uri;
  /// One device timestamp unit, in microseconds (OpenNI2's drivers: 1; libfreenect2's: 125).
  double timestamp_unit_us = 1.0;
};

class OpenNi2Driver : public core::SensorDriver {
 public:
  /// Opens the device or recording and starts its depth stream. Throws std::runtime_error
  /// naming the URI and OpenNI2's own message (no such file, no device, no depth stream).
  OpenNi2Driver(const OpenNi2Config& config, const core::Clock& host_clock);
  ~OpenNi2Driver() override;
  OpenNi2Driver(const OpenNi2Driver&) = delete;
  OpenNi2Driver& operator=(const OpenNi2Driver&) = delete;

  const core::CameraIntrinsics& intrinsics() const override { return intrinsics_; }
  std::shared_ptr<const core::SensorFrame> NewestFrameReceivedBy(
      core::TimeNs host_time_ns) override;
  std::string Describe() const override;

  /// A recording: its frame count (0 for a live device).
  int frame_count() const { return frame_count_; }
  bool is_recording() const { return frame_count_ > 0; }
  /// A recording's last frame has been read.
  bool end_of_stream() const { return frames_read_ >= frame_count_ && is_recording(); }
  /// A frame's device timestamp as OpenNI2 gave it, raw units (for the tests and `record`).
  std::uint64_t last_device_timestamp() const { return last_device_timestamp_; }

 private:
  struct Device;  // OpenNI2's objects (kept out of this header)
  // Reads the next frame (a recording: the next one by hand; a device: whatever is ready);
  // false when there is none.
  bool ReadNextFrame();

  OpenNi2Config config_;
  const core::Clock& host_clock_;
  std::unique_ptr<Device> device_;
  core::CameraIntrinsics intrinsics_;
  int frame_count_ = 0;
  int frames_read_ = 0;
  core::TimeNs opened_host_ns_ = 0;
  std::uint64_t first_device_timestamp_ = 0;
  std::uint64_t last_device_timestamp_ = 0;
  // The frame read ahead of the query (a recording), and the last few received (a query may
  // ask for a moment up to 100 ms back: SensorDriver's contract).
  std::shared_ptr<core::SensorFrame> next_;
  std::deque<std::shared_ptr<const core::SensorFrame>> recent_;
};

}  // namespace trigait::rig::drivers
