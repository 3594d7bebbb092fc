#pragma once
// `trigait run --save-frames`: every frame a simulated Kinect renders, as image files a person
// (or another tool) can open: DIR/<sensor>/<frame index>.png, the depth in whole millimetres
// (16-bit grey, 0 = no data, exactly the Kinect's uint16 frame), and <frame index>_preview.png
// beside it, colour-mapped for the eye (8-bit, OpenCV's turbo map over the valid range 0.5-4.5 m,
// near = red ... far = blue; no data black). Frame indices are the sensor's frame sequence
// numbers, zero-padded to six digits so that files sort in time order.
// A frame that cannot be written (a full disk, a folder that cannot be made) is counted and the
// first reason kept; the run goes on (nothing else is lost) and fails at the end, as a lost row
// does.
#include <cstdint>
#include <string>

#include "core/sensor_frame.h"

namespace trigait::harness {

class FrameWriter {
 public:
  /// Frames go under `frames_dir` (made when the first frame is written).
  explicit FrameWriter(std::string frames_dir);

  /// Writes `frame` of sensor `sensor_name` (both files); never throws.
  void Write(const std::string& sensor_name, const core::SensorFrame& frame);

  std::uint64_t saved() const { return saved_; }
  std::uint64_t failed() const { return failed_; }
  /// The first failure's reason (empty if none).
  const std::string& first_error() const { return first_error_; }
  const std::string& frames_dir() const { return frames_dir_; }

 private:
  void Fail(const std::string& reason);

  std::string frames_dir_;
  std::uint64_t saved_ = 0;
  std::uint64_t failed_ = 0;
  std::string first_error_;
};

/// The frame's file name without extension: the sequence number padded to six digits.
std::string FrameFileStem(std::uint64_t sequence);

}  // namespace trigait::harness
