#include "rig/drivers/openni2_driver.h"

#include <OpenNI.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace trigait::rig::drivers {

struct OpenNi2Driver::Device {
  openni::Device device;
  openni::VideoStream depth;
  bool depth_in_100_um = false;
};

namespace {

// OpenNI2 is process-wide: initialized by the first driver, shut down after the last.
int g_open_drivers = 0;

std::string OpenNiError(const std::string& what, const std::string& uri) {
  return "openni2 driver '" + uri + "': " + what + ": " + openni::OpenNI::getExtendedError();
}

}  // namespace

OpenNi2Driver::OpenNi2Driver(const OpenNi2Config& config, const core::Clock& host_clock)
    : config_(config), host_clock_(host_clock), device_(std::make_unique<Device>()) {
  if (!(config_.timestamp_unit_us > 0.0) || !std::isfinite(config_.timestamp_unit_us)) {
    throw std::runtime_error("openni2 driver '" + config_.uri +
                             "': timestamp_unit_us must be a positive number");
  }
  if (g_open_drivers == 0 && openni::OpenNI::initialize() != openni::STATUS_OK) {
    throw std::runtime_error(OpenNiError("OpenNI2 could not be initialized", config_.uri));
  }
  ++g_open_drivers;
  // From here on a failure must undo the count (the destructor does not run).
  try {
    const char* uri = config_.uri.empty() ? openni::ANY_DEVICE : config_.uri.c_str();
    if (device_->device.open(uri) != openni::STATUS_OK) {
      throw std::runtime_error(OpenNiError("cannot open", config_.uri));
    }
    if (device_->depth.create(device_->device, openni::SENSOR_DEPTH) != openni::STATUS_OK) {
      throw std::runtime_error(OpenNiError("no depth stream", config_.uri));
    }
    // A recording: by hand, once through.
    if (openni::PlaybackControl* playback = device_->device.getPlaybackControl()) {
      playback->setSpeed(-1.0f);
      playback->setRepeatEnabled(false);
      frame_count_ = playback->getNumberOfFrames(device_->depth);
    }
    const openni::VideoMode mode = device_->depth.getVideoMode();
    if (mode.getPixelFormat() != openni::PIXEL_FORMAT_DEPTH_1_MM &&
        mode.getPixelFormat() != openni::PIXEL_FORMAT_DEPTH_100_UM) {
      throw std::runtime_error("openni2 driver '" + config_.uri +
                               "': the depth stream is not in 1 mm or 100 um units");
    }
    device_->depth_in_100_um = mode.getPixelFormat() == openni::PIXEL_FORMAT_DEPTH_100_UM;
    // Pinhole intrinsics from the field of view: f = (size / 2) / tan(fov / 2).
    intrinsics_ = core::CameraIntrinsics::Pinhole();
    intrinsics_.width_px = mode.getResolutionX();
    intrinsics_.height_px = mode.getResolutionY();
    intrinsics_.fx_px =
        0.5 * intrinsics_.width_px /
        std::tan(0.5 * static_cast<double>(device_->depth.getHorizontalFieldOfView()));
    intrinsics_.fy_px =
        0.5 * intrinsics_.height_px /
        std::tan(0.5 * static_cast<double>(device_->depth.getVerticalFieldOfView()));
    intrinsics_.cx_px = 0.5 * (intrinsics_.width_px - 1);
    intrinsics_.cy_px = 0.5 * (intrinsics_.height_px - 1);
    if (device_->depth.start() != openni::STATUS_OK) {
      throw std::runtime_error(OpenNiError("the depth stream does not start", config_.uri));
    }
  } catch (...) {
    device_->depth.destroy();
    device_->device.close();
    if (--g_open_drivers == 0) openni::OpenNI::shutdown();
    throw;
  }
  opened_host_ns_ = host_clock_.NowNs();
}

OpenNi2Driver::~OpenNi2Driver() {
  device_->depth.stop();
  device_->depth.destroy();
  device_->device.close();
  if (--g_open_drivers == 0) openni::OpenNI::shutdown();
}

std::string OpenNi2Driver::Describe() const {
  return "openni2 " + (config_.uri.empty() ? std::string("(first device)") : config_.uri);
}

bool OpenNi2Driver::ReadNextFrame() {
  if (is_recording() && frames_read_ >= frame_count_) return false;  // the end: no wait
  // A recording has its next frame at once (manual stepping); a device, only when it is ready.
  int ready = 0;
  openni::VideoStream* streams[] = {&device_->depth};
  const int timeout_ms = is_recording() ? 2000 : 0;
  if (openni::OpenNI::waitForAnyStream(streams, 1, &ready, timeout_ms) != openni::STATUS_OK) {
    return false;
  }
  openni::VideoFrameRef frame;
  if (device_->depth.readFrame(&frame) != openni::STATUS_OK || !frame.isValid()) return false;
  ++frames_read_;
  // Its pixels in millimetres (a 100 um stream divided by 10), row by row.
  auto out = std::make_shared<core::SensorFrame>();
  out->sequence = static_cast<std::uint64_t>(frame.getFrameIndex());
  const std::uint64_t stamp = frame.getTimestamp();
  if (frames_read_ == 1) first_device_timestamp_ = stamp;
  last_device_timestamp_ = stamp;
  const double stamp_us = static_cast<double>(stamp) * config_.timestamp_unit_us;
  out->device_timestamp_ticks = static_cast<std::uint32_t>(
      static_cast<std::uint64_t>(std::llround(stamp_us / 125.0)) & 0xffffffffULL);
  // Received: a recording's frames at their device-time distance from the first, from the
  // moment the driver was opened; a device's now.
  out->host_receive_time_ns =
      is_recording()
          ? opened_host_ns_ + std::llround(static_cast<double>(stamp - first_device_timestamp_) *
                                           config_.timestamp_unit_us * 1e3)
          : host_clock_.NowNs();
  const int width = frame.getWidth();
  const int height = frame.getHeight();
  out->depth.width_px = width;
  out->depth.height_px = height;
  out->depth.depth_mm.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  const auto* pixels = static_cast<const openni::DepthPixel*>(frame.getData());
  const int stride = frame.getStrideInBytes() / static_cast<int>(sizeof(openni::DepthPixel));
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const openni::DepthPixel value = pixels[v * stride + u];
      out->depth.depth_mm[static_cast<std::size_t>(v * width + u)] =
          device_->depth_in_100_um ? static_cast<std::uint16_t>(value / 10) : value;
    }
  }
  next_ = std::move(out);
  return true;
}

std::shared_ptr<const core::SensorFrame> OpenNi2Driver::NewestFrameReceivedBy(
    core::TimeNs host_time_ns) {
  host_time_ns = std::min(host_time_ns, host_clock_.NowNs());
  // Every frame received by then joins the recent ones (a recording is read ahead by one).
  constexpr std::size_t kRecentFrames = 8;
  for (;;) {
    if (!next_ && !ReadNextFrame()) break;
    if (next_->host_receive_time_ns > host_time_ns) break;
    recent_.push_back(std::move(next_));
    next_ = nullptr;
    if (recent_.size() > kRecentFrames) recent_.pop_front();
  }
  // The newest of them received by the moment asked for.
  for (auto it = recent_.rbegin(); it != recent_.rend(); ++it) {
    if ((*it)->host_receive_time_ns <= host_time_ns) return *it;
  }
  return nullptr;
}

}  // namespace trigait::rig::drivers
