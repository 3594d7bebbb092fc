#include "sim/walk_motion.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace trigait::sim {
namespace {

using Quat = std::array<double, 4>;  // w, x, y, z
constexpr double kPi = std::numbers::pi;
constexpr double kDegToRad = kPi / 180.0;

Quat Mul(const Quat& a, const Quat& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
          a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
          a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}
Quat AxisAngle(int axis, double angle_rad) {
  Quat q{std::cos(0.5 * angle_rad), 0, 0, 0};
  q[static_cast<std::size_t>(axis + 1)] = std::sin(0.5 * angle_rad);
  return q;
}
core::Vec3 Rotate(const Quat& q, const core::Vec3& v) {
  // v' = q v q*.
  const Quat p{0, v.x, v.y, v.z};
  const Quat conj{q[0], -q[1], -q[2], -q[3]};
  const Quat r = Mul(Mul(q, p), conj);
  return {r[1], r[2], r[3]};
}
bool IsRotation(BvhChannel c) {
  return c == BvhChannel::kXrotation || c == BvhChannel::kYrotation || c == BvhChannel::kZrotation;
}
int RotationAxis(BvhChannel c) {
  return c == BvhChannel::kXrotation ? 0 : (c == BvhChannel::kYrotation ? 1 : 2);
}
// The rotation of a joint's channels, composed in the listed order (ZYX: R = Rz Ry Rx).
Quat JointRotation(const BvhJoint& joint, const std::vector<double>& values) {
  Quat q{1, 0, 0, 0};
  for (std::size_t k = 0; k < joint.channels.size(); ++k) {
    if (!IsRotation(joint.channels[k])) continue;
    const double angle_deg = values[static_cast<std::size_t>(joint.first_channel) + k];
    q = Mul(q, AxisAngle(RotationAxis(joint.channels[k]), angle_deg * kDegToRad));
  }
  return q;
}
double Smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}
double PositiveFmod(double x, double period) {
  double r = std::fmod(x, period);
  if (r < 0) r += period;
  return r;
}
std::string Fixed(double value, int digits) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(digits);
  out << value;
  return out.str();
}

}  // namespace

bool WalkConfig::is_marker_recording() const {
  std::string ending = clip_path.size() >= 4 ? clip_path.substr(clip_path.size() - 4) : "";
  for (char& c : ending) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ending == ".trc";
}

core::ConfigProblems WalkConfig::Problems() const {
  core::ConfigCheck check;
  check.Require(!clip_path.empty(), "clip", "needs a motion clip file")
      .Require(!is_marker_recording() || joint_map.empty(), "joint_map",
               "is for a BVH clip; a TRC recording names its markers in markers")
      .Require(is_marker_recording() || static_trial_path.empty(), "static_trial",
               "is for a TRC marker recording, and the clip is not one")
      .Require(is_marker_recording() || markers.empty(), "markers",
               "are for a TRC marker recording, and the clip is not one");
  const std::vector<std::string>& roles = MarkerRoleNames();
  for (const auto& [role, names] : markers) {
    check.Require(std::find(roles.begin(), roles.end(), role) != roles.end(), "markers." + role,
                  "is not a marker role trigait reads");
    check.Require(!names.empty(), "markers." + role, "needs at least one marker name");
  }
  check.Range("subject_height_m", subject_height_m, 1.0, 2.5);
  // The line: finite ends, at least 1 mm apart on the floor.
  const auto within_limit = [](const core::Vec3& p) {
    return p.IsFinite() && std::abs(p.x) <= 1000.0 && std::abs(p.y) <= 1000.0 &&
           std::abs(p.z) <= 1000.0;
  };
  check
      .Require(within_limit(line_start_m), "line_start_m",
               "coordinates must be finite and within 1000 m")
      .Require(within_limit(line_end_m), "line_end_m",
               "coordinates must be finite and within 1000 m");
  const core::Vec3 line = line_end_m - line_start_m;
  check.Require(!(within_limit(line_start_m) && within_limit(line_end_m)) ||
                    std::hypot(line.x, line.y) >= 1e-3,
                "line_end_m", "the walking line must be at least 1 mm long on the floor");
  // The script.
  check.Require(!script_steps.empty() && script_steps.size() <= 1000, "script_steps",
                "needs 1 to 1000 step counts");
  for (const int steps : script_steps) {
    check.Require(steps != 0 && std::abs(steps) <= 1000, "script_steps",
                  "a step count must be non-zero and within +/-1000, got " + std::to_string(steps));
  }
  check.Range("turn_duration_s", turn_duration_s, 0.0, 60.0)
      .Range("start_offset_s", start_offset_s, 0.0, 1e6);
  return check.problems();
}

WalkMotion::WalkMotion(const BvhClip& clip, const Mannequin& mannequin, const WalkConfig& config)
    : config_(config), g_m_per_unit_(mannequin.body_scale_m_per_unit()) {
  // Configuration checks.
  core::ThrowIfInvalid("walk", config.Problems());
  const core::Vec3 line = config.line_end_m - config.line_start_m;
  const double line_length_m = std::hypot(line.x, line.y);
  line_direction_ = {line.x / line_length_m, line.y / line_length_m, 0.0};
  line_heading_rad_ = std::atan2(line_direction_.y, line_direction_.x);

  hierarchy_.joints = clip.joints;
  hierarchy_.channel_count = clip.channel_count;
  hierarchy_.frame_time_s = clip.frame_time_s;
  const BvhJoint& root = clip.joints.front();
  for (std::size_t k = 0; k < root.channels.size(); ++k) {
    const int c = root.first_channel + static_cast<int>(k);
    if (root.channels[k] == BvhChannel::kXposition) root_x_channel_ = c;
    if (root.channels[k] == BvhChannel::kYposition) root_y_channel_ = c;
    if (root.channels[k] == BvhChannel::kZposition) root_z_channel_ = c;
  }
  if (root_x_channel_ < 0 || root_y_channel_ < 0 || root_z_channel_ < 0) {
    throw std::runtime_error("motion clip's root has no X/Y/Z position channels");
  }
  FindCycle(clip);
  BuildSchedule();
}

void WalkMotion::FindCycle(const BvhClip& clip) {
  // The channels compared: rotations of hips, knees, ankles and the root.
  std::vector<std::size_t> channels;
  for (const char* name :
       {"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot"}) {
    const int index = clip.FindJoint(name);
    if (index < 0) throw std::runtime_error(std::string("motion clip has no joint ") + name);
    const BvhJoint& joint = clip.joints[static_cast<std::size_t>(index)];
    for (std::size_t k = 0; k < joint.channels.size(); ++k) {
      if (IsRotation(joint.channels[k])) {
        channels.push_back(static_cast<std::size_t>(joint.first_channel) + k);
      }
    }
  }
  // Search pairs (i, i + n), stride durations 0.8-1.8 s, comparing three consecutive frames
  // (pose and its velocity). Frame 0 is skipped: CMU's conversions put a calibration pose there.
  const int frame_count = static_cast<int>(clip.frames.size());
  const int min_n = static_cast<int>(std::lround(0.8 / clip.frame_time_s));
  const int max_n = static_cast<int>(std::lround(1.8 / clip.frame_time_s));
  constexpr int kWindow = 3;
  double best = std::numeric_limits<double>::infinity();
  int best_i = -1;
  int best_n = 0;
  for (int i = 1; i + min_n + kWindow <= frame_count; ++i) {
    for (int n = min_n; n <= max_n && i + n + kWindow <= frame_count; ++n) {
      double sum = 0.0;
      for (int k = 0; k < kWindow; ++k) {
        const auto& a = clip.frames[static_cast<std::size_t>(i + k)];
        const auto& b = clip.frames[static_cast<std::size_t>(i + n + k)];
        for (std::size_t c : channels) {
          const double d = WrapDeg(a[c] - b[c]);
          sum += d * d;
        }
      }
      if (sum < best) {
        best = sum;
        best_i = i;
        best_n = n;
      }
    }
  }
  if (best_i < 0) {
    throw std::runtime_error("motion clip is too short for a gait cycle (" +
                             std::to_string(frame_count) + " frames; needs at least 0.8 s)");
  }
  cycle_.first_frame = best_i;
  cycle_.frame_count = best_n;
  cycle_.duration_s = best_n * clip.frame_time_s;
  cycle_.match_error_deg =
      std::sqrt(best / static_cast<double>(kWindow * static_cast<int>(channels.size())));
  if (cycle_.match_error_deg > 10.0) {
    throw std::runtime_error(
        "motion clip has no repeating gait cycle (best start/end pose "
        "mismatch " +
        Fixed(cycle_.match_error_deg, 1) + " deg RMS)");
  }

  // Travel over the cycle and its heading.
  const auto& first = clip.frames[static_cast<std::size_t>(best_i)];
  const auto& last = clip.frames[static_cast<std::size_t>(best_i + best_n)];
  const auto cx = static_cast<std::size_t>(root_x_channel_);
  const auto cy = static_cast<std::size_t>(root_y_channel_);
  const auto cz = static_cast<std::size_t>(root_z_channel_);
  const double dx = last[cx] - first[cx];
  const double dz = last[cz] - first[cz];
  const double stride_m = std::hypot(dx, dz) * g_m_per_unit_;
  if (stride_m < 0.2) {
    throw std::runtime_error("motion clip does not walk: its gait cycle travels only " +
                             Fixed(stride_m, 3) + " m");
  }
  // Ry(alpha) maps the travel (dx, dz) onto +z: x' = cos a x + sin a z = 0.
  alpha_rad_ = -std::atan2(dx, dz);
  cycle_.step_length_m = 0.5 * stride_m;
  cycle_.speed_m_per_s = stride_m / cycle_.duration_s;

  // Drift-corrected frames: the cycle's end equals its start in every channel; the root's
  // horizontal position becomes the residual sway about the mean travel.
  cycle_frames_.assign(static_cast<std::size_t>(best_n) + 1,
                       std::vector<double>(static_cast<std::size_t>(clip.channel_count)));
  for (int k = 0; k <= best_n; ++k) {
    const auto& frame = clip.frames[static_cast<std::size_t>(best_i + k)];
    const double fraction = static_cast<double>(k) / best_n;
    auto& out = cycle_frames_[static_cast<std::size_t>(k)];
    for (std::size_t c = 0; c < frame.size(); ++c) {
      if (c == cx || c == cz) {
        out[c] = frame[c] - first[c] - (last[c] - first[c]) * fraction;
      } else if (c == cy) {
        out[c] = frame[c] - (last[c] - first[c]) * fraction;
      } else {
        out[c] = frame[c] - WrapDeg(last[c] - first[c]) * fraction;
      }
    }
  }
}

void WalkMotion::BuildSchedule() {
  // The step sequence of one period: the script, plus its mirror if it does not return.
  std::vector<int> sequence = config_.script_steps;
  int net = 0;
  for (int steps : sequence) net += steps;
  if (config_.repeat_script && net != 0) {
    for (int steps : config_.script_steps) sequence.push_back(-steps);
  }
  // Lay out segments in steps first.
  const double step_s = 0.5 * cycle_.duration_s;
  double t = 0.0;
  double position = 0.0;
  double min_position = 0.0;
  double max_position = 0.0;
  int previous_direction = 0;
  segments_.clear();
  auto add_turn = [&](int from_direction) {
    WalkSegment turn;
    turn.start_s = t;
    turn.end_s = t + config_.turn_duration_s;
    turn.turning = true;
    turn.direction = from_direction;
    turn.s_start_m = turn.s_end_m = position;
    segments_.push_back(turn);
    t = turn.end_s;
  };
  for (int steps : sequence) {
    const int direction = steps > 0 ? 1 : -1;
    if (previous_direction != 0 && direction != previous_direction) add_turn(previous_direction);
    WalkSegment walk;
    walk.start_s = t;
    walk.end_s = t + std::abs(steps) * step_s;
    walk.direction = direction;
    walk.s_start_m = position;
    position += steps;
    walk.s_end_m = position;
    segments_.push_back(walk);
    t = walk.end_s;
    min_position = std::min(min_position, position);
    max_position = std::max(max_position, position);
    previous_direction = direction;
  }
  const int first_direction = sequence.front() > 0 ? 1 : -1;
  if (config_.repeat_script && previous_direction != first_direction) {
    add_turn(previous_direction);
  }
  period_s_ = t;

  // Fit the range onto the line (centred). When the clip's steps are too long for the line
  // and fit_script_to_line is set, the path's steps are shortened to fit and the legs keep the
  // clip's motion: the stance foot then slides back by the difference (reported by
  // path_step_length_m() < cycle().step_length_m).
  const core::Vec3 line = config_.line_end_m - config_.line_start_m;
  const double line_length_m = std::hypot(line.x, line.y);
  const double span_steps = max_position - min_position;
  path_step_length_m_ = cycle_.step_length_m;
  if (span_steps * path_step_length_m_ > line_length_m) {
    if (!config_.fit_script_to_line) {
      throw std::invalid_argument(
          "walking line " + Fixed(line_length_m, 2) + " m is too short for the script: it spans " +
          Fixed(span_steps, 0) + " steps of " + Fixed(cycle_.step_length_m, 2) +
          " m = " + Fixed(span_steps * cycle_.step_length_m, 2) + " m (clip " + config_.clip_path +
          "; set fit_script_to_line to shorten the steps)");
    }
    path_step_length_m_ = line_length_m / span_steps;
  }
  const double span_m = span_steps * path_step_length_m_;
  const double s0_m = 0.5 * (line_length_m - span_m) - min_position * path_step_length_m_;
  for (WalkSegment& segment : segments_) {
    segment.s_start_m = s0_m + segment.s_start_m * path_step_length_m_;
    segment.s_end_m = s0_m + segment.s_end_m * path_step_length_m_;
  }
}

WalkMotion::PathState WalkMotion::PathAt(double script_time_s) const {
  double t = config_.repeat_script ? PositiveFmod(script_time_s, period_s_)
                                   : std::clamp(script_time_s, 0.0, period_s_);
  PathState state;
  const WalkSegment* segment = &segments_.back();
  for (const WalkSegment& candidate : segments_) {
    if (t >= candidate.start_s && t < candidate.end_s) {
      segment = &candidate;
      break;
    }
  }
  t = std::clamp(t, segment->start_s, segment->end_s);
  const double facing = line_heading_rad_ + (segment->direction > 0 ? 0.0 : kPi);
  const double duration = segment->end_s - segment->start_s;
  const double fraction = duration > 0 ? (t - segment->start_s) / duration : 1.0;
  if (segment->turning) {
    state.s_m = segment->s_start_m;
    state.heading_rad = facing + kPi * Smoothstep(fraction);
    state.turning = true;
  } else {
    state.s_m = segment->s_start_m + (segment->s_end_m - segment->s_start_m) * fraction;
    state.heading_rad = facing;
  }
  return state;
}

MannequinPose WalkMotion::PoseAt(core::TimeNs true_time_ns, const std::vector<bool>* joints) const {
  const double script_time_s = core::NsToSeconds(true_time_ns) + config_.start_offset_s;
  // Interpolate the cycle's channels at the current phase.
  const int n = cycle_.frame_count;
  const double phase = PositiveFmod(script_time_s / hierarchy_.frame_time_s, n);
  const int k0 = std::min(static_cast<int>(phase), n - 1);
  const double a = phase - k0;
  const auto& f0 = cycle_frames_[static_cast<std::size_t>(k0)];
  const auto& f1 = cycle_frames_[static_cast<std::size_t>(k0 + 1)];
  // (Only the channels of the root and of the joints asked for: the others stay 0.)
  std::vector<double> values(f0.size(), 0.0);
  auto interpolate = [&](const BvhJoint& joint) {
    for (std::size_t k = 0; k < joint.channels.size(); ++k) {
      const std::size_t c = static_cast<std::size_t>(joint.first_channel) + k;
      const bool position = static_cast<int>(c) == root_x_channel_ ||
                            static_cast<int>(c) == root_y_channel_ ||
                            static_cast<int>(c) == root_z_channel_;
      values[c] = position ? f0[c] + a * (f1[c] - f0[c]) : f0[c] + a * WrapDeg(f1[c] - f0[c]);
    }
  };
  interpolate(hierarchy_.joints.front());

  MannequinPose pose;
  pose.q_joint.assign(hierarchy_.joints.size(), Quat{1, 0, 0, 0});
  for (std::size_t j = 1; j < hierarchy_.joints.size(); ++j) {
    if (joints != nullptr && (j >= joints->size() || !(*joints)[j])) continue;
    if (!hierarchy_.joints[j].end_site) {
      interpolate(hierarchy_.joints[j]);
      pose.q_joint[j] = JointRotation(hierarchy_.joints[j], values);
    }
  }

  // Clip frame B (Y up) into W (z up): Rx(+90 deg) maps y to z and z to -y; Ry(alpha) first
  // turns the travel onto +z_B (so forward becomes -y_W, heading -90 deg); the yaw then points
  // forward along the path's heading.
  const PathState path = PathAt(script_time_s);
  const Quat q_M = Mul(Mul(AxisAngle(2, path.heading_rad + 0.5 * kPi), AxisAngle(0, 0.5 * kPi)),
                       AxisAngle(1, alpha_rad_));
  pose.q_W_root = Mul(q_M, JointRotation(hierarchy_.joints.front(), values));
  const core::Vec3 sway_B_m =
      g_m_per_unit_ * core::Vec3{values[static_cast<std::size_t>(root_x_channel_)],
                                 values[static_cast<std::size_t>(root_y_channel_)],
                                 values[static_cast<std::size_t>(root_z_channel_)]};
  pose.p_W_root_m = config_.line_start_m + path.s_m * line_direction_ + Rotate(q_M, sway_B_m);
  pose.p_W_root_m.z = Rotate(q_M, sway_B_m).z + ground_offset_m_;
  return pose;
}

}  // namespace trigait::sim
