#include "harness/frame_writer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

namespace trigait::harness {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("frame_writer_" + name);
  fs::remove_all(dir);
  return dir;
}

// A 4 x 3 frame: a near pixel (0.5 m), a far one (4.5 m), one without data, one past the
// range (6 m), and a ramp.
core::SensorFrame TestFrame(std::uint64_t sequence) {
  core::SensorFrame frame;
  frame.sequence = sequence;
  frame.depth.width_px = 4;
  frame.depth.height_px = 3;
  frame.depth.depth_mm = {500, 4500, 0, 6000, 1000, 1500, 2000, 2500, 3000, 3500, 4000, 65535};
  return frame;
}

// The 16-bit PNG holds the frame's millimetres exactly; the preview is 8-bit colour, black
// where there is no data, and tells near from far.
TEST(FrameWriterTest, WritesTheDepthExactlyAndAColourPreview) {
  const fs::path dir = FreshDir("exact");
  FrameWriter writer(dir.string());
  writer.Write("k1", TestFrame(42));
  ASSERT_EQ(writer.saved(), 1u) << writer.first_error();
  EXPECT_EQ(writer.failed(), 0u);
  const cv::Mat depth = cv::imread((dir / "k1" / "000042.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(depth.type(), CV_16UC1);
  ASSERT_EQ(depth.cols, 4);
  ASSERT_EQ(depth.rows, 3);
  const core::SensorFrame expected = TestFrame(42);
  for (int v = 0; v < 3; ++v) {
    for (int u = 0; u < 4; ++u) {
      EXPECT_EQ(depth.at<std::uint16_t>(v, u), expected.depth.At(u, v)) << u << "," << v;
    }
  }
  const cv::Mat preview =
      cv::imread((dir / "k1" / "000042_preview.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(preview.type(), CV_8UC3);
  EXPECT_EQ(preview.at<cv::Vec3b>(0, 2), cv::Vec3b(0, 0, 0));  // no data: black
  EXPECT_NE(preview.at<cv::Vec3b>(0, 0), preview.at<cv::Vec3b>(0, 1));  // near != far
  EXPECT_NE(preview.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));
  // Past the range: the far end's colour, not black (there is data).
  EXPECT_EQ(preview.at<cv::Vec3b>(0, 3), preview.at<cv::Vec3b>(0, 1));
}

// File names sort in time order: six digits.
TEST(FrameWriterTest, FileNamesArePaddedFrameIndices) {
  EXPECT_EQ(FrameFileStem(0), "000000");
  EXPECT_EQ(FrameFileStem(1234), "001234");
  EXPECT_EQ(FrameFileStem(12345678), "12345678");
}

// A frame that cannot be written is counted with its reason; nothing throws, and frames that
// can be written still are.
TEST(FrameWriterTest, AFrameThatCannotBeWrittenIsCountedNotThrown) {
  const fs::path dir = FreshDir("blocked");
  fs::create_directories(dir);
  std::ofstream(dir / "k2") << "a file where the folder should be";
  FrameWriter writer(dir.string());
  writer.Write("k2", TestFrame(1));
  writer.Write("k2", TestFrame(2));
  writer.Write("k3", TestFrame(3));
  EXPECT_EQ(writer.failed(), 2u);
  EXPECT_EQ(writer.saved(), 1u);
  EXPECT_NE(writer.first_error().find("k2"), std::string::npos) << writer.first_error();
  EXPECT_TRUE(fs::exists(dir / "k3" / "000003.png"));
  // A frame without an image is refused the same way.
  core::SensorFrame empty;
  writer.Write("k3", empty);
  EXPECT_EQ(writer.failed(), 3u);
}

}  // namespace
}  // namespace trigait::harness
