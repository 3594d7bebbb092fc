#include "harness/run_recorder.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <string_view>

namespace trigait::harness {
namespace {

// Rows are gathered into a buffer of about this size per file, then written in one call, so
// that a failed write says exactly which rows were lost (every row of that buffer).
constexpr std::size_t kWriteBufferBytes = 1 << 16;

const char* Header(RunFile file) {
  switch (file) {
    case RunFile::kTrajectories:
      return "time_s,joint,method,x_mm,y_mm,z_mm,truth_x_mm,truth_y_mm,truth_z_mm\n";
    case RunFile::kTiming:
      // The columns first, in its order; the receive time (server clock) last.
      return "sensor,sequence,interval_ms,error_ms,receive_time_s\n";
    case RunFile::kSync:
      return "true_time_s,sensor,sync_error_ms\n";
    case RunFile::kTrc:
      return "";  // written at Finish (it counts the frames): WriteTrcWithHeader
  }
  return "";
}

// OpenSim's frame (Y up) from the world's (z up): X = x, Y = z, Z = -y (a rotation).
core::Vec3 ToOpenSim(const core::Vec3& p_W_m) { return {p_W_m.x, p_W_m.z, -p_W_m.y}; }

// One CSV row, built with std::to_chars (fixed decimals: the digits printf's %.Nf gives, at a
// fifth of its cost, which was most of a render-free run).
class Row {
 public:
  Row& Fixed(double value, int decimals) {
    const auto result = std::to_chars(next(), end(), value, std::chars_format::fixed, decimals);
    size_ = result.ec == std::errc() ? static_cast<std::size_t>(result.ptr - buffer_) : size_;
    return *this;
  }
  Row& Signed(long long value) {
    const auto result = std::to_chars(next(), end(), value);
    size_ = result.ec == std::errc() ? static_cast<std::size_t>(result.ptr - buffer_) : size_;
    return *this;
  }
  Row& Unsigned(unsigned long long value) {
    const auto result = std::to_chars(next(), end(), value);
    size_ = result.ec == std::errc() ? static_cast<std::size_t>(result.ptr - buffer_) : size_;
    return *this;
  }
  Row& Text(std::string_view text) {
    const std::size_t length = std::min(text.size(), sizeof buffer_ - size_);
    std::memcpy(next(), text.data(), length);
    size_ += length;
    return *this;
  }
  Row& Char(char c) {
    if (size_ < sizeof buffer_) buffer_[size_++] = c;
    return *this;
  }
  const char* data() const { return buffer_; }
  std::size_t size() const { return size_; }

 private:
  char* next() { return buffer_ + size_; }
  char* end() { return buffer_ + sizeof buffer_; }
  char buffer_[320];
  std::size_t size_ = 0;
};

}  // namespace

const char* RunFileName(RunFile file) {
  switch (file) {
    case RunFile::kTrajectories:
      return "trajectories.csv";
    case RunFile::kTiming:
      return "timing.csv";
    case RunFile::kSync:
      return "sync.csv";
    case RunFile::kTrc:
      return "trajectories.trc";
  }
  return "";
}

const char* RunFileKey(RunFile file) {
  switch (file) {
    case RunFile::kTrajectories:
      return "trajectories";
    case RunFile::kTiming:
      return "timing";
    case RunFile::kSync:
      return "sync";
    case RunFile::kTrc:
      return "trc";
  }
  return "";
}

void TimingFigures::Add(double error_ms) {
  if (!std::isfinite(error_ms)) return;
  const double abs_error_ms = std::abs(error_ms);
  ++frames;
  if (abs_error_ms <= 1.0) ++within_1ms;
  max_error_ms = std::max(max_error_ms, abs_error_ms);
  sum_abs_error_ms += abs_error_ms;
}

double TimingFigures::within_1ms_pct() const {
  return frames == 0 ? 0.0 : 100.0 * static_cast<double>(within_1ms) / static_cast<double>(frames);
}

double TimingFigures::mean_abs_error_ms() const {
  return frames == 0 ? 0.0 : sum_abs_error_ms / static_cast<double>(frames);
}

std::int64_t RunMetrics::lost_row_total() const {
  std::int64_t total = 0;
  for (const auto& [file, count] : lost_rows) total += count;
  return total;
}

RunRecorder::RunRecorder(std::vector<std::string> sensor_names,
                         const std::vector<core::JointId>& points, const std::string& out_dir)
    : points_(points), sensor_names_(std::move(sensor_names)) {
  trc_has_.assign(points_.size(), false);
  trc_has_truth_.assign(points_.size(), false);
  trc_fused_.resize(points_.size());
  trc_truth_.resize(points_.size());
  // The figures: every point and sensor listed from the start.
  for (const core::JointId point : points) metrics_.fused[point] = 0;
  metrics_.timing_per_sensor.resize(sensor_names_.size());
  metrics_.sync_per_sensor.resize(sensor_names_.size());
  for (const RunFile file : kAllRunFiles) {
    metrics_.rows[file] = 0;
    metrics_.lost_rows[file] = 0;
  }
  if (out_dir.empty()) return;
  metrics_.rows_written = true;

  // The files, each written under a temporary name until Finish(); unbuffered by the C
  // library, buffered here (WriteRow).
  for (const RunFile file : kAllRunFiles) {
    OpenFile& open = files_[file];
    open.path = out_dir + "/" + RunFileName(file);
    const std::string partial = open.path + ".partial";
    open.stream = std::fopen(partial.c_str(), "wb");
    if (open.stream == nullptr) {
      open.failed = true;
      metrics_.write_errors[file] = "cannot open " + partial + ": " + std::strerror(errno);
      continue;
    }
    std::setvbuf(open.stream, nullptr, _IONBF, 0);
    const char* header = Header(file);
    if (std::fwrite(header, 1, std::strlen(header), open.stream) != std::strlen(header)) {
      open.failed = true;
      MarkLost(file, "cannot write " + partial + ": " + std::strerror(errno), 0);
    }
  }
}

RunRecorder::~RunRecorder() {
  if (!finished_) Finish();
}

void RunRecorder::MarkLost(RunFile file, const std::string& reason, std::int64_t rows) {
  metrics_.lost_rows[file] += rows;
  if (!metrics_.write_errors.count(file)) metrics_.write_errors[file] = reason;
}

bool RunRecorder::Writes(RunFile file) const {
  const auto open = files_.find(file);
  return open != files_.end() && !open->second.failed;
}

void RunRecorder::WriteRow(RunFile file, const char* row, std::size_t length) {
  ++metrics_.rows[file];
  const auto open = files_.find(file);
  if (open == files_.end()) return;  // no files: figures only
  if (open->second.failed) {
    ++metrics_.lost_rows[file];
    return;
  }
  OpenFile& target = open->second;
  target.buffer.append(row, length);
  ++target.buffered_rows;
  if (target.buffer.size() >= kWriteBufferBytes) WriteBuffer(file, target);
}

void RunRecorder::WriteBuffer(RunFile file, OpenFile& open) {
  // One write; if it fails every row in the buffer is lost.
  if (!open.buffer.empty() &&
      std::fwrite(open.buffer.data(), 1, open.buffer.size(), open.stream) != open.buffer.size()) {
    open.failed = true;
    MarkLost(file, "cannot write " + open.path + ".partial: " + std::strerror(errno),
             open.buffered_rows);
  }
  open.buffer.clear();
  open.buffered_rows = 0;
}

int RunRecorder::SensorIndex(const std::string& name) const {
  for (std::size_t i = 0; i < sensor_names_.size(); ++i) {
    if (sensor_names_[i] == name) return static_cast<int>(i);
  }
  return -1;
}

void GaitTracks::EndCycle(std::int64_t next_cycle) {
  if (joints == 0b1111U) {
    fused_sample.time_s = truth_sample.time_s = time_sum_s / 4.0;
    fused.Add(fused_sample);
    if (cycle_truth) truth.Add(truth_sample);
    has_truth = has_truth || cycle_truth;
  }
  cycle = next_cycle;
  joints = 0;
  cycle_truth = true;
  time_sum_s = 0.0;
}

namespace {

// The index of `method` in kGaitMethods, or -1 (by length first: this runs for every estimate).
int GaitMethodIndex(const std::string& method) {
  for (std::size_t i = 0; i < kGaitMethods.size(); ++i) {
    if (method.size() == std::char_traits<char>::length(kGaitMethods[i]) &&
        method == kGaitMethods[i]) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

// The slot of `joint` in a gait sample: 0 hip left, 1 hip right, 2 ankle left, 3 ankle right;
// -1 for the others.
int GaitSlot(core::JointId joint) {
  switch (joint) {
    case core::JointId::kHipLeft:
      return 0;
    case core::JointId::kHipRight:
      return 1;
    case core::JointId::kAnkleLeft:
      return 2;
    case core::JointId::kAnkleRight:
      return 3;
    default:
      return -1;
  }
}
core::Vec3& GaitJoint(gait::GaitSample& sample, int slot) {
  switch (slot) {
    case 0:
      return sample.hip_left_W_m;
    case 1:
      return sample.hip_right_W_m;
    case 2:
      return sample.ankle_left_W_m;
    default:
      return sample.ankle_right_W_m;
  }
}

}  // namespace

void RunRecorder::ConfigureTrc(const std::string& method, double rate_hz) {
  trc_method_ = method;
  trc_rate_hz_ = rate_hz;
}

void RunRecorder::EndTrcFrame(std::int64_t next_cycle) {
  if (trc_estimates_ > 0 && !Writes(RunFile::kTrc)) {
    ++trc_frames_;
    WriteRow(RunFile::kTrc, nullptr, 0);  // counted, not formatted: no file
  } else if (trc_estimates_ > 0) {
    // Frame#, time (the mean of the estimates'), then per marker X, Y, Z in metres (OpenSim's
    // frame), empty where the cycle has none; the fused markers, then the truth's.
    ++trc_frames_;
    std::string row;
    char number[32];
    const auto put = [&](double value, int decimals) {
      const auto result =
          std::to_chars(number, number + sizeof number, value, std::chars_format::fixed, decimals);
      row.append(number, result.ptr);
    };
    row += std::to_string(trc_frames_);
    row += '\t';
    put(trc_time_sum_s_ / trc_estimates_, 6);
    for (int truth = 0; truth < 2; ++truth) {
      for (std::size_t i = 0; i < points_.size(); ++i) {
        const bool has = truth == 1 ? trc_has_truth_[i] : trc_has_[i];
        const core::Vec3 p = ToOpenSim(truth == 1 ? trc_truth_[i] : trc_fused_[i]);
        for (const double value : {p.x, p.y, p.z}) {
          row += '\t';
          if (has) put(value, 5);
        }
      }
    }
    row += '\n';
    WriteRow(RunFile::kTrc, row.data(), row.size());
  }
  trc_cycle_ = next_cycle;
  trc_estimates_ = 0;
  trc_time_sum_s_ = 0.0;
  std::fill(trc_has_.begin(), trc_has_.end(), false);
  std::fill(trc_has_truth_.begin(), trc_has_truth_.end(), false);
}

void RunRecorder::AddEstimate(const rig::FusedEstimate& estimate, const core::Vec3* truth_W_m) {
  // trajectories.trc: the chosen method's estimates, gathered cycle by cycle.
  if (estimate.method.size() == trc_method_.size() && estimate.method == trc_method_) {
    const auto point = std::find(points_.begin(), points_.end(), estimate.joint);
    if (point != points_.end()) {
      if (estimate.cycle != trc_cycle_) EndTrcFrame(estimate.cycle);
      const auto i = static_cast<std::size_t>(point - points_.begin());
      if (!trc_has_[i]) {
        trc_has_[i] = true;
        trc_fused_[i] = estimate.p_W_m;
        if (truth_W_m != nullptr) {
          trc_has_truth_[i] = true;
          trc_truth_[i] = *truth_W_m;
        }
        trc_time_sum_s_ += core::NsToSeconds(estimate.time_ns);
        ++trc_estimates_;
      }
    }
  }

  // Gait: the hips and ankles of the fused methods, gathered cycle by cycle.
  if (const int slot = GaitSlot(estimate.joint); slot >= 0) {
    if (const int index = GaitMethodIndex(estimate.method); index >= 0) {
      GaitTracks& tracks = metrics_.gait[static_cast<std::size_t>(index)];
      if (estimate.cycle != tracks.cycle) tracks.EndCycle(estimate.cycle);
      const unsigned bit = 1U << static_cast<unsigned>(slot);
      if ((tracks.joints & bit) == 0) {
        tracks.joints |= bit;
        GaitJoint(tracks.fused_sample, slot) = estimate.p_W_m;
        if (truth_W_m != nullptr) {
          GaitJoint(tracks.truth_sample, slot) = *truth_W_m;
        } else {
          tracks.cycle_truth = false;
        }
        tracks.time_sum_s += core::NsToSeconds(estimate.time_ns);
      }
    }
  }
  // The figures: fused counts and, with a truth, the error statistics.
  // (A point some sensor reported is listed even when the trilateration never solved it.)
  metrics_.fused[estimate.joint] += estimate.method == "trilateration" ? 1 : 0;
  if (truth_W_m != nullptr) {
    const Eigen::Vector3d p_est(estimate.p_W_m.x, estimate.p_W_m.y, estimate.p_W_m.z);
    const Eigen::Vector3d p_true(truth_W_m->x, truth_W_m->y, truth_W_m->z);
    MethodAccuracy& accuracy = metrics_.accuracy[estimate.method];
    accuracy.all.Add(p_est, p_true);
    accuracy.per_joint[estimate.joint].Add(p_est, p_true);
  }
  // The row: time on the server's clock, the estimate and its truth (empty when unknown);
  // counted, not formatted, when there is no file (or it failed).
  if (!Writes(RunFile::kTrajectories)) {
    WriteRow(RunFile::kTrajectories, nullptr, 0);
    return;
  }
  Row row;
  row.Fixed(core::NsToSeconds(estimate.time_ns), 6).Char(',').Text(core::JointName(estimate.joint));
  row.Char(',').Text(estimate.method);
  for (const double mm : {estimate.p_W_m.x, estimate.p_W_m.y, estimate.p_W_m.z}) {
    row.Char(',').Fixed(mm * 1000.0, 3);
  }
  if (truth_W_m != nullptr) {
    for (const double mm : {truth_W_m->x, truth_W_m->y, truth_W_m->z}) {
      row.Char(',').Fixed(mm * 1000.0, 3);
    }
  } else {
    row.Text(",,,");
  }
  row.Char('\n');
  WriteRow(RunFile::kTrajectories, row.data(), row.size());
}

void RunRecorder::AddReception(const rig::ReceptionRecord& record) {
  const int sensor = SensorIndex(record.sensor);
  if (sensor < 0) {
    ++metrics_.rows[RunFile::kTiming];
    MarkLost(RunFile::kTiming, "a reception of the unknown sensor '" + record.sensor + "'", 1);
    return;
  }
  // The timing figures of the receptions that have an interval.
  if (record.has_interval) {
    metrics_.timing.Add(record.error_ms);
    metrics_.timing_per_sensor[static_cast<std::size_t>(sensor)].Add(record.error_ms);
  }
  // The row; a client's first datagram has no interval to measure.
  if (!Writes(RunFile::kTiming)) {
    WriteRow(RunFile::kTiming, nullptr, 0);
    return;
  }
  Row row;
  row.Text(record.sensor).Char(',').Signed(record.sequence).Char(',');
  if (record.has_interval) {
    row.Fixed(record.interval_ms, 4).Char(',').Fixed(record.error_ms, 4).Char(',');
  } else {
    row.Text(",,");
  }
  row.Fixed(core::NsToSeconds(record.receive_time_ns), 6).Char('\n');
  WriteRow(RunFile::kTiming, row.data(), row.size());
}

void RunRecorder::AddSyncSample(int sensor_index, double true_time_s, double error_ms) {
  if (sensor_index < 0 || static_cast<std::size_t>(sensor_index) >= sensor_names_.size()) {
    ++metrics_.rows[RunFile::kSync];
    MarkLost(RunFile::kSync, "a sync sample of the unknown sensor " + std::to_string(sensor_index),
             1);
    return;
  }
  metrics_.sync.abs_error_ms.Add(std::abs(error_ms));
  metrics_.sync_per_sensor[static_cast<std::size_t>(sensor_index)].abs_error_ms.Add(
      std::abs(error_ms));
  if (!Writes(RunFile::kSync)) {
    WriteRow(RunFile::kSync, nullptr, 0);
    return;
  }
  Row row;
  row.Fixed(true_time_s, 6).Char(',').Text(sensor_names_[static_cast<std::size_t>(sensor_index)]);
  row.Char(',').Fixed(error_ms, 6).Char('\n');
  WriteRow(RunFile::kSync, row.data(), row.size());
}

void RunRecorder::Finish() {
  if (finished_) return;
  finished_ = true;
  // The last TRC frame; the last cycle's gait samples, and what the analyses still hold.
  EndTrcFrame(trc_cycle_ + 1);
  for (GaitTracks& tracks : metrics_.gait) {
    tracks.EndCycle(tracks.cycle + 1);
    tracks.fused.Finish();
    tracks.truth.Finish();
  }
  for (auto& [file, open] : files_) {
    if (open.stream == nullptr) continue;
    const std::string partial = open.path + ".partial";
    // What is still buffered, then close and give the file its name. If the file cannot be
    // closed or renamed, none of its rows can be counted on.
    if (!open.failed) WriteBuffer(file, open);
    const bool closed = std::fclose(open.stream) == 0;
    open.stream = nullptr;
    const std::string close_error = closed ? "" : std::strerror(errno);
    // trajectories.trc gets its header now; one that failed is not left without it.
    if (file == RunFile::kTrc) {
      if (closed && !open.failed) {
        WriteTrcWithHeader(open);
        continue;
      }
      std::remove(partial.c_str());
      if (!closed) {
        open.failed = true;
        MarkLost(file, "cannot close " + partial + ": " + close_error,
                 metrics_.rows[file] - metrics_.lost_rows[file]);
      }
      continue;
    }
    const bool renamed = std::rename(partial.c_str(), open.path.c_str()) == 0;
    if (!closed || !renamed) {
      open.failed = true;
      const std::string reason =
          !closed ? "cannot close " + partial + ": " + close_error
                  : "cannot rename " + partial + " to " + open.path + ": " + std::strerror(errno);
      MarkLost(file, reason, metrics_.rows[file] - metrics_.lost_rows[file]);
    }
  }
}

void RunRecorder::WriteTrcWithHeader(OpenFile& open) {
  // OpenSim's TRC header (as its TRCFileAdapter writes it: tab-separated, a blank line before
  // the rows), then the rows the run wrote to the .partial file; renamed when whole.
  const std::string rows_path = open.path + ".partial";
  const std::string whole_path = open.path + ".whole.partial";
  const auto fail = [&](const std::string& reason) {
    open.failed = true;
    MarkLost(RunFile::kTrc, reason,
             metrics_.rows[RunFile::kTrc] - metrics_.lost_rows[RunFile::kTrc]);
    std::remove(whole_path.c_str());
    std::remove(rows_path.c_str());
  };
  std::FILE* rows = std::fopen(rows_path.c_str(), "rb");
  std::FILE* whole = std::fopen(whole_path.c_str(), "wb");
  if (rows == nullptr || whole == nullptr) {
    if (rows != nullptr) std::fclose(rows);
    if (whole != nullptr) std::fclose(whole);
    fail("cannot open " + (rows == nullptr ? rows_path : whole_path) + ": " + std::strerror(errno));
    return;
  }
  char rate[32];
  std::snprintf(rate, sizeof rate, "%.6g", trc_rate_hz_);
  const std::string frames = std::to_string(trc_frames_);
  std::string header = "PathFileType\t4\t(X/Y/Z)\t" + std::string(RunFileName(RunFile::kTrc)) +
                       "\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t"
                       "OrigDataStartFrame\tOrigNumFrames\n" +
                       rate + "\t" + rate + "\t" + frames + "\t" +
                       std::to_string(2 * points_.size()) + "\tm\t" + rate + "\t1\t" + frames +
                       "\nFrame#\tTime\t";
  std::string axes = "\t\t";
  std::size_t column = 0;
  for (const char* prefix : {"", "truth_"}) {
    for (const core::JointId point : points_) {
      const std::string name = (*prefix != '\0' ? std::string(prefix) : trc_method_ + "_") +
                               std::string(core::JointName(point));
      header += name + "\t\t\t";
      ++column;
      for (const char axis : {'X', 'Y', 'Z'}) axes += axis + std::to_string(column) + "\t";
    }
  }
  header += "\n" + axes + "\n\n";
  bool ok = std::fwrite(header.data(), 1, header.size(), whole) == header.size();
  char buffer[1 << 16];
  std::size_t read = 0;
  while (ok && (read = std::fread(buffer, 1, sizeof buffer, rows)) > 0) {
    ok = std::fwrite(buffer, 1, read, whole) == read;
  }
  const std::string write_error = std::strerror(errno);
  ok = ok && std::ferror(rows) == 0;
  std::fclose(rows);
  ok = std::fclose(whole) == 0 && ok;
  if (!ok) {
    fail("cannot write " + whole_path + ": " + write_error);
    return;
  }
  if (std::rename(whole_path.c_str(), open.path.c_str()) != 0) {
    fail("cannot rename " + whole_path + " to " + open.path + ": " + std::strerror(errno));
    return;
  }
  std::remove(rows_path.c_str());
}

}  // namespace trigait::harness
