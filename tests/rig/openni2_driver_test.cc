// The openni2 driver (rig/drivers/openni2_driver.h) on a real recording: data/openni/
// 3dj_test.oni (12 depth frames of a room, from a Kinect-v1-class sensor), through Debian's
// OpenNI2 and its file driver. Frame count, timestamps, resolution, intrinsics and depth
// statistics; the stream's end; a missing file's error.
#include "rig/drivers/openni2_driver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace trigait::rig::drivers {
namespace {

const std::string kRecording = std::string(TRIGAIT_SOURCE_DIR) + "/data/openni/3dj_test.oni";

// A host clock the test moves by hand.
class ManualClock : public core::Clock {
 public:
  core::TimeNs NowNs() const override { return now_ns; }
  core::TimeNs now_ns = 1'000'000'000;
};

TEST(OpenNi2DriverTest, TheRecordingPlaysFrameByFrameWithItsTimestamps) {
  ManualClock clock;
  OpenNi2Driver driver({kRecording, 1.0}, clock);
  EXPECT_TRUE(driver.is_recording());
  ASSERT_EQ(driver.frame_count(), 12);
  // 640 x 480; the field of view 58.1 x 45.3 deg of a PrimeSense sensor: f about 575 px.
  const core::CameraIntrinsics& k = driver.intrinsics();
  EXPECT_EQ(k.width_px, 640);
  EXPECT_EQ(k.height_px, 480);
  EXPECT_NEAR(k.fx_px, 575.0, 10.0);
  EXPECT_NEAR(k.fy_px, 575.0, 10.0);
  EXPECT_FALSE(k.HasDistortion());
  EXPECT_TRUE(k.Problems().empty());
  // Step through it: each frame received at its device-time distance from the first.
  std::vector<std::uint64_t> sequences;
  std::vector<core::TimeNs> received;
  for (int step = 0; step < 40 && sequences.size() < 12; ++step) {
    clock.now_ns += 10'000'000;  // 10 ms
    const auto frame = driver.NewestFrameReceivedBy(clock.now_ns);
    if (!frame || (!sequences.empty() && frame->sequence == sequences.back())) continue;
    sequences.push_back(frame->sequence);
    received.push_back(frame->host_receive_time_ns);
    EXPECT_LE(frame->host_receive_time_ns, clock.now_ns);
    // Plausible depth: most pixels valid, a room's distances (0.5-5 m).
    ASSERT_EQ(frame->depth.width_px, 640);
    ASSERT_EQ(frame->depth.height_px, 480);
    double sum_mm = 0.0;
    int valid = 0;
    for (const std::uint16_t d : frame->depth.depth_mm) {
      if (d == 0) continue;
      ++valid;
      sum_mm += d;
      EXPECT_GE(d, 500);
      EXPECT_LE(d, 5000);
    }
    EXPECT_GT(valid, 640 * 480 * 70 / 100);     // measured: 76-77 %
    EXPECT_NEAR(sum_mm / valid, 2590.0, 50.0);  // measured: 2586-2593 mm
  }
  ASSERT_EQ(sequences.size(), 12u);
  for (std::size_t i = 1; i < sequences.size(); ++i) {
    EXPECT_EQ(sequences[i], sequences[i - 1] + 1);
    // 30 fps: 33.37 ms apart on the device clock (microseconds), so on the host's.
    EXPECT_NEAR(static_cast<double>(received[i] - received[i - 1]), 33.37e6, 0.05e6) << i;
  }
  EXPECT_TRUE(driver.end_of_stream());
  EXPECT_EQ(driver.last_device_timestamp(), 378'742u);
  // After the end: the last frame, ageing.
  clock.now_ns += 1'000'000'000;
  const auto last = driver.NewestFrameReceivedBy(clock.now_ns);
  ASSERT_NE(last, nullptr);
  EXPECT_EQ(last->sequence, sequences.back());
  // A moment before the first frame: none.
  EXPECT_EQ(driver.NewestFrameReceivedBy(0), nullptr);
}

TEST(OpenNi2DriverTest, AMissingFileIsAClearError) {
  ManualClock clock;
  try {
    OpenNi2Driver driver({"/nonexistent/recording.oni", 1.0}, clock);
    FAIL() << "opened a file that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/recording.oni"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(OpenNi2Driver({kRecording, 0.0}, clock), std::runtime_error);
  // A driver opened after a failure works (OpenNI2's set-up was undone and redone).
  OpenNi2Driver again({kRecording, 1.0}, clock);
  EXPECT_EQ(again.frame_count(), 12);
}

}  // namespace
}  // namespace trigait::rig::drivers
