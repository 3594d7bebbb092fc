#pragma once
// Kinematic walking: one gait cycle (stride) cut from a BVH clip, looped cycle after cycle,
// with its own travel and heading removed, and carried along a walking line on the floor by a
// script of steps (the paper's "3 steps forward, 4 back, 4 forward, 5 back, 3 forward").
// A step is half a stride. Travel speed is the clip's own (its root travel times the body scale
// g of the Mannequin, so the feet keep their stance). A change of direction is a 180 degree
// turn on the spot (counter-clockwise, smoothstep over turn_duration_s) while the legs keep
// cycling. Nothing is scaled to fit: a line too short for the script is an error.
#include <array>
#include <map>
#include <string>
#include <vector>

#include "core/config_check.h"
#include "core/time.h"
#include "core/vec3.h"
#include "sim/bvh.h"
#include "sim/mannequin.h"
#include "sim/marker_motion.h"

namespace trigait::sim {

/// The walking scene's configuration.
struct WalkConfig {
  /// The motion: a BVH clip or a TRC marker recording (by its ".trc" ending; converted by
  /// ClipFromMarkers, sim/marker_motion.h), relative to DataDir() (or absolute).
  std::string clip_path = "motion/cmu/07_04.bvh";
  /// A BVH clip's joints by trigait's names (NormalizeJointNames, sim/bvh.h): trigait's name ->
  /// the file's, for a naming the known ones do not cover.
  std::map<std::string, std::string> joint_map;
  /// For a TRC recording: the standing trial that gives the knee and ankle landmarks when the
  /// walking trial lacks them (empty: none), and markers by role for a naming trigait does not
  /// know (MarkerRoleNames).
  std::string static_trial_path;
  MarkerRoles markers;
  /// Whether the motion is a TRC marker recording.
  bool is_marker_recording() const;
  /// Body height of the mannequin (the paper's subject: 176 cm).
  double subject_height_m = 1.76;
  /// The walking line on the floor (z = 0) in the world W (z up), metres. Default: 4 m along
  /// +y centred on the paper's static target position (0.915, 4.055). (The paper recommends a
  /// 3 m line, but the paper's script spans 5 steps, and clip 07_04's step is 0.72 m at
  /// H = 1.76 m: 3.6 m.)
  core::Vec3 line_start_m{0.915, 2.055, 0.0};
  core::Vec3 line_end_m{0.915, 6.055, 0.0};
  /// The script: +n = n steps forward (toward line_end), -n = n steps back; a change of sign
  /// is a turn. The script's range is centred on the line.
  std::vector<int> script_steps = {3, -4, 4, -5, 3};
  /// Loop the script until the run ends. A script whose steps do not sum to 0 is run mirrored
  /// (all signs flipped) on every second pass, so the walk returns to where it started.
  /// Without repeat the subject stays at the script's end, stepping in place.
  bool repeat_script = true;
  /// Duration of one 180 degree turn, seconds.
  double turn_duration_s = 1.0;
  /// Time shift of the motion: the pose at true time t is the script's pose at t + offset.
  double start_offset_s = 0.0;
  /// When the script does not fit on the line at the clip's step length, shorten the steps
  /// along the path to fit (the legs keep the clip's motion, so the stance foot slides);
  /// otherwise the walk cannot be built (an error).
  bool fit_script_to_line = true;

  /// A clip path (a joint map for a BVH clip only; a static trial and markers for a TRC
  /// recording only; marker roles MarkerRoleNames lists), a subject of 1.0-2.5 m, a line of at
  /// least 1 mm with finite ends within 1000 m, a script of 1-1000 non-zero step counts of at most
  /// 1000 steps each, a turn of 0-60 s, a start offset of 0-1e6 s. (Whether the script fits on the
  /// line depends on the clip's step length: WalkMotion checks that.)
  core::ConfigProblems Problems() const;
};

/// The pose of the mannequin's bodies: what World writes into qpos.
struct MannequinPose {
  /// The root body (BVH root) in W, metres, and its orientation (w, x, y, z) in W.
  core::Vec3 p_W_root_m;
  std::array<double, 4> q_W_root{1, 0, 0, 0};
  /// Per BVH joint index: the ball joint's rotation (w, x, y, z) relative to its parent
  /// (unused for the root and end sites).
  std::vector<std::array<double, 4>> q_joint;
};

/// The gait cycle cut from the clip.
struct GaitCycle {
  int first_frame = 0;  ///< clip frame where the cycle starts
  int frame_count = 0;  ///< frames per cycle (the frame first_frame + frame_count repeats it)
  double duration_s = 0.0;
  double match_error_deg = 0.0;  ///< RMS leg-angle mismatch between start and end pose
  double speed_m_per_s = 0.0;    ///< travel speed, body-scaled
  double step_length_m = 0.0;    ///< half the stride, body-scaled
};

/// One piece of the walking schedule (one period of the looped script).
struct WalkSegment {
  double start_s = 0.0;  ///< script time (true time + start_offset_s)
  double end_s = 0.0;
  bool turning = false;    ///< a turn on the spot (no travel)
  int direction = 1;       ///< +1 toward line_end, -1 toward line_start (before a turn)
  double s_start_m = 0.0;  ///< distance along the line from line_start at start_s
  double s_end_m = 0.0;
};

/// The walking motion. Immutable after construction; PoseAt may be called from any thread.
class WalkMotion {
 public:
  /// Cuts a cycle from `clip` (spikes already removed) and lays out the script on the line.
  /// Throws std::invalid_argument for bad configuration (empty script, a 0 entry, negative
  /// turn duration, line shorter than the script's range: "walking line 2.00 m is too short
  /// for the script: it spans 5 steps of 0.55 m = 2.75 m") and std::runtime_error when the clip
  /// has no usable gait cycle.
  WalkMotion(const BvhClip& clip, const Mannequin& mannequin, const WalkConfig& config);

  /// The pose at `true_time_ns`. With `joints` (a flag per BVH joint), the rotations of the
  /// flagged joints alone (the others identity): what the ground truth's chains need.
  MannequinPose PoseAt(core::TimeNs true_time_ns, const std::vector<bool>* joints = nullptr) const;

  /// The pelvis path at script time `script_time_s`: distance along the line (metres from
  /// line_start), and heading of the body's forward direction in W (radians from +x).
  struct PathState {
    double s_m = 0.0;
    double heading_rad = 0.0;
    bool turning = false;
  };
  PathState PathAt(double script_time_s) const;

  /// Vertical offset added to the root so that the soles touch the floor (set by World after
  /// a pass over the cycle).
  void set_ground_offset_m(double offset_m) { ground_offset_m_ = offset_m; }
  double ground_offset_m() const { return ground_offset_m_; }

  const GaitCycle& cycle() const { return cycle_; }
  /// One period of the schedule (the whole script when repeat_script is false).
  const std::vector<WalkSegment>& segments() const { return segments_; }
  double period_s() const { return period_s_; }
  /// The step length along the path: the clip's, or shorter when fitted to the line.
  double path_step_length_m() const { return path_step_length_m_; }
  const WalkConfig& config() const { return config_; }
  /// Unit direction of the line in W (from line_start to line_end).
  core::Vec3 line_direction() const { return line_direction_; }

 private:
  void FindCycle(const BvhClip& clip);
  void BuildSchedule();

  WalkConfig config_;
  BvhClip hierarchy_;  // joints only
  double g_m_per_unit_ = 0.0;
  GaitCycle cycle_;
  // cycle_frames_[k][c], k = 0..frame_count: drift-corrected channels (root x/z relative).
  std::vector<std::vector<double>> cycle_frames_;
  // Ry(alpha) turns the clip's travel direction onto its +z axis.
  double alpha_rad_ = 0.0;
  int root_x_channel_ = -1, root_y_channel_ = -1, root_z_channel_ = -1;
  core::Vec3 line_direction_;
  double line_heading_rad_ = 0.0;
  std::vector<WalkSegment> segments_;
  double period_s_ = 0.0;
  double path_step_length_m_ = 0.0;
  double ground_offset_m_ = 0.0;
};

}  // namespace trigait::sim
