#pragma once
// Marker recordings as motion: a TRC file of skin markers (a lab's own walking trial) becomes a
// BVH clip with the joint tree and names trigait's mannequin reads (Hips, LeftUpLeg, LeftLeg,
// LeftFoot, LeftToeBase, ..., Spine, Spine1, Neck1, Head, LeftArm, LeftForeArm, LeftHand), so it
// drives the mannequin exactly as a motion-capture clip does (sim/walk_motion.h).
//
// The method, frame by frame:
// 1. Landmarks: each role (below) is the centroid of its markers. Gaps of a used marker up to
//    0.25 s are filled by linear interpolation; frames at either end where a used marker is
//    still missing are dropped; a longer gap inside the trial is an error naming it.
// 2. Hip joint centres: Harrington et al.'s regression (J Biomech 40:595-602, 2007) in the
//    pelvis frame (origin the ASIS midpoint, x anterior, y superior, z lateral), from the pelvic
//    width PW (ASIS to ASIS) and depth PD (ASIS midpoint to the sacrum marker or the PSIS
//    midpoint), in mm: x = -0.24 PD - 9.9, y = -0.30 PW - 10.9, z = +/-(0.33 PW + 7.3).
//    PW and PD are the trial's medians, so the hips are rigid in the pelvis.
// 3. Knee and ankle centres: the midpoints of the lateral and medial epicondyle (malleolus)
//    markers. When the walking trial lacks them, from the static trial by the calibrated
//    anatomical system technique (Cappozzo et al., Clin Biomech 10:171-178, 1995): the
//    landmarks' mean standing positions are carried into each walking frame by the rigid motion
//    of the thigh's (shank's) marker cluster, fitted by least squares (Umeyama's method without
//    scale, Eigen::umeyama; Soederkvist & Wedin, J Biomech 26:1473-1477, 1993).
// 4. Axes: up is the file axis nearest to the mean pelvis-above-heels direction (it must be
//    within 25 degrees of one); forward the pelvis's mean heading. The clip has BVH's axes
//    (Y up, facing +Z, the subject's left +X) and metres.
// 5. A treadmill: the median horizontal velocity of the lower heel (the stance foot) is the
//    belt's; above 0.05 m/s every position moves on by the belt's travel, so the stance foot
//    stands still and the walk travels as over ground.
// 6. Segments: pelvis (x from right to left ASIS, z toward the ASIS midpoint from the sacrum),
//    thigh (y from knee to hip, x the knee's epicondyle axis), shank (y from ankle to knee, x
//    the malleolar axis), foot (z from heel to toe, x the shank's), thorax (y from the lumbar
//    point to the shoulders' midpoint, x from right to left shoulder), upper arm and forearm
//    (y up the bone, x the parent's); the lumbar point sits a quarter of the way from the
//    pelvis to the shoulders. Each joint's rotation is its segment's frame relative to its
//    parent's, as Z-Y-X Euler angles (the CMU clips' channel order). Bone lengths are the
//    trial's medians. The toe joint is the metatarsal heads' markers' midpoint, or without
//    them three quarters of the way from the ankle to the toe marker. Without shoulder markers
//    the clip has legs and pelvis only; without an elbow or wrist marker that arm hangs
//    straight; the head and hands follow their parents.
#include <array>
#include <map>
#include <string>
#include <vector>

#include "sim/bvh.h"
#include "sim/trc.h"

namespace trigait::sim {

/// Which markers give a landmark: role -> the markers whose centroid it is (overriding the
/// names trigait looks for; MarkerRoleNames lists the roles).
using MarkerRoles = std::map<std::string, std::vector<std::string>>;

/// The roles: r_asis, l_asis, sacrum (or r_psis and l_psis), and per side (r_, l_):
/// knee_lateral, knee_medial, ankle_lateral, ankle_medial, heel, toe (the toe tip), mtp (the
/// metatarsal heads, optional), thigh_cluster, shank_cluster (three or more markers each, for
/// the static trial's landmarks), shoulder, elbow, wrist (optional); head (optional).
const std::vector<std::string>& MarkerRoleNames();

/// What the conversion found (for logs and tests).
struct MarkerClipReport {
  int frames = 0;                   ///< frames in the clip
  int dropped_end_frames = 0;       ///< frames dropped at the ends (a marker missing)
  int filled_samples = 0;           ///< marker samples filled by interpolation
  double belt_speed_m_per_s = 0.0;  ///< the treadmill's speed taken out (0 over ground)
  std::string up_axis;              ///< the file's up axis: "+Y", "+Z", ...
  double pelvis_width_m = 0.0;
  double pelvis_depth_m = 0.0;
  /// Per side (0 left, 1 right): where knee and ankle came from ("walking trial" or "static
  /// trial"), thigh and shank lengths.
  std::array<std::string, 2> knee_ankle_source;
  std::array<double, 2> thigh_length_m{};
  std::array<double, 2> shank_length_m{};
  bool has_trunk = false;  ///< shoulder markers found: trunk and arms from markers
};

/// Converts a walking trial (and the static trial, when the walking trial lacks the knee and
/// ankle markers) into a clip; `name` (the file's) names it in errors. Throws
/// std::runtime_error naming the file and the role for a landmark no marker gives (with the
/// names tried), a gap too long to fill, a cluster of fewer than three markers, or no up axis.
BvhClip ClipFromMarkers(const TrcFile& walk, const std::string& name, const TrcFile* static_trial,
                        const std::string& static_name, const MarkerRoles& roles = {},
                        MarkerClipReport* report = nullptr);

}  // namespace trigait::sim
