#pragma once
// What a run produces, recorded as it goes: every estimate, reception and sync sample is
// written to its file (trajectories.csv, timing.csv, sync.csv) the moment it is made, and
// folded into running figures (counts, error statistics, timing, sync percentiles). Nothing is
// held per row, so a run of any length keeps every row in flat memory; a row that cannot be
// written is counted (RunMetrics::lost_rows), never dropped silently.
#include <array>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "core/joint.h"
#include "core/vec3.h"
#include "fusion/error_stats.h"
#include "fusion/quantile_sketch.h"
#include "gait/gait_analysis.h"
#include "rig/rig_server.h"

namespace trigait::harness {

/// The paper's timing metric over a set of receptions: |interval - design| per datagram.
struct TimingFigures {
  std::int64_t frames = 0;      ///< receptions with an interval (not a sensor's first)
  std::int64_t within_1ms = 0;  ///< of those, |error| <= 1 ms
  double max_error_ms = 0.0;    ///< the largest |error|
  double sum_abs_error_ms = 0.0;
  /// Adds one reception's error (interval minus the designed interval), ms. A non-finite
  /// error is not added.
  void Add(double error_ms);
  /// 100 within_1ms / frames (0 without frames).
  double within_1ms_pct() const;
  /// The mean |error| (0 without frames).
  double mean_abs_error_ms() const;
};

/// Accuracy of one method against ground truth: over all points and per point.
struct MethodAccuracy {
  fusion::ErrorStats all;
  std::map<core::JointId, fusion::ErrorStats> per_joint;
};

/// |synchronized clock - server clock| of the clients, ms: percentiles within 0.1 % (the
/// sketch's relative accuracy), the maximum and the count exactly.
struct SyncFigures {
  fusion::QuantileSketch abs_error_ms{1e-3, 1e-6};
};

/// The fused methods whose tracks gait is analysed from (results.json's gait reports the most
/// accurate of those present).
inline constexpr std::array<const char*, 4> kGaitMethods = {"filtered", "multiview",
                                                            "least_squares", "trilateration"};

/// One method's tracks of the hips and ankles, cycle by cycle, into gait analysis, and the
/// same of their ground truth (a cycle with all four joints makes a sample).
struct GaitTracks {
  gait::GaitAccumulator fused;
  gait::GaitAccumulator truth;
  bool has_truth = false;  ///< some sample had its truth (all in a simulation, none live)
  // The cycle being gathered: a bit per joint (hip left, hip right, ankle left, ankle right).
  std::int64_t cycle = 0;
  unsigned joints = 0;
  bool cycle_truth = true;
  double time_sum_s = 0.0;
  gait::GaitSample fused_sample;
  gait::GaitSample truth_sample;
  /// Adds the cycle gathered (if complete) to the analyses and starts `next_cycle`.
  void EndCycle(std::int64_t next_cycle);
};

/// The files a recorder writes, by kind.
enum class RunFile { kTrajectories, kTiming, kSync, kTrc };
inline constexpr std::array<RunFile, 4> kAllRunFiles = {RunFile::kTrajectories, RunFile::kTiming,
                                                        RunFile::kSync, RunFile::kTrc};
/// "trajectories.csv", "timing.csv", "sync.csv", "trajectories.trc".
const char* RunFileName(RunFile file);
/// The file's key in results.json `files`: "trajectories", "timing", "sync", "trc".
const char* RunFileKey(RunFile file);

/// Everything results.json reports of a run's rows, accumulated in constant memory.
struct RunMetrics {
  /// Trilateration estimates per point (every point the world tracks is listed, 0 if never).
  std::map<core::JointId, std::int64_t> fused;
  /// Per method, for the estimates that had a ground truth.
  std::map<std::string, MethodAccuracy> accuracy;
  /// Over every sensor's receptions, and per sensor (scenario order).
  TimingFigures timing;
  std::vector<TimingFigures> timing_per_sensor;
  /// Over every client's sync samples, and per client (scenario order).
  SyncFigures sync;
  std::vector<SyncFigures> sync_per_sensor;
  /// Whether the rows went to files at all (no folder: the figures alone).
  bool rows_written = false;
  /// Gait, per method of kGaitMethods (same order).
  std::array<GaitTracks, kGaitMethods.size()> gait;
  /// Rows made, by file (whether or not they could be written).
  std::map<RunFile, std::int64_t> rows;
  /// Rows that could not be written (the disk was full, ...), by file; and why, once per file.
  std::map<RunFile, std::int64_t> lost_rows;
  /// (A reception or sync sample of a sensor the recorder does not know is a lost row too.)
  std::map<RunFile, std::string> write_errors;

  /// Every lost row, of every file.
  std::int64_t lost_row_total() const;
};

/// Records one run. Thread: the run's (one thread).
class RunRecorder {
 public:
  /// Records for these sensors (scenario order) and world points. With a non-empty `out_dir`
  /// (which must exist) the rows are written to out_dir/<file>.partial as they come and each is
  /// renamed to out_dir/<file> by Finish(); with an empty one only the figures are kept.
  /// A file that cannot be opened counts its rows as lost (with the reason).
  RunRecorder(std::vector<std::string> sensor_names, const std::vector<core::JointId>& points,
              const std::string& out_dir);
  ~RunRecorder();
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  /// One estimate of the server, with its ground truth (nullptr when unknown: a real run).
  void AddEstimate(const rig::FusedEstimate& estimate, const core::Vec3* truth_W_m);
  /// One accepted measurement's reception record.
  void AddReception(const rig::ReceptionRecord& record);
  /// trajectories.trc (OpenSim's marker format): one frame per fusion cycle of `method`'s
  /// estimates (markers "<method>_<joint>"), beside the ground truth ("truth_<joint>"), at
  /// `rate_hz` (the cycle rate). Default: filtered at 1 / 60 ms. Before the first estimate.
  void ConfigureTrc(const std::string& method, double rate_hz);
  /// Client `sensor_index`'s synchronized clock minus the server's, sampled at `true_time_s`.
  void AddSyncSample(int sensor_index, double true_time_s, double error_ms);

  /// Flushes and closes the files and renames each .partial file to its name (a file whose
  /// close or rename fails counts its rows as lost). Called by the destructor if not before.
  void Finish();

  const RunMetrics& metrics() const { return metrics_; }
  const std::vector<std::string>& sensor_names() const { return sensor_names_; }

 private:
  struct OpenFile {
    std::FILE* stream = nullptr;
    std::string path;  // the final name; written as path + ".partial"
    bool failed = false;
    // Rows not yet written: their bytes and their number (a failed write loses exactly them).
    std::string buffer;
    std::int64_t buffered_rows = 0;
  };
  // A row of `file` is written (its file is open and has not failed).
  bool Writes(RunFile file) const;
  // Writes one row (with its newline) to `file`, or counts it lost (or only counts it, when
  // there are no files).
  void WriteRow(RunFile file, const char* row, std::size_t length);
  // Writes `open`'s buffer, or counts its rows lost.
  void WriteBuffer(RunFile file, OpenFile& open);
  // Counts `rows` of `file` as lost, keeping the first reason.
  void MarkLost(RunFile file, const std::string& reason, std::int64_t rows);
  int SensorIndex(const std::string& name) const;
  // The TRC frame gathered so far to its file (if it has a marker), and a fresh one.
  void EndTrcFrame(std::int64_t next_cycle);
  // trajectories.trc's header (at Finish: it counts the frames) ahead of its rows.
  void WriteTrcWithHeader(OpenFile& open);

  // trajectories.trc: the method, the rate, the points (marker order) and the frame gathered.
  std::string trc_method_ = "filtered";
  double trc_rate_hz_ = 1.0 / 0.06;
  std::vector<core::JointId> points_;
  std::int64_t trc_cycle_ = 0;
  std::int64_t trc_frames_ = 0;
  std::vector<bool> trc_has_;
  std::vector<core::Vec3> trc_fused_;
  std::vector<core::Vec3> trc_truth_;
  std::vector<bool> trc_has_truth_;
  double trc_time_sum_s_ = 0.0;
  int trc_estimates_ = 0;

  std::vector<std::string> sensor_names_;
  RunMetrics metrics_;
  std::map<RunFile, OpenFile> files_;
  bool finished_ = false;
};

}  // namespace trigait::harness
