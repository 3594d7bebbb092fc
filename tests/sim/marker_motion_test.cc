#include "sim/marker_motion.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/data_paths.h"
#include "sim/mannequin.h"
#include "sim/walk_motion.h"

namespace trigait::sim {
namespace {

using Eigen::AngleAxisd;
using Eigen::Matrix3d;
using Eigen::Vector3d;
constexpr double kDegToRad = std::numbers::pi / 180.0;

// Every joint's position (clip axes, metres) in frame `f`, by forward kinematics as BVH defines
// it: a child at parent + R_parent offset, rotations composed in channel order.
std::map<std::string, Vector3d> JointPositions(const BvhClip& clip, int f) {
  std::vector<Matrix3d> rotation(clip.joints.size());
  std::vector<Vector3d> position(clip.joints.size());
  std::map<std::string, Vector3d> named;
  const std::vector<double>& values = clip.frames[static_cast<std::size_t>(f)];
  for (std::size_t j = 0; j < clip.joints.size(); ++j) {
    const BvhJoint& joint = clip.joints[j];
    Matrix3d local = Matrix3d::Identity();
    Vector3d translation(joint.offset[0], joint.offset[1], joint.offset[2]);
    for (std::size_t k = 0; k < joint.channels.size(); ++k) {
      const double v = values[static_cast<std::size_t>(joint.first_channel) + k];
      switch (joint.channels[k]) {
        case BvhChannel::kXposition:
          translation.x() = v;
          break;
        case BvhChannel::kYposition:
          translation.y() = v;
          break;
        case BvhChannel::kZposition:
          translation.z() = v;
          break;
        case BvhChannel::kXrotation:
          local = local * AngleAxisd(v * kDegToRad, Vector3d::UnitX());
          break;
        case BvhChannel::kYrotation:
          local = local * AngleAxisd(v * kDegToRad, Vector3d::UnitY());
          break;
        case BvhChannel::kZrotation:
          local = local * AngleAxisd(v * kDegToRad, Vector3d::UnitZ());
          break;
      }
    }
    if (joint.parent < 0) {
      rotation[j] = local;
      position[j] = translation;
    } else {
      const auto p = static_cast<std::size_t>(joint.parent);
      rotation[j] = rotation[p] * local;
      position[j] = position[p] + rotation[p] * translation;
    }
    named[joint.name] = position[j];
  }
  return named;
}

Matrix3d Rx(double deg) {
  return AngleAxisd(deg * kDegToRad, Vector3d::UnitX()).toRotationMatrix();
}
Matrix3d Ry(double deg) {
  return AngleAxisd(deg * kDegToRad, Vector3d::UnitY()).toRotationMatrix();
}
Matrix3d Rz(double deg) {
  return AngleAxisd(deg * kDegToRad, Vector3d::UnitZ()).toRotationMatrix();
}

// A synthetic trial in a Z-up lab (Plug-in Gait's names, millimetres, 100 Hz), the subject
// walking in place toward +X (on a treadmill) with rigid segments, and the joint centres it was
// built from. Lab axes in the pelvis: x forward, y left, z up.
struct SyntheticTrial {
  TrcFile trc;
  std::vector<std::map<std::string, Vector3d>> joints;  // per frame, lab metres
};
SyntheticTrial MakeTrial() {
  SyntheticTrial trial;
  TrcFile& trc = trial.trc;
  trc.data_rate_hz = 100.0;
  trc.units = "mm";
  trc.marker_names = {"RASI", "LASI", "SACR", "RKNE", "RKNM", "LKNE", "LKNM", "RANK",
                      "RMED", "LANK", "LMED", "RHEE", "LHEE", "RTOE", "LTOE", "RSHO",
                      "LSHO", "RELB", "LELB", "RWRA", "RWRB", "LWRA", "LWRB"};
  const double omega = 2.0 * std::numbers::pi / 1.1;  // a 1.1 s stride
  for (int f = 0; f < 300; ++f) {
    const double t = f / trc.data_rate_hz;
    std::map<std::string, Vector3d> m;
    std::map<std::string, Vector3d>& joints = trial.joints.emplace_back();
    // The pelvis: yaw, tilt and list oscillate; it bobs.
    const Vector3d origin(0.0, 0.0, 0.95 + 0.01 * std::sin(2 * omega * t));
    const Matrix3d pelvis = Rz(5 * std::sin(omega * t)) * Ry(8 + 2 * std::sin(2 * omega * t)) *
                            Rx(3 * std::sin(omega * t));
    m["RASI"] = origin + pelvis * Vector3d(0.06, -0.125, 0.0);
    m["LASI"] = origin + pelvis * Vector3d(0.06, 0.125, 0.0);
    m["SACR"] = origin + pelvis * Vector3d(-0.10, 0.0, 0.02);
    // Harrington's hip centres in the markers' pelvis frame (x anterior, z lateral).
    const Vector3d asis_mid = 0.5 * (m["RASI"] + m["LASI"]);
    const Vector3d left = (m["LASI"] - m["RASI"]).normalized();
    Vector3d forward = asis_mid - m["SACR"];
    const double pw = (m["LASI"] - m["RASI"]).norm();
    const double pd = forward.norm();
    forward = (forward - forward.dot(left) * left).normalized();
    const Vector3d up = forward.cross(left);
    for (int s = 0; s < 2; ++s) {
      const std::string side = s == 0 ? "L" : "R";
      const std::string name = s == 0 ? "Left" : "Right";
      const double lateral = s == 0 ? 1.0 : -1.0;
      const double phase = s == 0 ? 0.0 : std::numbers::pi;
      const Vector3d hip = asis_mid + (-0.24 * pd - 0.0099) * forward + (-0.30 * pw - 0.0109) * up +
                           lateral * (0.33 * pw + 0.0073) * left;
      // Thigh flexion (the knee forward), knee flexion (60 degrees in swing), the ankle about the
      // malleoli's axis (a 15 degree tibial torsion: the foot turned out).
      const Matrix3d thigh = pelvis * Ry(-10 - 20 * std::sin(omega * t + phase)) * Rx(lateral * 2) *
                             Rz(lateral * 4 * std::sin(omega * t));
      const Vector3d knee = hip + thigh * Vector3d(0, 0, -0.42);
      const double swing = std::max(0.0, std::cos(omega * t + phase));  // the thigh moving forward
      const Matrix3d shank = thigh * Ry(5 + 55 * swing * swing);
      const Vector3d ankle = knee + shank * Vector3d(0, 0, -0.41);
      const Matrix3d malleoli = shank * Rz(-lateral * 15);
      const Matrix3d foot = malleoli * Ry(-10 * std::sin(omega * t + phase));  // about their axis
      m[side + "KNE"] = knee + thigh * Vector3d(0, lateral * 0.05, 0);
      m[side + "KNM"] = knee - thigh * Vector3d(0, lateral * 0.05, 0);
      m[side + "ANK"] = ankle + malleoli * Vector3d(0, lateral * 0.035, 0);
      m[side + "MED"] = ankle - malleoli * Vector3d(0, lateral * 0.035, 0);
      m[side + "HEE"] = ankle + foot * Vector3d(-0.06, 0, -0.04);
      m[side + "TOE"] = ankle + foot * Vector3d(0.16, 0, -0.05);
      // Arms swinging against the legs.
      const Vector3d shoulder = origin + pelvis * Vector3d(-0.02, lateral * 0.18, 0.45);
      const Matrix3d upper_arm = pelvis * Ry(15 * std::sin(omega * t + phase));
      const Vector3d elbow = shoulder + upper_arm * Vector3d(0, 0, -0.30);
      const Vector3d wrist = elbow + upper_arm * Ry(-20) * Vector3d(0, 0, -0.25);
      m[side + "SHO"] = shoulder;
      m[side + "ELB"] = elbow;
      m[side + "WRA"] = wrist + upper_arm * Vector3d(0, 0.02, 0);
      m[side + "WRB"] = wrist - upper_arm * Vector3d(0, 0.02, 0);
      joints[name + "UpLeg"] = hip;
      joints[name + "Leg"] = knee;
      joints[name + "Foot"] = ankle;
      joints[name + "ToeBase_End"] = m[side + "TOE"];
      joints[name + "Arm"] = shoulder;
      joints[name + "ForeArm"] = elbow;
      joints[name + "Hand"] = wrist;
    }
    TrcFrame frame;
    frame.frame = f + 1;
    frame.time_s = t;
    for (const std::string& marker : trc.marker_names) {
      const Vector3d mm = 1000.0 * m[marker];
      frame.markers.emplace_back(core::Vec3{mm.x(), mm.y(), mm.z()});
    }
    trc.frames.push_back(std::move(frame));
  }
  return trial;
}

// The joints relative to the pelvis's hips midpoint, clip and truth, fitted by one rotation:
// the largest residual (metres) and the rotation (truth lab -> clip).
struct Fit {
  double max_residual_m = 0.0;
  Matrix3d lab_to_clip;
};
Fit FitJoints(const BvhClip& clip, const SyntheticTrial& trial, int first_frame,
              const std::vector<std::string>& names) {
  std::vector<Vector3d> from, to;
  for (std::size_t k = 0; k < clip.frames.size(); ++k) {
    const auto fk = JointPositions(clip, static_cast<int>(k));
    const auto& truth = trial.joints[k + static_cast<std::size_t>(first_frame)];
    const Vector3d fk_mid = 0.5 * (fk.at("LeftUpLeg") + fk.at("RightUpLeg"));
    const Vector3d truth_mid = 0.5 * (truth.at("LeftUpLeg") + truth.at("RightUpLeg"));
    for (const std::string& name : names) {
      from.push_back(truth.at(name) - truth_mid);
      to.push_back(fk.at(name) - fk_mid);
    }
  }
  Eigen::Matrix3Xd a(3, static_cast<Eigen::Index>(from.size())), b(3, a.cols());
  for (std::size_t i = 0; i < from.size(); ++i) {
    a.col(static_cast<Eigen::Index>(i)) = from[i];
    b.col(static_cast<Eigen::Index>(i)) = to[i];
  }
  const Eigen::Matrix4d t = Eigen::umeyama(a, b, false);
  Fit fit;
  fit.lab_to_clip = t.topLeftCorner<3, 3>();
  for (std::size_t i = 0; i < from.size(); ++i) {
    fit.max_residual_m = std::max(
        fit.max_residual_m, (fit.lab_to_clip * from[i] + t.topRightCorner<3, 1>() - to[i]).norm());
  }
  return fit;
}

const std::vector<std::string> kFittedJoints = {
    "LeftUpLeg", "LeftLeg",   "LeftFoot",         "LeftToeBase_End", "RightUpLeg",
    "RightLeg",  "RightFoot", "RightToeBase_End", "LeftArm",         "LeftForeArm",
    "LeftHand",  "RightArm",  "RightForeArm",     "RightHand"};

// The clip's forward kinematics gives back the joint centres the markers were made from: exact
// (rigid segments) up to rounding, in a Z-up lab turned onto the clip's Y-up axes.
TEST(MarkerMotionTest, JointCentresComeBackFromTheClip) {
  const SyntheticTrial trial = MakeTrial();
  MarkerClipReport report;
  const BvhClip clip = ClipFromMarkers(trial.trc, "synthetic.trc", nullptr, "", {}, &report);
  EXPECT_EQ(report.frames, 300);
  EXPECT_EQ(report.up_axis, "+Z");
  EXPECT_TRUE(report.has_trunk);
  EXPECT_EQ(report.knee_ankle_source[0], "walking trial");
  EXPECT_NEAR(report.thigh_length_m[0], 0.42, 1e-9);
  EXPECT_NEAR(report.shank_length_m[1], 0.41, 1e-9);
  EXPECT_NEAR(report.pelvis_width_m, 0.25, 1e-9);
  const Fit fit = FitJoints(clip, trial, 0, kFittedJoints);
  EXPECT_LT(fit.max_residual_m, 1e-6);
  // The lab's up (+Z) is the clip's +Y; its forward (+X) the clip's +Z within the yaw's sway.
  EXPECT_NEAR((fit.lab_to_clip * Vector3d::UnitZ() - Vector3d::UnitY()).norm(), 0.0, 1e-9);
  EXPECT_GT((fit.lab_to_clip * Vector3d::UnitX()).z(), std::cos(3 * kDegToRad));
  // Every value finite; the clip's names are the mannequin's.
  for (const auto& frame : clip.frames) {
    for (const double v : frame) ASSERT_TRUE(std::isfinite(v));
  }
  for (const char* name :
       {"Hips", "Spine", "Spine1", "Neck1", "Head", "LeftShoulder", "LeftHand"}) {
    EXPECT_GE(clip.FindJoint(name), 0) << name;
  }
}

// On a treadmill the stance foot moves back at the belt's speed: taking it out makes the walk
// travel over ground, and the pelvis forward at that speed.
TEST(MarkerMotionTest, ATreadmillWalkTravels) {
  const SyntheticTrial trial = MakeTrial();
  MarkerClipReport report;
  const BvhClip clip = ClipFromMarkers(trial.trc, "synthetic.trc", nullptr, "", {}, &report);
  ASSERT_GT(report.belt_speed_m_per_s, 0.2);
  const double travel_m = clip.frames.back()[2] - clip.frames.front()[2];
  const double seconds = static_cast<double>(clip.frames.size() - 1) * clip.frame_time_s;
  EXPECT_NEAR(travel_m / seconds, report.belt_speed_m_per_s, 0.02);
}

// Short gaps are filled, frames at the ends without a marker dropped, a long gap is an error.
TEST(MarkerMotionTest, GapsAreFilledOrNamed) {
  SyntheticTrial trial = MakeTrial();
  const int heel = trial.trc.MarkerIndex("RHEE");
  for (int f = 100; f < 105; ++f)
    trial.trc.frames[static_cast<std::size_t>(f)].markers[static_cast<std::size_t>(heel)].reset();
  for (int f = 0; f < 7; ++f) trial.trc.frames[static_cast<std::size_t>(f)].markers[0].reset();
  MarkerClipReport report;
  const BvhClip clip = ClipFromMarkers(trial.trc, "gaps.trc", nullptr, "", {}, &report);
  EXPECT_EQ(report.filled_samples, 5);
  EXPECT_EQ(report.dropped_end_frames, 7);
  EXPECT_EQ(report.frames, 293);
  // The filled heel moves the foot's frame a little; the knees and hips stay exact.
  EXPECT_LT(
      FitJoints(clip, trial, 7, {"LeftUpLeg", "LeftLeg", "RightUpLeg", "RightLeg"}).max_residual_m,
      1e-6);

  for (int f = 150; f < 190; ++f)
    trial.trc.frames[static_cast<std::size_t>(f)].markers[static_cast<std::size_t>(heel)].reset();
  try {
    static_cast<void>(ClipFromMarkers(trial.trc, "gaps.trc", nullptr, "", {}));
    ADD_FAILURE() << "a 0.4 s gap was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("gaps.trc: marker RHEE is missing from 1.5 s"),
              std::string::npos)
        << e.what();
  }
}

// A missing landmark names the role, the names tried, and where to name it; a marker map
// renames; a map naming a marker the file lacks is an error.
TEST(MarkerMotionTest, MissingMarkersAreNamed) {
  SyntheticTrial trial = MakeTrial();
  trial.trc.marker_names[static_cast<std::size_t>(trial.trc.MarkerIndex("LHEE"))] = "L_Calc";
  auto message = [&](const MarkerRoles& roles) -> std::string {
    try {
      static_cast<void>(ClipFromMarkers(trial.trc, "walk.trc", nullptr, "", roles));
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message({}).find("walk.trc: no marker for l_heel (looked for L.Heel, LHEE, LHEEL; "
                             "name it in scene.walk.markers.l_heel)"),
            std::string::npos)
      << message({});
  EXPECT_EQ(message({{"l_heel", {"L_Calc"}}}), "");
  EXPECT_NE(message({{"l_heel", {"LCAL"}}}).find("the marker map's l_heel names 'LCAL'"),
            std::string::npos);
  // Names match without case or separators.
  EXPECT_EQ(message({{"l_heel", {"l.calc"}}}), "");

  // Without knee markers (and without a static trial) the knees cannot be found.
  SyntheticTrial no_knees = MakeTrial();
  no_knees.trc.marker_names[static_cast<std::size_t>(no_knees.trc.MarkerIndex("RKNM"))] = "X1";
  try {
    static_cast<void>(ClipFromMarkers(no_knees.trc, "walk.trc", nullptr, "", {}));
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(
        std::string(e.what()).find("no r_knee_lateral and _medial markers, and no static trial"),
        std::string::npos)
        << e.what();
  }
}

// A trial with no vertical axis (the pelvis beside the heels) is refused.
TEST(MarkerMotionTest, NoUpAxisIsAnError) {
  SyntheticTrial trial = MakeTrial();
  const Matrix3d tilt = Ry(45);
  for (TrcFrame& frame : trial.trc.frames) {
    for (auto& marker : frame.markers) {
      const Vector3d p = tilt * Vector3d(marker->x, marker->y, marker->z);
      marker = core::Vec3{p.x(), p.y(), p.z()};
    }
  }
  EXPECT_THROW(static_cast<void>(ClipFromMarkers(trial.trc, "tilted.trc", nullptr, "", {})),
               std::runtime_error);
}

// OpenSim's example: the walking trial lacks the knee and ankle markers, which come from the
// standing trial through the thigh and shank clusters.
class OpenSimTrialTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    walk_ = new TrcFile(ReadTrc(DataPath("motion/opensim_gait2354/subject01_walk1.trc")));
    static_ = new TrcFile(ReadTrc(DataPath("motion/opensim_gait2354/subject01_static.trc")));
    clip_ = new BvhClip(ClipFromMarkers(*walk_, "subject01_walk1.trc", static_,
                                        "subject01_static.trc", {}, &report_));
  }
  static void TearDownTestSuite() {
    delete walk_;
    delete static_;
    delete clip_;
  }
  static TrcFile* walk_;
  static TrcFile* static_;
  static BvhClip* clip_;
  static MarkerClipReport report_;
};
TrcFile* OpenSimTrialTest::walk_ = nullptr;
TrcFile* OpenSimTrialTest::static_ = nullptr;
BvhClip* OpenSimTrialTest::clip_ = nullptr;
MarkerClipReport OpenSimTrialTest::report_;

TEST_F(OpenSimTrialTest, FindsAPlausibleSkeleton) {
  RecordProperty("belt_m_s", std::to_string(report_.belt_speed_m_per_s));
  RecordProperty("pelvis_width_m", std::to_string(report_.pelvis_width_m));
  RecordProperty("thigh_m", std::to_string(report_.thigh_length_m[0]) + " " +
                                std::to_string(report_.thigh_length_m[1]));
  RecordProperty("shank_m", std::to_string(report_.shank_length_m[0]) + " " +
                                std::to_string(report_.shank_length_m[1]));
  EXPECT_EQ(report_.frames, 151);
  EXPECT_EQ(report_.up_axis, "+Y");
  EXPECT_EQ(report_.knee_ankle_source[0], "static trial");
  EXPECT_EQ(report_.knee_ankle_source[1], "static trial");
  EXPECT_TRUE(report_.has_trunk);
  // An adult's pelvis (ASIS to ASIS 0.20-0.30 m) and legs (thigh and shank 0.35-0.48 m, the
  // sides within 2 cm).
  EXPECT_GT(report_.pelvis_width_m, 0.20);
  EXPECT_LT(report_.pelvis_width_m, 0.30);
  for (std::size_t s = 0; s < 2; ++s) {
    EXPECT_GT(report_.thigh_length_m[s], 0.35);
    EXPECT_LT(report_.thigh_length_m[s], 0.48);
    EXPECT_GT(report_.shank_length_m[s], 0.35);
    EXPECT_LT(report_.shank_length_m[s], 0.48);
  }
  EXPECT_NEAR(report_.thigh_length_m[0], report_.thigh_length_m[1], 0.02);
  EXPECT_NEAR(report_.shank_length_m[0], report_.shank_length_m[1], 0.02);
  // Walking in place: the belt's speed is a walking speed.
  EXPECT_GT(report_.belt_speed_m_per_s, 0.8);
  EXPECT_LT(report_.belt_speed_m_per_s, 1.6);
}

// Over ground after the belt is taken out: the stance ankle (the lower) nearly stands still
// (median horizontal speed under a quarter of the belt's).
TEST_F(OpenSimTrialTest, TheStanceFootStandsStill) {
  std::vector<double> speeds;
  for (std::size_t k = 1; k + 1 < clip_->frames.size(); ++k) {
    const auto before = JointPositions(*clip_, static_cast<int>(k - 1));
    const auto now = JointPositions(*clip_, static_cast<int>(k));
    const auto after = JointPositions(*clip_, static_cast<int>(k + 1));
    const std::string foot = now.at("LeftFoot").y() < now.at("RightFoot").y() ? "Left" : "Right";
    const Vector3d v =
        (after.at(foot + "Foot") - before.at(foot + "Foot")) / (2 * clip_->frame_time_s);
    speeds.push_back(std::hypot(v.x(), v.z()));
  }
  std::nth_element(speeds.begin(), speeds.begin() + static_cast<std::ptrdiff_t>(speeds.size() / 2),
                   speeds.end());
  RecordProperty("stance_ankle_median_speed_m_s", std::to_string(speeds[speeds.size() / 2]));
  EXPECT_LT(speeds[speeds.size() / 2], 0.25 * report_.belt_speed_m_per_s);
}

// The knee angles agree with OpenSim's own inverse kinematics of the same trial
// (subject01_walk1_ik.mot: a scaled model fitted to all markers, 0.4-1.6 s). Flexion here is
// the knee joint's rotation about the epicondylar axis (its X channel), positive flexed; the
// IK's is negative flexed. The two define the segments' axes differently (a constant offset
// of some degrees); the curves agree once it is removed. Bounds: offset within 12 degrees, the
// residual's RMS under 3 degrees, over 73 frames per side.
TEST_F(OpenSimTrialTest, KneeFlexionMatchesOpenSimsInverseKinematics) {
  std::ifstream in(DataPath("motion/opensim_gait2354/subject01_walk1_ik.mot"));
  ASSERT_TRUE(in);
  std::string line;
  while (std::getline(in, line) && line != "endheader") {
  }
  std::getline(in, line);
  std::vector<std::string> columns;
  {
    std::istringstream header(line);
    std::string column;
    while (header >> column) columns.push_back(column);
  }
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) -
                                    columns.begin());
  };
  const std::size_t time = column("time");
  const std::size_t ik_knee[2] = {column("knee_angle_l"), column("knee_angle_r")};
  ASSERT_LT(ik_knee[1], columns.size());
  // The knees' X rotation channel (Z, Y, X: the third).
  int knee_channel[2];
  for (int s = 0; s < 2; ++s) {
    const int joint = clip_->FindJoint(s == 0 ? "LeftLeg" : "RightLeg");
    ASSERT_GE(joint, 0);
    knee_channel[s] = clip_->joints[static_cast<std::size_t>(joint)].first_channel + 2;
  }
  std::vector<double> difference[2];
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::vector<double> values;
    double v = 0;
    while (row >> v) values.push_back(v);
    if (values.size() != columns.size()) continue;
    // The clip's frame at that time (the TRC's first frame is at 0 s).
    const int f = static_cast<int>(std::lround(values[time] * walk_->data_rate_hz));
    ASSERT_LT(f, static_cast<int>(clip_->frames.size()));
    for (int s = 0; s < 2; ++s) {
      const double flexion_deg =
          clip_->frames[static_cast<std::size_t>(f)][static_cast<std::size_t>(knee_channel[s])];
      difference[s].push_back(flexion_deg + values[ik_knee[s]]);
    }
  }
  for (int s = 0; s < 2; ++s) {
    ASSERT_GT(difference[s].size(), 60u);
    double mean = 0;
    for (const double d : difference[s]) mean += d;
    mean /= static_cast<double>(difference[s].size());
    double sum_squares = 0;
    for (const double d : difference[s]) sum_squares += (d - mean) * (d - mean);
    const double rms_deg = std::sqrt(sum_squares / static_cast<double>(difference[s].size()));
    const std::string side = s == 0 ? "left" : "right";
    RecordProperty("knee_" + side + "_offset_deg", std::to_string(mean));
    RecordProperty("knee_" + side + "_rms_deg", std::to_string(rms_deg));
    EXPECT_LT(std::abs(mean), 12.0) << side;
    EXPECT_LT(rms_deg, 3.0) << side;
  }
}

// The standing trial's problems name it: a landmark it lacks, a cluster marker it lacks, a
// cluster whose markers lie on a line.
TEST_F(OpenSimTrialTest, TheStandingTrialsProblemsNameIt) {
  const auto message = [&](const TrcFile& standing) -> std::string {
    try {
      static_cast<void>(ClipFromMarkers(*walk_, "walk1.trc", &standing, "static.trc", {}));
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  };
  TrcFile no_medial = *static_;
  no_medial.marker_names[static_cast<std::size_t>(no_medial.MarkerIndex("R.Knee.Med"))] = "X";
  EXPECT_NE(message(no_medial).find("static.trc: no marker for r_knee_medial"), std::string::npos)
      << message(no_medial);
  TrcFile no_cluster = *static_;
  no_cluster.marker_names[static_cast<std::size_t>(no_cluster.MarkerIndex("L.Shank.Rear"))] = "X";
  EXPECT_NE(message(no_cluster)
                .find("static.trc: no marker L.Shank.Rear of the walking trial's "
                      "l_shank_cluster"),
            std::string::npos)
      << message(no_cluster);
  // The right thigh's three markers put on one line in every standing frame.
  TrcFile collinear = *static_;
  const int upper = collinear.MarkerIndex("R.Thigh.Upper");
  const int front = collinear.MarkerIndex("R.Thigh.Front");
  const int rear = collinear.MarkerIndex("R.Thigh.Rear");
  for (TrcFrame& frame : collinear.frames) {
    auto& m = frame.markers;
    const core::Vec3 a = *m[static_cast<std::size_t>(upper)];
    const core::Vec3 b = *m[static_cast<std::size_t>(front)];
    m[static_cast<std::size_t>(rear)] = a + 2.0 * (b - a);
  }
  EXPECT_NE(message(collinear).find("r_thigh_cluster's markers lie on a line"), std::string::npos)
      << message(collinear);
  // Without the standing trial: the walking trial has no knee markers.
  try {
    static_cast<void>(ClipFromMarkers(*walk_, "walk1.trc", nullptr, "", {}));
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("and no static trial with them (scene.walk.static_trial)"),
              std::string::npos)
        << e.what();
  }
}

// The recording drives the walk: a gait cycle of the trial's stride (its force plates give
// ~1.24 s) at a walking speed.
TEST_F(OpenSimTrialTest, DrivesAWalk) {
  const Mannequin mannequin(*clip_, 1.76);
  WalkConfig config;
  config.clip_path = "motion/opensim_gait2354/subject01_walk1.trc";
  const WalkMotion walk(*clip_, mannequin, config);
  RecordProperty("cycle_s", std::to_string(walk.cycle().duration_s));
  RecordProperty("cycle_match_deg", std::to_string(walk.cycle().match_error_deg));
  RecordProperty("speed_m_s", std::to_string(walk.cycle().speed_m_per_s));
  EXPECT_NEAR(walk.cycle().duration_s, 1.24, 0.06);
  EXPECT_LT(walk.cycle().match_error_deg, 5.0);
  EXPECT_GT(walk.cycle().speed_m_per_s, 0.8);
  EXPECT_LT(walk.cycle().speed_m_per_s, 1.6);
}

}  // namespace
}  // namespace trigait::sim
