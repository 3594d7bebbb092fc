#pragma once
// A BVH (Biovision Hierarchy) motion-capture file: the skeleton's joint tree with rest offsets
// and channel layout, and the frames of channel values. Rotations are Euler angles in degrees,
// composed in the order the channels are listed (for CMU's "Zrotation Yrotation Xrotation":
// R = Rz(z) Ry(y) Rx(x)); a child's position in its parent's frame is offset + translation.
#include <array>
#include <map>
#include <string>
#include <vector>

namespace trigait::sim {

/// What one channel of a BVH joint drives.
enum class BvhChannel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

/// One joint of the hierarchy (or an "End Site", which has no channels).
struct BvhJoint {
  std::string name;              ///< "Hips", "LeftUpLeg", ...; end sites: "<parent>_End".
  int parent = -1;               ///< Index into BvhClip::joints, -1 for the root.
  std::array<double, 3> offset;  ///< Rest offset from the parent, in the file's length unit.
  std::vector<BvhChannel> channels;
  int first_channel = 0;  ///< Index of this joint's first value in a frame.
  bool end_site = false;
};

/// A parsed clip: joints in file order (parents before children) and frames of values.
struct BvhClip {
  std::vector<BvhJoint> joints;
  int channel_count = 0;
  double frame_time_s = 0.0;
  /// frames[f][c]: value of channel c in frame f (degrees or length units).
  std::vector<std::vector<double>> frames;

  /// Index of the joint named `name`, or -1.
  int FindJoint(const std::string& name) const;
  /// The children of joint `index` (including end sites).
  std::vector<int> Children(int index) const;
};

/// Parses BVH text. Throws std::runtime_error "BVH <source_name> line N: ..." on any syntax
/// error, unknown channel, frame with the wrong number of values, or non-finite number.
BvhClip ParseBvh(const std::string& text, const std::string& source_name);

/// Reads and parses the file at `path` (throws std::runtime_error naming the path if it cannot
/// be read).
BvhClip LoadBvh(const std::string& path);

/// Gives the joints their names as trigait reads them (CMU's MotionBuilder-friendly BVH naming:
/// Hips, LHipJoint, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase, ..., Spine1, LeftArm, ...):
/// first every joint `joint_map` names (trigait's name -> the file's), then, for a name still
/// missing, the other namings CMU's clips circulate with: the ASF names of the original
/// subjects (root, lhipjoint, lfemur, ltibia, lfoot, ltoes, lowerback, upperback, thorax,
/// lhumerus, ...) and the Daz/Poser-friendly conversion's (hip, lButtock, lThigh, lShin, lFoot,
/// abdomen, chest, lShldr, ...). End sites follow their joints ("<name>_End"). Returns how many
/// joints were renamed. Throws std::runtime_error naming the joint when the map names a joint
/// the clip lacks or two joints would share a name.
int NormalizeJointNames(BvhClip& clip, const std::map<std::string, std::string>& joint_map = {});

/// The names trigait reads a clip's joints by (the keys a joint map may have).
const std::vector<std::string>& CanonicalJointNames();

/// Replaces single-frame spikes in rotation channels: a value that differs from both its
/// neighbours by more than `threshold_deg` (angles compared modulo 360) while the neighbours
/// agree within threshold_deg / 2 becomes the neighbours' mean. CMU's toe and hand channels
/// carry such one-frame glitches. Returns how many values were replaced.
int RemoveSingleFrameSpikes(BvhClip& clip, double threshold_deg = 30.0);

/// Wraps an angle difference to (-180, 180] degrees.
double WrapDeg(double angle_deg);

}  // namespace trigait::sim
