#pragma once
// trigait's mannequin: a body tree that follows a BVH clip's hierarchy (one body per BVH joint,
// a free joint at the root, ball joints elsewhere), with bone DIRECTIONS from the clip's rest
// offsets and segment LENGTHS from the subject's height and Winter's anthropometric proportions
// (D. A. Winter, Biomechanics and Motor Control of Human Movement, 4th ed., Wiley 2009,
// Fig. 4.1, segment lengths as fractions of body height H):
//   hip joint (greater trochanter) height 0.530 H, knee 0.285 H, ankle 0.039 H,
//   thigh 0.245 H, shank 0.246 H, foot length 0.152 H, foot breadth 0.055 H,
//   trunk (hip joint to glenohumeral joint) 0.288 H, shoulder to vertex 0.182 H,
//   upper arm 0.186 H, forearm 0.146 H, hand 0.108 H, hip breadth 0.191 H,
//   shoulder breadth 0.259 H, head breadth ~0.087 H.
// Segments Winter does not list (pelvis offsets to the hip joints, clavicles, toes, thumbs) keep
// the clip's own lengths times the body scale g = H / H_clip, where H_clip = (clip thigh + clip
// shank) / (0.245 + 0.246) is the height Winter's proportions imply for the clip's legs; the
// root translation of the clip is scaled by the same g, so feet do not slide.
// Geometry: capsules along the limb bones, ellipsoids for pelvis, trunk and head; radii are
// fractions of H chosen to give plausible limb girths (thigh 0.075 m, shank 0.051 m at
// H = 1.76 m). All geoms are for rendering only (no contacts, kinematic playback).
// Frames: every body's rest frame has the BVH file's axes (Y up, the skeleton facing +Z, its
// left toward +X); the root's free joint carries the conversion to the world W (z up).
#include <array>
#include <string>
#include <vector>

#include "sim/bvh.h"

namespace trigait::sim {

/// The mannequin's skeleton in metres, derived from a clip and a body height.
class Mannequin {
 public:
  /// Builds the skeleton of `clip` scaled to `height_m` (1.0-2.5 m). Throws
  /// std::invalid_argument for a bad height and std::runtime_error if the clip lacks the leg
  /// joints LeftUpLeg/LeftLeg/LeftFoot/RightUpLeg/RightLeg/RightFoot or their bones are zero.
  Mannequin(const BvhClip& clip, double height_m);

  /// The MJCF document (floor plane plus the body tree), loadable by MuJoCo 2.2.2.
  const std::string& Mjcf() const { return mjcf_; }

  /// The scaled rest offset of BVH joint `index` from its parent, metres, BVH axes.
  const std::array<double, 3>& offset_m(int index) const {
    return offsets_m_[static_cast<std::size_t>(index)];
  }
  /// The body scale g (metres per clip length unit) applied to the root translation.
  double body_scale_m_per_unit() const { return g_m_per_unit_; }
  double height_m() const { return height_m_; }
  double thigh_length_m() const { return 0.245 * height_m_; }
  double shank_length_m() const { return 0.246 * height_m_; }
  /// Height of the ankle joint above the sole (Winter: 0.039 H).
  double ankle_height_m() const { return 0.039 * height_m_; }
  /// The MuJoCo body name of BVH joint `index` (the BVH name).
  const std::string& body_name(int index) const;
  /// Names of the geoms that form the soles (the feet and toes), for grounding.
  const std::vector<std::string>& foot_geom_names() const { return foot_geoms_; }
  const BvhClip& clip() const { return clip_; }

 private:
  void BuildMjcf();
  void AppendBody(int index, int depth, std::string& xml);
  void AppendGeoms(int index, int depth, std::string& xml);

  BvhClip clip_;  // hierarchy only (frames dropped)
  double height_m_;
  double g_m_per_unit_ = 0.0;
  std::vector<std::array<double, 3>> offsets_m_;
  std::vector<std::string> foot_geoms_;
  std::string mjcf_;
};

}  // namespace trigait::sim
