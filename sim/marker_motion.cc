#include "sim/marker_motion.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace trigait::sim {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Track = std::vector<Vector3d>;  // a landmark's position per frame, metres
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kMaxGapS = 0.25;          // longest gap filled by interpolation
constexpr double kMinBeltSpeedMps = 0.05;  // slower: over ground
const double kMinUpCosine = std::cos(25.0 / kRadToDeg);

// The names looked for, per role: alternatives, each a set of markers (their centroid).
// OpenSim's example naming (R.ASIS, R.Knee.Lat, ...) and Vicon Plug-in Gait's (RASI, RKNE, ...).
using Alternatives = std::vector<std::vector<std::string>>;
const std::map<std::string, Alternatives>& KnownNames() {
  static const std::map<std::string, Alternatives> names = [] {
    std::map<std::string, Alternatives> n;
    n["r_asis"] = {{"R.ASIS"}, {"RASI"}, {"RASIS"}};
    n["l_asis"] = {{"L.ASIS"}, {"LASI"}, {"LASIS"}};
    n["sacrum"] = {{"V.Sacral"}, {"SACR"}, {"Sacrum"}, {"R.PSIS", "L.PSIS"}, {"RPSI", "LPSI"}};
    for (const std::string side : {"R", "L"}) {
      const std::string d = side + ".";  // OpenSim's prefix; Plug-in Gait's is the letter
      std::string r = side == "R" ? "r_" : "l_";
      n[r + "knee_lateral"] = {{d + "Knee.Lat"}, {side + "KNE"}};
      n[r + "knee_medial"] = {{d + "Knee.Med"}, {side + "KNM"}, {side + "MKN"}, {side + "MKNE"}};
      n[r + "ankle_lateral"] = {{d + "Ankle.Lat"}, {side + "ANK"}};
      n[r + "ankle_medial"] = {{d + "Ankle.Med"}, {side + "MED"}, {side + "MMA"}, {side + "ANM"}};
      n[r + "heel"] = {{d + "Heel"}, {side + "HEE"}, {side + "HEEL"}};
      n[r + "toe"] = {{d + "Toe.Tip"}, {side + "TOE"}};
      n[r + "mtp"] = {{d + "Toe.Med", d + "Toe.Lat"}, {side + "MT1", side + "MT5"}};
      n[r + "thigh_cluster"] = {{d + "Thigh.Upper", d + "Thigh.Front", d + "Thigh.Rear"}};
      n[r + "shank_cluster"] = {{d + "Shank.Upper", d + "Shank.Front", d + "Shank.Rear"}};
      n[r + "shoulder"] = {{d + "Acromium"}, {d + "Acromion"}, {side + "SHO"}};
      n[r + "elbow"] = {{d + "Elbow"}, {side + "ELB"}};
      n[r + "wrist"] = {{d + "Wrist.Med", d + "Wrist.Lat"}, {side + "WRA", side + "WRB"}};
    }
    n["head"] = {{"Top.Head", "R.Temple", "L.Temple"}, {"LFHD", "RFHD", "LBHD", "RBHD"}};
    return n;
  }();
  return names;
}

// A marker name compared without case and separators (".", "_", "-", " ").
std::string Folded(const std::string& name) {
  std::string folded;
  for (const char c : name) {
    if (c == '.' || c == '_' || c == '-' || c == ' ') continue;
    folded += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return folded;
}
int FindMarker(const TrcFile& trc, const std::string& name) {
  const int exact = trc.MarkerIndex(name);
  if (exact >= 0) return exact;
  for (std::size_t i = 0; i < trc.marker_names.size(); ++i) {
    if (Folded(trc.marker_names[i]) == Folded(name)) return static_cast<int>(i);
  }
  return -1;
}
std::string Joined(const std::vector<std::string>& names, const char* separator) {
  std::string text;
  for (const std::string& name : names) text += (text.empty() ? "" : separator) + name;
  return text;
}

// One trial: its markers filled and trimmed, and the roles found in it.
class Trial {
 public:
  Trial(const TrcFile& trc, std::string name, const MarkerRoles& overrides)
      : trc_(trc), name_(std::move(name)), overrides_(overrides) {}

  const std::string& name() const { return name_; }

  // The markers of `role` (indices), or none when the trial lacks them. A role the scenario
  // names must exist.
  std::optional<std::vector<int>> Markers(const std::string& role) const {
    const auto given = overrides_.find(role);
    if (given != overrides_.end()) {
      std::vector<int> indices;
      for (const std::string& marker : given->second) {
        const int index = FindMarker(trc_, marker);
        if (index < 0) {
          throw std::runtime_error(name_ + ": the marker map's " + role + " names '" + marker +
                                   "', which the file does not have");
        }
        indices.push_back(index);
      }
      return indices;
    }
    const auto known = KnownNames().find(role);
    if (known == KnownNames().end()) return std::nullopt;
    for (const std::vector<std::string>& alternative : known->second) {
      std::vector<int> indices;
      for (const std::string& marker : alternative) {
        const int index = FindMarker(trc_, marker);
        if (index >= 0) indices.push_back(index);
      }
      if (indices.size() == alternative.size()) return indices;
    }
    return std::nullopt;
  }
  // As Markers, but a missing role is an error that says what was tried.
  std::vector<int> Required(const std::string& role, const std::string& why = "") const {
    if (auto indices = Markers(role)) return *indices;
    std::vector<std::string> tried;
    const auto known = KnownNames().find(role);
    if (known != KnownNames().end()) {
      for (const auto& alternative : known->second) tried.push_back(Joined(alternative, "+"));
    }
    throw std::runtime_error(name_ + ": no marker for " + role + " (looked for " +
                             Joined(tried, ", ") + "; name it in scene.walk.markers." + role + ")" +
                             why);
  }
  void Use(const std::vector<int>& indices) {
    for (const int index : indices) used_.push_back(index);
  }

  // Fills the used markers' gaps up to kMaxGapS and finds the frames where all are present.
  // Throws for a longer gap inside that range.
  void Prepare(int* filled_samples) {
    std::sort(used_.begin(), used_.end());
    used_.erase(std::unique(used_.begin(), used_.end()), used_.end());
    const int frame_count = static_cast<int>(trc_.frames.size());
    const int max_gap = static_cast<int>(std::floor(kMaxGapS * trc_.data_rate_hz));
    const double metres = trc_.metres_per_unit();
    positions_.assign(trc_.marker_names.size(), {});
    first_ = 0;
    last_ = frame_count - 1;
    for (const int marker : used_) {
      std::vector<std::optional<Vector3d>> track(static_cast<std::size_t>(frame_count));
      for (int f = 0; f < frame_count; ++f) {
        const auto& sample = trc_.frames[static_cast<std::size_t>(f)].markers;
        const auto& p = sample[static_cast<std::size_t>(marker)];
        if (p && p->IsFinite())
          track[static_cast<std::size_t>(f)] = metres * Vector3d(p->x, p->y, p->z);
      }
      // Linear interpolation over the short gaps between two samples.
      int previous = -1;
      for (int f = 0; f < frame_count; ++f) {
        if (!track[static_cast<std::size_t>(f)]) continue;
        if (previous >= 0 && f - previous > 1 && f - previous - 1 <= max_gap) {
          const Vector3d a = *track[static_cast<std::size_t>(previous)];
          const Vector3d b = *track[static_cast<std::size_t>(f)];
          for (int g = previous + 1; g < f; ++g) {
            const double u = static_cast<double>(g - previous) / (f - previous);
            track[static_cast<std::size_t>(g)] = a + u * (b - a);
            ++*filled_samples;
          }
        }
        previous = f;
      }
      int first = 0;
      while (first < frame_count && !track[static_cast<std::size_t>(first)]) ++first;
      int last = frame_count - 1;
      while (last >= 0 && !track[static_cast<std::size_t>(last)]) --last;
      if (first > last) {
        throw std::runtime_error(name_ + ": marker " +
                                 trc_.marker_names[static_cast<std::size_t>(marker)] +
                                 " has no sample");
      }
      first_ = std::max(first_, first);
      last_ = std::min(last_, last);
      positions_[static_cast<std::size_t>(marker)] = std::move(track);
    }
    if (first_ > last_) throw std::runtime_error(name_ + ": no frame has every marker needed");
    for (const int marker : used_) {
      const auto& track = positions_[static_cast<std::size_t>(marker)];
      for (int f = first_; f <= last_; ++f) {
        if (!track[static_cast<std::size_t>(f)]) {
          std::ostringstream message;
          message << name_ << ": marker " << trc_.marker_names[static_cast<std::size_t>(marker)]
                  << " is missing from " << trc_.frames[static_cast<std::size_t>(f)].time_s
                  << " s for longer than " << kMaxGapS << " s";
          throw std::runtime_error(message.str());
        }
      }
    }
  }
  int first_frame() const { return first_; }
  int frame_count() const { return last_ - first_ + 1; }
  int dropped_frames() const { return static_cast<int>(trc_.frames.size()) - frame_count(); }

  // A marker's position in prepared frame k (0 = first_frame).
  Vector3d At(int marker, int k) const {
    return *positions_[static_cast<std::size_t>(marker)][static_cast<std::size_t>(first_ + k)];
  }
  // The centroid of `markers` per prepared frame.
  Track Centroid(const std::vector<int>& markers) const {
    Track track(static_cast<std::size_t>(frame_count()), Vector3d::Zero());
    for (int k = 0; k < frame_count(); ++k) {
      for (const int m : markers) track[static_cast<std::size_t>(k)] += At(m, k);
      track[static_cast<std::size_t>(k)] /= static_cast<double>(markers.size());
    }
    return track;
  }
  // The markers' mean positions over the prepared frames (for the static trial), 3 x n.
  Eigen::Matrix3Xd Mean(const std::vector<int>& markers) const {
    Eigen::Matrix3Xd mean = Eigen::Matrix3Xd::Zero(3, static_cast<Eigen::Index>(markers.size()));
    for (std::size_t i = 0; i < markers.size(); ++i) {
      for (int k = 0; k < frame_count(); ++k)
        mean.col(static_cast<Eigen::Index>(i)) += At(markers[i], k);
    }
    return mean / frame_count();
  }
  const std::string& marker_name(int index) const {
    return trc_.marker_names[static_cast<std::size_t>(index)];
  }
  double rate_hz() const { return trc_.data_rate_hz; }

 private:
  const TrcFile& trc_;
  std::string name_;
  const MarkerRoles& overrides_;
  std::vector<int> used_;
  std::vector<std::vector<std::optional<Vector3d>>> positions_;
  int first_ = 0;
  int last_ = -1;
};

// The median of values (not empty).
double Median(std::vector<double> values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}
Vector3d MedianVector(const Track& vectors) {
  Vector3d median;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> values;
    for (const Vector3d& v : vectors) values.push_back(v[axis]);
    median[axis] = Median(values);
  }
  return median;
}
double MedianDistance(const Track& a, const Track& b) {
  std::vector<double> values;
  for (std::size_t k = 0; k < a.size(); ++k) values.push_back((a[k] - b[k]).norm());
  return Median(values);
}

// A segment frame (columns x, y, z) from its y axis and a reference for x.
Matrix3d FrameFromYAndX(const Vector3d& y_axis, const Vector3d& x_reference) {
  const Vector3d y = y_axis.normalized();
  const Vector3d x = (x_reference - x_reference.dot(y) * y).normalized();
  Matrix3d frame;
  frame << x, y, x.cross(y);
  return frame;
}
// A segment frame from its z axis and a reference for x.
Matrix3d FrameFromZAndX(const Vector3d& z_axis, const Vector3d& x_reference) {
  const Vector3d z = z_axis.normalized();
  const Vector3d x = (x_reference - x_reference.dot(z) * z).normalized();
  Matrix3d frame;
  frame << x, z.cross(x), z;
  return frame;
}

// Z-Y-X Euler angles (degrees) of R = Rz(z) Ry(y) Rx(x), the nearest to `previous` modulo 360.
std::array<double, 3> EulerZyxDeg(const Matrix3d& r, const std::array<double, 3>* previous) {
  std::array<double, 3> angles{std::atan2(r(1, 0), r(0, 0)) * kRadToDeg,
                               std::asin(std::clamp(-r(2, 0), -1.0, 1.0)) * kRadToDeg,
                               std::atan2(r(2, 1), r(2, 2)) * kRadToDeg};
  if (previous != nullptr) {
    for (std::size_t i = 0; i < 3; ++i) {
      angles[i] = (*previous)[i] + WrapDeg(angles[i] - (*previous)[i]);
    }
  }
  return angles;
}

// One joint of the clip being built: its rest offset and its rotation per frame.
struct JointBuild {
  std::string name;
  int parent = -1;
  Vector3d offset = Vector3d::Zero();
  std::vector<Matrix3d> rotation;  // relative to the parent, per frame (empty: identity)
  bool end_site = false;
};

}  // namespace

const std::vector<std::string>& MarkerRoleNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& [role, alternatives] : KnownNames()) n.push_back(role);
    n.push_back("r_psis");
    n.push_back("l_psis");
    std::sort(n.begin(), n.end());
    return n;
  }();
  return names;
}

BvhClip ClipFromMarkers(const TrcFile& walk_file, const std::string& name,
                        const TrcFile* static_file, const std::string& static_name,
                        const MarkerRoles& roles, MarkerClipReport* report) {
  MarkerClipReport found;
  Trial walk(walk_file, name, roles);
  std::optional<Trial> standing;
  if (static_file != nullptr) standing.emplace(*static_file, static_name, roles);

  // The pelvis: ASIS and sacrum (or the PSIS midpoint, when the map names both PSIS).
  const std::vector<int> r_asis = walk.Required("r_asis");
  const std::vector<int> l_asis = walk.Required("l_asis");
  std::vector<int> sacrum;
  if (roles.count("r_psis") != 0 && roles.count("l_psis") != 0) {
    sacrum = walk.Required("r_psis");
    const std::vector<int> left = walk.Required("l_psis");
    sacrum.insert(sacrum.end(), left.begin(), left.end());
  } else {
    sacrum = walk.Required("sacrum");
  }
  walk.Use(r_asis);
  walk.Use(l_asis);
  walk.Use(sacrum);

  // Per side: heel and toe (and mtp), knee and ankle landmarks from the walk or the static
  // trial's clusters.
  struct SideMarkers {
    std::vector<int> heel, toe;
    std::optional<std::vector<int>> mtp;
    // Knee (ankle): lateral and medial in the walk, or the cluster (walk indices) with the
    // static trial's cluster and landmarks.
    std::array<std::optional<std::vector<int>>, 2> lateral, medial, cluster;
    std::array<Eigen::Matrix3Xd, 2> static_cluster;
    std::array<Vector3d, 2> static_lateral, static_medial;
    std::optional<std::vector<int>> shoulder, elbow, wrist;
  };
  std::array<SideMarkers, 2> sides;                            // 0 left, 1 right
  std::vector<std::pair<int, std::vector<int>>> static_needs;  // (side * 2 + which, markers)
  for (int s = 0; s < 2; ++s) {
    const std::string r = s == 0 ? "l_" : "r_";
    SideMarkers& side = sides[static_cast<std::size_t>(s)];
    side.heel = walk.Required(r + "heel");
    side.toe = walk.Required(r + "toe");
    side.mtp = walk.Markers(r + "mtp");
    walk.Use(side.heel);
    walk.Use(side.toe);
    if (side.mtp) walk.Use(*side.mtp);
    for (int which = 0; which < 2; ++which) {  // 0 knee, 1 ankle
      const std::string joint = which == 0 ? "knee" : "ankle";
      const auto w = static_cast<std::size_t>(which);
      side.lateral[w] = walk.Markers(r + joint + "_lateral");
      side.medial[w] = walk.Markers(r + joint + "_medial");
      if (side.lateral[w] && side.medial[w]) {
        walk.Use(*side.lateral[w]);
        walk.Use(*side.medial[w]);
        continue;
      }
      // From the static trial, through the segment's cluster.
      const std::string cluster_role = r + (which == 0 ? "thigh" : "shank") + "_cluster";
      const std::string why = "; the walking trial has no " + r + joint +
                              "_lateral and _medial markers, so they come from the static trial "
                              "through the " +
                              cluster_role;
      if (!standing) {
        throw std::runtime_error(name + ": no " + r + joint +
                                 "_lateral and _medial markers, and no static trial with them "
                                 "(scene.walk.static_trial)");
      }
      side.cluster[w] = walk.Required(cluster_role, why);
      if (side.cluster[w]->size() < 3) {
        throw std::runtime_error(name + ": the " + cluster_role +
                                 " needs at least three markers for a rigid fit, it has " +
                                 std::to_string(side.cluster[w]->size()));
      }
      walk.Use(*side.cluster[w]);
      // The same markers by name in the static trial, and its landmarks.
      std::vector<int> in_static;
      for (const int marker : *side.cluster[w]) {
        const int index = FindMarker(*static_file, walk.marker_name(marker));
        if (index < 0) {
          throw std::runtime_error(static_name + ": no marker " + walk.marker_name(marker) +
                                   " of the walking trial's " + cluster_role);
        }
        in_static.push_back(index);
      }
      const std::vector<int> lateral = standing->Required(r + joint + "_lateral");
      const std::vector<int> medial = standing->Required(r + joint + "_medial");
      standing->Use(in_static);
      standing->Use(lateral);
      standing->Use(medial);
      static_needs.push_back({s * 2 + which, in_static});
      static_needs.push_back({s * 2 + which, lateral});
      static_needs.push_back({s * 2 + which, medial});
    }
    side.shoulder = walk.Markers(r + "shoulder");
    side.elbow = walk.Markers(r + "elbow");
    side.wrist = walk.Markers(r + "wrist");
    for (const auto* markers : {&side.shoulder, &side.elbow, &side.wrist}) {
      if (*markers) walk.Use(**markers);
    }
  }
  const std::optional<std::vector<int>> head = walk.Markers("head");
  if (head) walk.Use(*head);
  found.has_trunk = sides[0].shoulder.has_value() && sides[1].shoulder.has_value();

  // Gaps filled, ends trimmed; the static trial's means.
  walk.Prepare(&found.filled_samples);
  found.frames = walk.frame_count();
  found.dropped_end_frames = walk.dropped_frames();
  if (standing) {
    int static_filled = 0;
    standing->Prepare(&static_filled);
    for (std::size_t i = 0; i < static_needs.size(); i += 3) {
      const int s = static_needs[i].first / 2;
      const int which = static_needs[i].first % 2;
      SideMarkers& side = sides[static_cast<std::size_t>(s)];
      const auto w = static_cast<std::size_t>(which);
      side.static_cluster[w] = standing->Mean(static_needs[i].second);
      side.static_lateral[w] = standing->Mean(static_needs[i + 1].second).rowwise().mean();
      side.static_medial[w] = standing->Mean(static_needs[i + 2].second).rowwise().mean();
      // A cluster in a line (or a point) has no orientation.
      const Eigen::Matrix3Xd centred =
          side.static_cluster[w].colwise() - side.static_cluster[w].rowwise().mean();
      const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(centred);
      if (svd.singularValues()[1] < 1e-3) {
        throw std::runtime_error(static_name + ": the " + std::string(s == 0 ? "l_" : "r_") +
                                 (which == 0 ? "thigh" : "shank") +
                                 "_cluster's markers lie on a line: no rigid fit");
      }
    }
  }
  const int n = walk.frame_count();
  const double rate_hz = walk.rate_hz();

  // Landmarks in the file's axes, metres.
  Track rasis = walk.Centroid(r_asis);
  Track lasis = walk.Centroid(l_asis);
  Track sacral = walk.Centroid(sacrum);
  struct SideTracks {
    Track heel, toe, mtp, knee_lateral, knee_medial, ankle_lateral, ankle_medial;
    std::optional<Track> shoulder, elbow, wrist;
  };
  std::array<SideTracks, 2> tracks;
  for (int s = 0; s < 2; ++s) {
    const SideMarkers& side = sides[static_cast<std::size_t>(s)];
    SideTracks& t = tracks[static_cast<std::size_t>(s)];
    t.heel = walk.Centroid(side.heel);
    t.toe = walk.Centroid(side.toe);
    if (side.mtp) t.mtp = walk.Centroid(*side.mtp);
    for (std::size_t w = 0; w < 2; ++w) {
      Track& lateral = w == 0 ? t.knee_lateral : t.ankle_lateral;
      Track& medial = w == 0 ? t.knee_medial : t.ankle_medial;
      if (side.lateral[w] && side.medial[w]) {
        lateral = walk.Centroid(*side.lateral[w]);
        medial = walk.Centroid(*side.medial[w]);
        continue;
      }
      // CAST: the static cluster fitted onto the walking cluster carries the landmarks.
      lateral.resize(static_cast<std::size_t>(n));
      medial.resize(static_cast<std::size_t>(n));
      const std::vector<int>& cluster = *side.cluster[w];
      Eigen::Matrix3Xd moving(3, static_cast<Eigen::Index>(cluster.size()));
      for (int k = 0; k < n; ++k) {
        for (std::size_t i = 0; i < cluster.size(); ++i) {
          moving.col(static_cast<Eigen::Index>(i)) = walk.At(cluster[i], k);
        }
        const Eigen::Matrix4d fit = Eigen::umeyama(side.static_cluster[w], moving, false);
        const Matrix3d rotation = fit.topLeftCorner<3, 3>();
        const Vector3d translation = fit.topRightCorner<3, 1>();
        lateral[static_cast<std::size_t>(k)] = rotation * side.static_lateral[w] + translation;
        medial[static_cast<std::size_t>(k)] = rotation * side.static_medial[w] + translation;
      }
    }
    found.knee_ankle_source[static_cast<std::size_t>(s)] =
        side.cluster[0] || side.cluster[1] ? "static trial" : "walking trial";
    if (side.shoulder) t.shoulder = walk.Centroid(*side.shoulder);
    if (side.elbow) t.elbow = walk.Centroid(*side.elbow);
    if (side.wrist) t.wrist = walk.Centroid(*side.wrist);
  }
  std::optional<Track> head_track;
  if (head) head_track = walk.Centroid(*head);

  // Axes: up is the file axis nearest to the mean pelvis-above-heels direction; forward the
  // pelvis's mean heading. M maps the file's axes onto the clip's (x left, y up, z forward).
  Vector3d above = Vector3d::Zero();
  Vector3d heading = Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    above += 0.5 * (rasis[i] + lasis[i]) - 0.5 * (tracks[0].heel[i] + tracks[1].heel[i]);
    heading += 0.5 * (rasis[i] + lasis[i]) - sacral[i];
  }
  Eigen::Index up_index = 0;
  above.cwiseAbs().maxCoeff(&up_index);
  if (!(above.norm() > 0) || std::abs(above[up_index]) < kMinUpCosine * above.norm()) {
    throw std::runtime_error(name +
                             ": no file axis is within 25 degrees of up (the pelvis above "
                             "the heels)");
  }
  Vector3d up = Vector3d::Zero();
  up[up_index] = above[up_index] > 0 ? 1.0 : -1.0;
  found.up_axis = std::string(above[up_index] > 0 ? "+" : "-") + "XYZ"[up_index];
  const Vector3d forward = heading - heading.dot(up) * up;
  if (!(forward.norm() > 1e-6 * n)) {
    throw std::runtime_error(name + ": the pelvis markers give no forward direction");
  }
  Matrix3d to_clip;
  to_clip.row(1) = up.transpose();
  to_clip.row(2) = forward.normalized().transpose();
  to_clip.row(0) = up.cross(forward.normalized()).transpose();
  auto convert = [&](Track& track) {
    for (Vector3d& p : track) p = to_clip * p;
  };
  std::vector<Track*> all{&rasis, &lasis, &sacral};
  for (SideTracks& t : tracks) {
    for (Track* track : {&t.heel, &t.toe, &t.mtp, &t.knee_lateral, &t.knee_medial, &t.ankle_lateral,
                         &t.ankle_medial}) {
      if (!track->empty()) all.push_back(track);  // (mtp without its markers is empty)
    }
    for (auto* track : {&t.shoulder, &t.elbow, &t.wrist}) {
      if (*track) all.push_back(&**track);
    }
  }
  if (head_track) all.push_back(&*head_track);
  for (Track* track : all) convert(*track);

  // A treadmill: the stance heel's median horizontal velocity is the belt's; moving every
  // position on by the belt's travel makes the stance foot stand still.
  if (n >= 3) {
    std::vector<double> vx, vz;
    for (int k = 1; k + 1 < n; ++k) {
      const auto i = static_cast<std::size_t>(k);
      const int s = tracks[0].heel[i].y() < tracks[1].heel[i].y() ? 0 : 1;
      const Track& heel = tracks[static_cast<std::size_t>(s)].heel;
      const Vector3d v = 0.5 * rate_hz * (heel[i + 1] - heel[i - 1]);
      vx.push_back(v.x());
      vz.push_back(v.z());
    }
    const Vector3d belt(Median(vx), 0.0, Median(vz));
    if (belt.norm() > kMinBeltSpeedMps) {
      found.belt_speed_m_per_s = belt.norm();
      for (Track* track : all) {
        for (int k = 0; k < n; ++k) (*track)[static_cast<std::size_t>(k)] -= belt * (k / rate_hz);
      }
    }
  }

  // The pelvis frame per frame, and Harrington's hip joint centres (rigid in the pelvis).
  std::vector<Matrix3d> pelvis(static_cast<std::size_t>(n));
  Track root(static_cast<std::size_t>(n));
  {
    std::vector<double> widths, depths;
    for (int k = 0; k < n; ++k) {
      const auto i = static_cast<std::size_t>(k);
      const Vector3d asis_mid = 0.5 * (rasis[i] + lasis[i]);
      pelvis[i] = FrameFromZAndX(asis_mid - sacral[i], lasis[i] - rasis[i]);
      widths.push_back((lasis[i] - rasis[i]).norm());
      depths.push_back((asis_mid - sacral[i]).norm());
    }
    found.pelvis_width_m = Median(widths);
    found.pelvis_depth_m = Median(depths);
    if (!(found.pelvis_width_m > 0.05 && found.pelvis_depth_m > 0.02)) {
      throw std::runtime_error(name + ": the pelvis markers are too close together (ASIS to ASIS " +
                               std::to_string(found.pelvis_width_m) + " m)");
    }
    // The root (the pelvis's centre): half the depth behind the ASIS midpoint.
    for (int k = 0; k < n; ++k) {
      const auto i = static_cast<std::size_t>(k);
      root[i] = 0.5 * (rasis[i] + lasis[i]) - 0.5 * found.pelvis_depth_m * pelvis[i].col(2);
    }
  }
  const double pw = found.pelvis_width_m;
  const double pd = found.pelvis_depth_m;
  // Harrington et al. 2007 (mm in the paper; here metres), relative to the root.
  const double hip_lateral_m = 0.33 * pw + 0.0073;
  const Vector3d hip_offset_left(hip_lateral_m, -0.30 * pw - 0.0109,
                                 -0.24 * pd - 0.0099 + 0.5 * pd);

  std::vector<JointBuild> joints;
  auto add = [&](const std::string& joint_name, int parent, const Vector3d& offset,
                 std::vector<Matrix3d> rotation = {}, bool end_site = false) {
    joints.push_back({joint_name, parent, offset, std::move(rotation), end_site});
    return static_cast<int>(joints.size()) - 1;
  };
  add("Hips", -1, Vector3d::Zero(), pelvis);

  // Legs.
  for (int s = 0; s < 2; ++s) {
    const SideTracks& t = tracks[static_cast<std::size_t>(s)];
    const std::string side = s == 0 ? "Left" : "Right";
    const double lateral_sign = s == 0 ? 1.0 : -1.0;  // the subject's left is +x
    const Vector3d hip_offset(lateral_sign * hip_offset_left.x(), hip_offset_left.y(),
                              hip_offset_left.z());
    Track hip(static_cast<std::size_t>(n)), knee(hip.size()), ankle(hip.size()), mtp(hip.size());
    std::vector<Matrix3d> thigh(hip.size()), shank(hip.size()), foot(hip.size());
    Track toe_in_foot(hip.size()), tip_in_foot(hip.size());
    for (int k = 0; k < n; ++k) {
      const auto i = static_cast<std::size_t>(k);
      hip[i] = root[i] + pelvis[i] * hip_offset;
      knee[i] = 0.5 * (t.knee_lateral[i] + t.knee_medial[i]);
      ankle[i] = 0.5 * (t.ankle_lateral[i] + t.ankle_medial[i]);
      // Without mtp markers, the toe joint three quarters of the way from ankle to toe tip.
      mtp[i] = t.mtp.empty() ? Vector3d(ankle[i] + 0.75 * (t.toe[i] - ankle[i])) : t.mtp[i];
      const Vector3d knee_axis = lateral_sign * (t.knee_lateral[i] - t.knee_medial[i]);
      const Vector3d ankle_axis = lateral_sign * (t.ankle_lateral[i] - t.ankle_medial[i]);
      thigh[i] = FrameFromYAndX(hip[i] - knee[i], knee_axis);
      shank[i] = FrameFromYAndX(knee[i] - ankle[i], ankle_axis);
      foot[i] = FrameFromZAndX(t.toe[i] - t.heel[i], shank[i].col(0));
      toe_in_foot[i] = foot[i].transpose() * (mtp[i] - ankle[i]);
      tip_in_foot[i] = foot[i].transpose() * (t.toe[i] - mtp[i]);
    }
    const auto index = static_cast<std::size_t>(s);
    found.thigh_length_m[index] = MedianDistance(hip, knee);
    found.shank_length_m[index] = MedianDistance(knee, ankle);
    std::vector<Matrix3d> hip_rotation(hip.size()), knee_rotation(hip.size()),
        ankle_rotation(hip.size());
    for (std::size_t i = 0; i < hip.size(); ++i) {
      hip_rotation[i] = pelvis[i].transpose() * thigh[i];
      knee_rotation[i] = thigh[i].transpose() * shank[i];
      ankle_rotation[i] = shank[i].transpose() * foot[i];
    }
    const int up_leg = add(side + "UpLeg", 0, hip_offset, hip_rotation);
    const int leg =
        add(side + "Leg", up_leg, Vector3d(0, -found.thigh_length_m[index], 0), knee_rotation);
    const int foot_joint =
        add(side + "Foot", leg, Vector3d(0, -found.shank_length_m[index], 0), ankle_rotation);
    const int toe = add(side + "ToeBase", foot_joint, MedianVector(toe_in_foot));
    add(side + "ToeBase_End", toe, MedianVector(tip_in_foot), {}, true);
  }

  // Trunk, head and arms, when both shoulders have markers.
  if (found.has_trunk) {
    const Track& r_shoulder = *tracks[1].shoulder;
    const Track& l_shoulder = *tracks[0].shoulder;
    Track shoulder_mid(static_cast<std::size_t>(n)), lumbar_in_pelvis(shoulder_mid.size());
    for (std::size_t i = 0; i < shoulder_mid.size(); ++i) {
      shoulder_mid[i] = 0.5 * (r_shoulder[i] + l_shoulder[i]);
      lumbar_in_pelvis[i] = pelvis[i].transpose() * (0.25 * (shoulder_mid[i] - root[i]));
    }
    const Vector3d lumbar_offset = MedianVector(lumbar_in_pelvis);
    Track lumbar(shoulder_mid.size());
    std::vector<Matrix3d> thorax(shoulder_mid.size()), spine_rotation(shoulder_mid.size());
    for (std::size_t i = 0; i < shoulder_mid.size(); ++i) {
      lumbar[i] = root[i] + pelvis[i] * lumbar_offset;
      thorax[i] = FrameFromYAndX(shoulder_mid[i] - lumbar[i], l_shoulder[i] - r_shoulder[i]);
      spine_rotation[i] = pelvis[i].transpose() * thorax[i];
    }
    const double trunk_m = MedianDistance(shoulder_mid, lumbar);
    const int spine = add("Spine", 0, lumbar_offset, spine_rotation);
    // Spine1 at the shoulders' level; the neck and head above it, the shoulder girdle beside.
    const int spine1 = add("Spine1", spine, Vector3d(0, trunk_m, 0));
    // The head's top above the shoulders (0.25 m without head markers).
    double head_m = 0.25;
    if (head_track) {
      std::vector<double> heights;
      for (std::size_t i = 0; i < shoulder_mid.size(); ++i) {
        heights.push_back(((*head_track)[i] - shoulder_mid[i]).dot(thorax[i].col(1)));
      }
      head_m = std::max(0.1, Median(heights));
    }
    const int neck = add("Neck1", spine1, Vector3d(0, 0.15 * head_m, 0));
    const int head_joint = add("Head", neck, Vector3d(0, 0.25 * head_m, 0));
    add("Head_End", head_joint, Vector3d(0, 0.6 * head_m, 0), {}, true);
    for (int s = 0; s < 2; ++s) {
      const SideTracks& t = tracks[static_cast<std::size_t>(s)];
      const std::string side = s == 0 ? "Left" : "Right";
      Track shoulder_in_thorax(shoulder_mid.size());
      for (std::size_t i = 0; i < shoulder_mid.size(); ++i) {
        shoulder_in_thorax[i] = thorax[i].transpose() * ((*t.shoulder)[i] - shoulder_mid[i]);
      }
      // Without elbow and wrist markers the arm hangs straight (0.30 m upper arm, 0.25 m
      // forearm; the mannequin gives them Winter's lengths).
      double upper_arm_m = 0.30, forearm_m = 0.25;
      std::vector<Matrix3d> arm_rotation, forearm_rotation;
      if (t.elbow && t.wrist) {
        upper_arm_m = MedianDistance(*t.shoulder, *t.elbow);
        forearm_m = MedianDistance(*t.elbow, *t.wrist);
        for (std::size_t i = 0; i < shoulder_mid.size(); ++i) {
          const Matrix3d upper = FrameFromYAndX((*t.shoulder)[i] - (*t.elbow)[i], thorax[i].col(0));
          const Matrix3d lower = FrameFromYAndX((*t.elbow)[i] - (*t.wrist)[i], upper.col(0));
          arm_rotation.push_back(thorax[i].transpose() * upper);
          forearm_rotation.push_back(upper.transpose() * lower);
        }
      }
      const int girdle = add(side + "Shoulder", spine1, Vector3d::Zero());
      const int arm = add(side + "Arm", girdle, MedianVector(shoulder_in_thorax), arm_rotation);
      const int forearm =
          add(side + "ForeArm", arm, Vector3d(0, -upper_arm_m, 0), forearm_rotation);
      const int hand = add(side + "Hand", forearm, Vector3d(0, -forearm_m, 0));
      add(side + "Hand_End", hand, Vector3d(0, -0.08, 0), {}, true);
    }
  }

  // Every frame finite (coincident landmarks would give none).
  for (const JointBuild& joint : joints) {
    for (std::size_t i = 0; i < joint.rotation.size(); ++i) {
      if (!joint.rotation[i].allFinite()) {
        std::ostringstream message;
        message << name << ": the " << joint.name << " segment has no orientation at frame "
                << walk.first_frame() + static_cast<int>(i) + 1
                << " (its landmarks coincide or lie on a line)";
        throw std::runtime_error(message.str());
      }
    }
  }

  // The clip: channels (root: X/Y/Z position, then Z, Y, X rotation; the others Z, Y, X).
  BvhClip clip;
  clip.frame_time_s = 1.0 / rate_hz;
  for (const JointBuild& joint : joints) {
    BvhJoint j;
    j.name = joint.name;
    j.parent = joint.parent;
    j.offset = {joint.offset.x(), joint.offset.y(), joint.offset.z()};
    j.end_site = joint.end_site;
    j.first_channel = clip.channel_count;
    if (!joint.end_site) {
      if (joint.parent < 0) {
        j.channels = {BvhChannel::kXposition, BvhChannel::kYposition, BvhChannel::kZposition};
      }
      for (const BvhChannel c :
           {BvhChannel::kZrotation, BvhChannel::kYrotation, BvhChannel::kXrotation}) {
        j.channels.push_back(c);
      }
    }
    clip.channel_count += static_cast<int>(j.channels.size());
    clip.joints.push_back(std::move(j));
  }
  std::vector<std::array<double, 3>> previous(joints.size());
  for (int k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    std::vector<double> frame;
    frame.reserve(static_cast<std::size_t>(clip.channel_count));
    frame.insert(frame.end(), {root[i].x(), root[i].y(), root[i].z()});
    for (std::size_t j = 0; j < joints.size(); ++j) {
      if (joints[j].end_site) continue;
      const Matrix3d rotation =
          joints[j].rotation.empty() ? Matrix3d::Identity() : joints[j].rotation[i];
      previous[j] = EulerZyxDeg(rotation, k == 0 ? nullptr : &previous[j]);
      frame.insert(frame.end(), previous[j].begin(), previous[j].end());
    }
    clip.frames.push_back(std::move(frame));
  }
  if (report != nullptr) *report = found;
  return clip;
}

}  // namespace trigait::sim
