#include "harness/frame_writer.h"

#include <cstdio>
#include <exception>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <system_error>
#include <utility>
#include <vector>

namespace trigait::harness {
namespace {

// The preview's depth scale: the Kinect's valid range.
constexpr double kPreviewNearMm = 500.0;
constexpr double kPreviewFarMm = 4500.0;

}  // namespace

std::string FrameFileStem(std::uint64_t sequence) {
  char stem[32];
  std::snprintf(stem, sizeof stem, "%06llu", static_cast<unsigned long long>(sequence));
  return stem;
}

FrameWriter::FrameWriter(std::string frames_dir) : frames_dir_(std::move(frames_dir)) {}

void FrameWriter::Fail(const std::string& reason) {
  ++failed_;
  if (first_error_.empty()) first_error_ = reason;
}

void FrameWriter::Write(const std::string& sensor_name, const core::SensorFrame& frame) {
  const core::DepthImage& depth = frame.depth;
  const std::string dir = frames_dir_ + "/" + sensor_name;
  const std::string stem = dir + "/" + FrameFileStem(frame.sequence);
  if (depth.width_px <= 0 || depth.height_px <= 0 ||
      depth.depth_mm.size() !=
          static_cast<std::size_t>(depth.width_px) * static_cast<std::size_t>(depth.height_px)) {
    Fail(stem + ".png: the frame has no image");
    return;
  }
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) {
    Fail("cannot create the folder '" + dir + "': " + error.message());
    return;
  }
  try {
    // The Kinect's frame as it is: 16-bit millimetres (fast PNG compression: a run writes
    // thousands).
    const cv::Mat depth_mm(depth.height_px, depth.width_px, CV_16UC1,
                           const_cast<std::uint16_t*>(depth.depth_mm.data()));
    const std::vector<int> fast_png = {cv::IMWRITE_PNG_COMPRESSION, 1};
    if (!cv::imwrite(stem + ".png", depth_mm, fast_png)) {
      Fail("cannot write '" + stem + ".png'");
      return;
    }
    // The preview: 0.5 m -> 255 ... 4.5 m -> 0 (near is warm), colour-mapped; no data black.
    cv::Mat grey;
    const double scale = -255.0 / (kPreviewFarMm - kPreviewNearMm);
    depth_mm.convertTo(grey, CV_8UC1, scale, -scale * kPreviewFarMm);
    cv::Mat preview;
    cv::applyColorMap(grey, preview, cv::COLORMAP_TURBO);
    preview.setTo(cv::Scalar(0, 0, 0), depth_mm == 0);
    if (!cv::imwrite(stem + "_preview.png", preview, fast_png)) {
      Fail("cannot write '" + stem + "_preview.png'");
      return;
    }
  } catch (const std::exception& e) {  // cv::Exception: an encoder's own failure
    Fail(stem + ".png: " + e.what());
    return;
  }
  ++saved_;
}

}  // namespace trigait::harness
