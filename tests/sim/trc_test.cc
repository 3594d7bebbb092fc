#include "sim/trc.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace trigait::sim {
namespace {

std::string Write(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("trigait_trc_test_" + name);
  std::ofstream(path) << text;
  return path.string();
}

// As OpenSim's TRCFileAdapter writes it: trailing tabs, a blank line before the rows; a missing
// marker's fields empty.
const char* kOpenSimStyle =
    "PathFileType\t4\t(X/Y/Z)\twalk.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
    "OrigNumFrames\n"
    "100\t100\t2\t2\tmm\t100\t1\t2\n"
    "Frame#\tTime\tLASI\t\t\tRASI\t\t\t\n"
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\t\n"
    "\n"
    "1\t0.00\t10.5\t900\t-20\t\t\t\t\n"
    "2\t0.01\t11.5\t901\t-21\t210\t902\t-22\t\n";

TEST(TrcTest, ReadsOpenSimsLayout) {
  const TrcFile trc = ReadTrc(Write("ok.trc", kOpenSimStyle));
  EXPECT_DOUBLE_EQ(trc.data_rate_hz, 100.0);
  EXPECT_EQ(trc.units, "mm");
  EXPECT_DOUBLE_EQ(trc.metres_per_unit(), 0.001);
  ASSERT_EQ(trc.marker_names.size(), 2u);
  EXPECT_EQ(trc.MarkerIndex("RASI"), 1);
  EXPECT_EQ(trc.MarkerIndex("LPSI"), -1);
  ASSERT_EQ(trc.frames.size(), 2u);
  EXPECT_DOUBLE_EQ(trc.frames[1].time_s, 0.01);
  ASSERT_TRUE(trc.frames[0].markers[0].has_value());
  EXPECT_DOUBLE_EQ(trc.frames[0].markers[0]->x, 10.5);
  EXPECT_FALSE(trc.frames[0].markers[1].has_value());
  EXPECT_DOUBLE_EQ(trc.frames[1].markers[1]->z, -22.0);
}

// What is wrong, and on which line.
TEST(TrcTest, ABadFileNamesItsLine) {
  std::string text = kOpenSimStyle;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {std::string(kOpenSimStyle).replace(0, 12, "Path"), ":1: not a TRC file"},
      {std::string(kOpenSimStyle).replace(text.find("mm\t"), 2, "in"), ":3: Units 'in'"},
      {std::string(kOpenSimStyle).replace(text.find("100\t100\t2"), 9, "100\t100\t3"),
       "NumFrames says 3"},
      {std::string(kOpenSimStyle).replace(text.find("10.5"), 4, "ten"), ":7: X 'ten'"},
      {std::string(kOpenSimStyle) + "3\t0.02\t1\t2\n", ":9: 4 fields, expected 8"},
      {"PathFileType\t4\n", "the file ends in its header"},
  };
  for (const auto& [bad, expected] : cases) {
    try {
      static_cast<void>(ReadTrc(Write("bad.trc", bad)));
      ADD_FAILURE() << "accepted:\n" << bad;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos)
          << expected << " in " << e.what();
    }
  }
  EXPECT_THROW(static_cast<void>(ReadTrc("/nonexistent/walk.trc")), std::runtime_error);
}

}  // namespace
}  // namespace trigait::sim
