#pragma once
// Gait parameters from joint trajectories (hips and ankles in the world W, z up, metres):
// the walk cut into straight passes (turns and standing excluded, and counted), each foot's
// heel strikes and toe-offs by the coordinate method of Zeni et al. (2008, "Two simple methods
// for determining gait events during treadmill and overground walking using kinematic data",
// Gait & Posture 27(4)): a heel strike where the foot is furthest ahead of the pelvis along the
// walking direction, a toe-off where it is furthest behind (here the ankle's centre stands for
// the heel and toe markers, and the hips' midpoint for the sacrum, as with a Kinect skeleton);
// then steps (one foot's strike to the other's), strides (a foot's strike to its next), their
// lengths, times and width, the stance share, cadence and speed.
// GaitAccumulator takes the samples as a session streams them and keeps one pass's samples at a
// time (and the steps and strides found), so a long session needs little memory.
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/vec3.h"

namespace trigait::gait {

/// The joints gait needs at one time.
struct GaitSample {
  double time_s = 0.0;
  core::Vec3 hip_left_W_m;
  core::Vec3 hip_right_W_m;
  core::Vec3 ankle_left_W_m;
  core::Vec3 ankle_right_W_m;
};

struct GaitConfig {
  /// The pelvis moving slower than this (horizontally) is not walking: a turn on the spot,
  /// standing.
  double min_speed_m_s = 0.25;
  /// The pelvis velocity is the slope of a line fitted to its positions within +/- this.
  double velocity_window_s = 0.3;
  /// Samples further apart than this end a pass (the tracks were lost).
  double max_gap_s = 0.4;
  /// A pass whose velocity leaves its direction by more than this is cut there (a curve).
  double max_heading_change_deg = 30.0;
  /// Shorter passes are not analysed.
  double min_pass_s = 1.0;
  /// The foot-ahead-of-pelvis signal is averaged over +/- this before its extremes are found.
  double smoothing_s = 0.1;
  /// An extreme counts when the signal has moved back by this share of its range in the pass
  /// (hysteresis: noise does not make events).
  double hysteresis_share = 0.3;
  /// Step and stride lengths take each foot's mean position over this long after the heel
  /// strike (both feet on the ground: the double support of a walk lasts about 0.1-0.2 s).
  double standing_window_s = 0.12;
  /// At most this many seconds of a pass are kept waiting for its end (a longer pass is
  /// analysed in pieces: memory stays bounded on a treadmill).
  double max_buffer_s = 120.0;
};

enum class Side { kLeft = 0, kRight = 1 };

/// "left", "right".
const char* SideName(Side side);

struct GaitEvent {
  double time_s = 0.0;
  Side side = Side::kLeft;
  bool heel_strike = true;  ///< false: a toe-off
};

/// From one foot's heel strike to the other foot's next.
struct Step {
  double time_s = 0.0;      ///< the heel strike that ends it
  Side side = Side::kLeft;  ///< the foot that strikes at its end
  double duration_s = 0.0;
  double length_m = 0.0;  ///< the striking ankle ahead of the other along the pass, at the strike
  double width_m = 0.0;   ///< the ankles' distance across the pass, at the strike
};

/// From one foot's heel strike to its next.
struct Stride {
  double time_s = 0.0;  ///< the heel strike that ends it
  Side side = Side::kLeft;
  double duration_s = 0.0;
  double length_m = 0.0;             ///< the ankle's travel along the pass between the strikes
  std::optional<double> stance_pct;  ///< heel strike to toe-off, of the stride (with a toe-off)
};

/// One straight pass and what was found in it.
struct PassAnalysis {
  double start_s = 0.0;
  double end_s = 0.0;
  core::Vec3 direction_W;  ///< the walking direction, horizontal unit vector
  std::vector<GaitEvent> events;
  std::vector<Step> steps;
  std::vector<Stride> strides;
};

/// The passes of `samples` (in time order; non-finite samples skipped) and their events,
/// steps and strides.
std::vector<PassAnalysis> AnalyzePasses(const std::vector<GaitSample>& samples,
                                        const GaitConfig& config = {});

/// Means over a session.
struct SideSummary {
  std::int64_t steps = 0;  ///< steps ending with this foot's strike
  std::int64_t strides = 0;
  std::optional<double> step_length_m;
  std::optional<double> step_time_s;
  std::optional<double> stride_length_m;
  std::optional<double> stance_pct;
  std::optional<double> swing_pct;
};

struct GaitSummary {
  std::int64_t passes = 0;
  std::int64_t turns_excluded = 0;  ///< the breaks between passes (turns, stops)
  double excluded_s = 0.0;          ///< the time outside passes
  std::int64_t heel_strikes = 0;
  std::int64_t toe_offs = 0;
  std::int64_t steps = 0;
  std::int64_t strides = 0;
  std::optional<double> cadence_steps_per_min;  ///< 60 / the mean step time
  std::optional<double> step_length_m;
  std::optional<double> stride_length_m;
  std::optional<double> step_width_m;
  std::optional<double> speed_m_s;  ///< the mean of stride length / stride time
  std::optional<double> stance_pct;
  std::optional<double> swing_pct;
  std::array<SideSummary, 2> per_side;  ///< by Side
};

/// A session's gait, sample by sample: each pass is analysed once it has ended
/// (AnalyzePasses) and only its steps and strides are kept (40 bytes each, about one a second:
/// the samples of one pass at a time, not of the session).
class GaitAccumulator {
 public:
  explicit GaitAccumulator(GaitConfig config = {});
  /// The next sample (later than the last; an earlier one is ignored).
  void Add(const GaitSample& sample);
  /// Analyses what is still buffered; then summary() is the session's.
  void Finish();
  GaitSummary summary() const;

 private:
  // Analyses the buffer's samples before index `end` and drops them.
  void AnalyzeBuffered(std::size_t end);
  void Fold(const PassAnalysis& pass);

  GaitConfig config_;
  std::vector<GaitSample> buffer_;
  std::size_t next_settled_ = 0;  // the next buffered sample to look at for a break
  std::size_t latest_break_ = 0;  // the newest break found in the buffer (0: none)
  double first_time_s_ = 0.0;
  double last_time_s_ = 0.0;
  bool has_samples_ = false;
  double pass_time_s_ = 0.0;
  std::int64_t passes_ = 0;
  std::int64_t heel_strikes_ = 0;
  std::int64_t toe_offs_ = 0;
  // Every step and stride found (a few dozen bytes a second of walking).
  std::vector<Step> steps_;
  std::vector<Stride> strides_;
};

}  // namespace trigait::gait
