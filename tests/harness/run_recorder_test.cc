#include "harness/run_recorder.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <malloc.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace trigait::harness {
namespace {

namespace fs = std::filesystem;

// A fresh, empty folder for one test.
std::string FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("run_recorder_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::string ReadText(const std::string& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

std::int64_t LineCount(const std::string& path) {
  std::ifstream file(path);
  std::int64_t lines = 0;
  std::string line;
  while (std::getline(file, line)) ++lines;
  return lines;
}

// While it lives, a write to a pipe without a reader fails with EPIPE instead of raising SIGPIPE.
class IgnoreSigpipe {
 public:
  IgnoreSigpipe() : previous_(std::signal(SIGPIPE, SIG_IGN)) {}
  ~IgnoreSigpipe() { std::signal(SIGPIPE, previous_); }
  IgnoreSigpipe(const IgnoreSigpipe&) = delete;
  IgnoreSigpipe& operator=(const IgnoreSigpipe&) = delete;

 private:
  void (*previous_)(int);
};

rig::FusedEstimate Estimate(core::JointId joint, const std::string& method, core::TimeNs time_ns,
                            const core::Vec3& p_W_m) {
  rig::FusedEstimate estimate;
  estimate.joint = joint;
  estimate.method = method;
  estimate.time_ns = time_ns;
  estimate.p_W_m = p_W_m;
  return estimate;
}

// The three files, row by row, in the documented formats; written as NAME.partial while the
// run goes and renamed at the end.
TEST(RunRecorderTest, StreamsEachRowToItsFileAndRenamesAtTheEnd) {
  const std::string dir = FreshDir("formats");
  RunRecorder recorder({"k1", "k2"}, {core::JointId::kHipLeft}, dir);
  const core::Vec3 truth{1.0, 2.0, 0.5};
  recorder.AddEstimate(
      Estimate(core::JointId::kHipLeft, "trilateration", 1'500'000'000, {1.003, 2.0, 0.5}), &truth);
  recorder.AddEstimate(Estimate(core::JointId::kKneeLeft, "single_k2", 1'560'000'000, {0, 0, 0}),
                       nullptr);
  rig::ReceptionRecord first;
  first.sensor = "k1";
  first.sequence = 7;
  first.receive_time_ns = 1'500'000'000;
  rig::ReceptionRecord second = first;
  second.sequence = 8;
  second.has_interval = true;
  second.interval_ms = 60.25;
  second.error_ms = 0.25;
  recorder.AddReception(first);
  recorder.AddReception(second);
  recorder.AddSyncSample(1, 0.5, -0.0125);
  EXPECT_TRUE(fs::exists(dir + "/trajectories.csv.partial"));
  EXPECT_FALSE(fs::exists(dir + "/trajectories.csv"));
  recorder.Finish();

  for (const char* name : {"trajectories.csv", "timing.csv", "sync.csv"}) {
    EXPECT_TRUE(fs::exists(dir + "/" + name)) << name;
    EXPECT_FALSE(fs::exists(dir + "/" + name + ".partial")) << name;
  }
  EXPECT_EQ(ReadText(dir + "/trajectories.csv"),
            "time_s,joint,method,x_mm,y_mm,z_mm,truth_x_mm,truth_y_mm,truth_z_mm\n"
            "1.500000,hip_left,trilateration,1003.000,2000.000,500.000,1000.000,2000.000,500.000\n"
            "1.560000,knee_left,single_k2,0.000,0.000,0.000,,,\n");
  EXPECT_EQ(ReadText(dir + "/timing.csv"),
            "sensor,sequence,interval_ms,error_ms,receive_time_s\n"
            "k1,7,,,1.500000\n"
            "k1,8,60.2500,0.2500,1.500000\n");
  EXPECT_EQ(ReadText(dir + "/sync.csv"),
            "true_time_s,sensor,sync_error_ms\n"
            "0.500000,k2,-0.012500\n");
  const RunMetrics& m = recorder.metrics();
  EXPECT_EQ(m.rows.at(RunFile::kTrajectories), 2);
  EXPECT_EQ(m.rows.at(RunFile::kTiming), 2);
  EXPECT_EQ(m.rows.at(RunFile::kSync), 1);
  EXPECT_EQ(m.lost_row_total(), 0);
  EXPECT_EQ(m.fused.at(core::JointId::kHipLeft), 1);
  EXPECT_EQ(m.accuracy.at("trilateration").all.count(), 1);
  EXPECT_EQ(m.accuracy.count("single_k2"), 0u);  // no truth, no accuracy
  recorder.Finish();                             // a second Finish changes nothing
  EXPECT_EQ(LineCount(dir + "/trajectories.csv"), 3);
}

// Far past the old in-memory cap of 1,000,000 estimates: every row is in the file, and the
// heap in use (glibc's mallinfo2, exact for the same program and inputs) does not grow with
// the rows (holding them would take ~100 bytes each, ~100 MB).
TEST(RunRecorderTest, AMillionAndMoreRowsInFlatMemory) {
  const std::string dir = FreshDir("million");
  RunRecorder recorder({"k1", "k2", "k3"}, {core::JointId::kHipLeft}, dir);
  constexpr std::int64_t kEstimates = 1'200'000;
  const core::Vec3 truth{1.0, 2.0, 0.5};
  std::size_t heap_after_warm_up = 0;
  for (std::int64_t i = 0; i < kEstimates; ++i) {
    if (i == 100'000) heap_after_warm_up = mallinfo2().uordblks;
    const auto joint = static_cast<core::JointId>(i % 6);
    recorder.AddEstimate(Estimate(joint, i % 4 == 0 ? "trilateration" : "single_k1", i * 15'000'000,
                                  {1.0 + 1e-6 * static_cast<double>(i % 7), 2.0, 0.5}),
                         &truth);
  }
  const std::size_t heap_at_end = mallinfo2().uordblks;
  recorder.Finish();
  EXPECT_LT(heap_at_end, heap_after_warm_up + 64 * 1024)
      << "the heap grew by " << (heap_at_end - heap_after_warm_up) << " bytes";
  EXPECT_EQ(LineCount(dir + "/trajectories.csv"), kEstimates + 1);
  EXPECT_EQ(recorder.metrics().rows.at(RunFile::kTrajectories), kEstimates);
  EXPECT_EQ(recorder.metrics().lost_row_total(), 0);
  EXPECT_EQ(recorder.metrics().accuracy.at("trilateration").all.count(), kEstimates / 4);
  std::int64_t fused = 0;
  for (const auto& [joint, count] : recorder.metrics().fused) fused += count;
  EXPECT_EQ(fused, kEstimates / 4);
}

// A full disk (the file is /dev/full): every row of that file is counted lost, with the
// reason; the other files are unaffected.
TEST(RunRecorderTest, RowsThatCannotBeWrittenAreCountedWithTheReason) {
  const std::string dir = FreshDir("full");
  ASSERT_EQ(symlink("/dev/full", (dir + "/trajectories.csv.partial").c_str()), 0);
  RunRecorder recorder({"k1"}, {}, dir);
  const core::Vec3 truth;
  for (int i = 0; i < 5000; ++i) {
    recorder.AddEstimate(Estimate(core::JointId::kHipLeft, "single_k1", i, {}), &truth);
  }
  recorder.AddSyncSample(0, 0.0, 0.001);
  recorder.Finish();
  const RunMetrics& m = recorder.metrics();
  EXPECT_EQ(m.lost_rows.at(RunFile::kTrajectories), 5000);
  EXPECT_EQ(m.lost_rows.at(RunFile::kSync), 0);
  EXPECT_EQ(m.lost_row_total(), 5000);
  ASSERT_EQ(m.write_errors.count(RunFile::kTrajectories), 1u);
  EXPECT_NE(m.write_errors.at(RunFile::kTrajectories).find("No space left on device"),
            std::string::npos)
      << m.write_errors.at(RunFile::kTrajectories);
  EXPECT_EQ(LineCount(dir + "/sync.csv"), 2);
  // The figures are kept all the same.
  EXPECT_EQ(m.accuracy.at("single_k1").all.count(), 5000);
}

// A write that fails after the file was opened and its header written (a pipe whose reader
// has gone, as a disk that fills up during the run): the rows of the buffer that failed and
// every later row are lost, exactly 5000 of 5000, with the reason. (With /dev/full above, the
// header fails already and no row ever reaches a buffer.)
TEST(RunRecorderTest, ARowBufferThatCannotBeWrittenLosesExactlyItsRows) {
  const std::string dir = FreshDir("broken_pipe");
  const std::string partial = dir + "/trajectories.csv.partial";
  ASSERT_EQ(mkfifo(partial.c_str(), 0600), 0);
  // A reader, so that the recorder's open does not block and its header goes into the pipe.
  const int reader = open(partial.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(reader, 0);
  const IgnoreSigpipe ignore_sigpipe;
  RunRecorder recorder({"k1"}, {}, dir);
  close(reader);
  ASSERT_EQ(recorder.metrics().write_errors.count(RunFile::kTrajectories), 0u);
  const core::Vec3 truth{1.0, 2.0, 0.5};
  // About 80 bytes a row: the first 64 KiB buffer fills after ~800 rows and fails.
  for (int i = 0; i < 5000; ++i) {
    recorder.AddEstimate(Estimate(core::JointId::kHipLeft, "single_k1", i, truth), &truth);
  }
  recorder.Finish();
  const RunMetrics& m = recorder.metrics();
  EXPECT_EQ(m.rows.at(RunFile::kTrajectories), 5000);
  EXPECT_EQ(m.lost_rows.at(RunFile::kTrajectories), 5000);
  EXPECT_EQ(m.lost_row_total(), 5000);
  ASSERT_EQ(m.write_errors.count(RunFile::kTrajectories), 1u);
  EXPECT_NE(m.write_errors.at(RunFile::kTrajectories).find("Broken pipe"), std::string::npos)
      << m.write_errors.at(RunFile::kTrajectories);
}

// A file that cannot be given its name at the end (its folder was removed during the run): none
// of its rows can be counted on, so all are lost, with the reason; for each of the three files.
TEST(RunRecorderTest, AFileThatCannotBeRenamedLosesAllItsRows) {
  const std::string dir = FreshDir("removed");
  RunRecorder recorder({"k1"}, {}, dir);
  const core::Vec3 truth{1.0, 2.0, 0.5};
  rig::ReceptionRecord reception;
  reception.sensor = "k1";
  for (int i = 0; i < 3; ++i) {
    recorder.AddEstimate(Estimate(core::JointId::kHipLeft, "single_k1", i, truth), &truth);
    recorder.AddReception(reception);
  }
  recorder.AddSyncSample(0, 0.0, 0.001);
  fs::remove_all(dir);
  recorder.Finish();
  const RunMetrics& m = recorder.metrics();
  EXPECT_EQ(m.lost_rows.at(RunFile::kTrajectories), 3);
  EXPECT_EQ(m.lost_rows.at(RunFile::kTiming), 3);
  EXPECT_EQ(m.lost_rows.at(RunFile::kSync), 1);
  ASSERT_EQ(m.write_errors.count(RunFile::kSync), 1u);
  EXPECT_NE(m.write_errors.at(RunFile::kSync).find("cannot rename " + dir + "/sync.csv.partial"),
            std::string::npos)
      << m.write_errors.at(RunFile::kSync);
}

// A folder that cannot be written: every row is lost and the reason names the file.
TEST(RunRecorderTest, AFolderThatCannotBeWrittenLosesEveryRowWithTheReason) {
  RunRecorder recorder({"k1"}, {}, "/nonexistent/folder");
  recorder.AddSyncSample(0, 0.0, 0.001);
  recorder.Finish();
  EXPECT_EQ(recorder.metrics().lost_rows.at(RunFile::kSync), 1);
  EXPECT_NE(recorder.metrics()
                .write_errors.at(RunFile::kSync)
                .find("cannot open /nonexistent/folder/sync.csv.partial"),
            std::string::npos);
}

// Rows of a sensor the recorder does not know are lost rows, not silently dropped.
TEST(RunRecorderTest, RowsOfAnUnknownSensorAreLost) {
  RunRecorder recorder({"k1"}, {}, "");
  rig::ReceptionRecord record;
  record.sensor = "k9";
  recorder.AddReception(record);
  recorder.AddSyncSample(3, 0.0, 0.0);
  recorder.Finish();
  EXPECT_EQ(recorder.metrics().lost_rows.at(RunFile::kTiming), 1);
  EXPECT_EQ(recorder.metrics().lost_rows.at(RunFile::kSync), 1);
  EXPECT_NE(recorder.metrics().write_errors.at(RunFile::kTiming).find("'k9'"), std::string::npos);
  // Without files, every known row is counted and none lost.
  RunRecorder figures_only({"k1"}, {}, "");
  figures_only.AddSyncSample(0, 0.0, 0.0);
  figures_only.Finish();
  EXPECT_EQ(figures_only.metrics().rows.at(RunFile::kSync), 1);
  EXPECT_EQ(figures_only.metrics().lost_row_total(), 0);
}

// TimingFigures on known errors: |error| <= 1 ms is within; a non-finite error is not added.
TEST(RunRecorderTest, TimingFiguresOnKnownErrors) {
  TimingFigures figures;
  EXPECT_EQ(figures.within_1ms_pct(), 0.0);
  EXPECT_EQ(figures.mean_abs_error_ms(), 0.0);
  for (const double error_ms : {0.5, -1.0, 1.0000001, -4.0, std::nan("")}) figures.Add(error_ms);
  EXPECT_EQ(figures.frames, 4);
  EXPECT_EQ(figures.within_1ms, 2);
  EXPECT_DOUBLE_EQ(figures.within_1ms_pct(), 50.0);
  EXPECT_DOUBLE_EQ(figures.max_error_ms, 4.0);
  EXPECT_DOUBLE_EQ(figures.mean_abs_error_ms(), (0.5 + 1.0 + 1.0000001 + 4.0) / 4.0);
}

}  // namespace
}  // namespace trigait::harness
