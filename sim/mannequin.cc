#include "sim/mannequin.h"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace trigait::sim {
namespace {

using V3 = std::array<double, 3>;

double Length(const V3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }
V3 Scaled(const V3& v, double s) { return {s * v[0], s * v[1], s * v[2]}; }
bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string Fmt(double value) {
  std::ostringstream out;
  out << std::setprecision(9) << value;
  return out.str();
}
std::string Fmt(const V3& v) { return Fmt(v[0]) + " " + Fmt(v[1]) + " " + Fmt(v[2]); }

// Limb radii as fractions of body height (plausible girths; thigh 0.075 m at H = 1.76 m).
constexpr double kThighRadius = 0.0425;
constexpr double kShankRadius = 0.029;
constexpr double kFootRadius = 0.020;
constexpr double kToeRadius = 0.013;
constexpr double kClavicleRadius = 0.022;
constexpr double kUpperArmRadius = 0.025;
constexpr double kForearmRadius = 0.020;
constexpr double kPalmRadius = 0.018;
constexpr double kFingerRadius = 0.010;
constexpr double kNeckRadius = 0.030;
constexpr double kOtherRadius = 0.012;

}  // namespace

Mannequin::Mannequin(const BvhClip& clip, double height_m) : height_m_(height_m) {
  if (!(height_m >= 1.0 && height_m <= 2.5)) {
    throw std::invalid_argument("subject height " + std::to_string(height_m) +
                                " m is outside 1.0-2.5 m");
  }
  clip_.joints = clip.joints;
  clip_.channel_count = clip.channel_count;
  clip_.frame_time_s = clip.frame_time_s;
  const double H = height_m;

  // The clip's leg bones give the body scale g = H / H_clip.
  auto bone_units = [&](const char* name) {
    const int index = clip.FindJoint(name);
    if (index < 0) throw std::runtime_error(std::string("motion clip has no joint '") + name + "'");
    const double length = Length(clip.joints[static_cast<std::size_t>(index)].offset);
    if (!(length > 1e-9))
      throw std::runtime_error(std::string("clip bone ") + name + " has length 0");
    return length;
  };
  for (const char* name : {"LeftUpLeg", "RightUpLeg"}) bone_units(name);
  const double leg_units = 0.5 * (bone_units("LeftLeg") + bone_units("RightLeg") +
                                  bone_units("LeftFoot") + bone_units("RightFoot"));
  const double clip_height_units = leg_units / (0.245 + 0.246);
  g_m_per_unit_ = H / clip_height_units;

  // Default: every offset times g.
  std::vector<double> factor(clip.joints.size(), g_m_per_unit_);
  auto offset_units = [&](const std::string& name) -> V3 {
    const int index = clip.FindJoint(name);
    return index < 0 ? V3{0, 0, 0} : clip.joints[static_cast<std::size_t>(index)].offset;
  };
  auto set_factor = [&](const std::string& name, double value) {
    const int index = clip.FindJoint(name);
    if (index >= 0 && std::isfinite(value) && value > 0) {
      factor[static_cast<std::size_t>(index)] = value;
    }
  };
  auto set_length = [&](const std::string& name, double length_m) {
    const double units = Length(offset_units(name));
    if (units > 1e-9) set_factor(name, length_m / units);
  };
  for (const std::string side : {"Left", "Right"}) {
    // Winter: thigh 0.245 H, shank 0.246 H, upper arm 0.186 H, forearm 0.146 H.
    set_length(side + "Leg", 0.245 * H);
    set_length(side + "Foot", 0.246 * H);
    set_length(side + "ForeArm", 0.186 * H);
    set_length(side + "Hand", 0.146 * H);
    // Ankle to toe tip: the foot length 0.152 H minus the heel behind the ankle (~1/4).
    const double toe_units =
        Length(offset_units(side + "ToeBase")) + Length(offset_units(side + "ToeBase_End"));
    if (toe_units > 1e-9) {
      set_factor(side + "ToeBase", 0.75 * 0.152 * H / toe_units);
      set_factor(side + "ToeBase_End", 0.75 * 0.152 * H / toe_units);
    }
    // Hand: wrist to finger tip 0.108 H.
    const double hand_units =
        Length(offset_units(side + "HandIndex1")) + Length(offset_units(side + "HandIndex1_End"));
    if (hand_units > 1e-9) {
      set_factor(side + "HandIndex1", 0.108 * H / hand_units);
      set_factor(side + "HandIndex1_End", 0.108 * H / hand_units);
    }
  }
  // Trunk: the spine bones stretch so that hip joint to shoulder joint spans 0.288 H vertically
  // in the rest pose; neck and head so that shoulder to the head's end site spans 0.182 H.
  const double hip_drop_m = -offset_units("LeftUpLeg")[1] * g_m_per_unit_;
  const double shoulder_rise_m = offset_units("LeftArm")[1] * g_m_per_unit_;
  const double spine_units = offset_units("Spine")[1] + offset_units("Spine1")[1];
  if (spine_units > 1e-9) {
    const double f = (0.288 * H - hip_drop_m - shoulder_rise_m) / spine_units;
    set_factor("Spine", f);
    set_factor("Spine1", f);
  }
  const double head_units =
      offset_units("Neck1")[1] + offset_units("Head")[1] + offset_units("Head_End")[1];
  if (head_units > 1e-9) {
    const double f = (0.182 * H + shoulder_rise_m) / head_units;
    for (const char* name : {"Neck1", "Head", "Head_End"}) set_factor(name, f);
  }

  offsets_m_.resize(clip.joints.size());
  for (std::size_t i = 0; i < clip.joints.size(); ++i) {
    offsets_m_[i] = Scaled(clip.joints[i].offset, factor[i]);
  }
  offsets_m_[0] = {0, 0, 0};  // the root's position comes from the motion
  BuildMjcf();
}

const std::string& Mannequin::body_name(int index) const {
  return clip_.joints[static_cast<std::size_t>(index)].name;
}

void Mannequin::AppendGeoms(int index, int depth, std::string& xml) {
  const double H = height_m_;
  const std::string pad(static_cast<std::size_t>(2 * depth + 2), ' ');
  const std::string& name = body_name(index);
  int count = 0;
  auto capsule = [&](const V3& from, const V3& to, double radius, const std::string& kind) {
    const std::string geom_name = name + "_" + kind + std::to_string(count++);
    xml += pad + "<geom name=\"" + geom_name + "\" type=\"capsule\" fromto=\"" + Fmt(from) + " " +
           Fmt(to) + "\" size=\"" + Fmt(radius) + "\"/>\n";
    return geom_name;
  };
  auto ellipsoid = [&](const V3& pos, const V3& size, const std::string& kind) {
    xml += pad + "<geom name=\"" + name + "_" + kind + std::to_string(count++) +
           "\" type=\"ellipsoid\" pos=\"" + Fmt(pos) + "\" size=\"" + Fmt(size) + "\"/>\n";
  };
  const V3 origin{0, 0, 0};

  // Body-level volumes (BVH axes: x lateral, y up, z forward).
  if (index == 0) {
    const double hip_drop = -offset_m(clip_.FindJoint("LeftUpLeg"))[1];
    ellipsoid({0, -0.4 * hip_drop, 0}, {0.085 * H, 0.06 * H, 0.058 * H}, "pelvis");
  }
  if (name == "Spine1") ellipsoid({0, -0.02 * H, 0}, {0.09 * H, 0.05 * H, 0.058 * H}, "shoulders");

  // One volume per bone to each child.
  for (int child : clip_.Children(index)) {
    const V3& o = offset_m(child);
    const double length = Length(o);
    if (length < 1e-6) continue;
    const std::string& c = body_name(child);
    if (EndsWith(c, "UpLeg")) {
      continue;  // inside the pelvis
    } else if (EndsWith(c, "Leg")) {
      capsule(origin, o, kThighRadius * H, "thigh");
    } else if (EndsWith(c, "Foot")) {
      capsule(origin, o, kShankRadius * H, "shank");
    } else if (EndsWith(c, "ToeBase")) {
      // Heel to ball of the foot, the sole at the ankle height below the ankle.
      const double r = kFootRadius * H;
      const double sole_y = -(ankle_height_m() - r);
      foot_geoms_.push_back(
          capsule({0, sole_y, -(0.25 * 0.152 * H - r)}, {o[0], sole_y, o[2]}, r, "foot"));
    } else if (EndsWith(c, "ToeBase_End")) {
      // The toes, their underside on the sole's level (the toe body sits at the ball).
      const double r = kToeRadius * H;
      const V3& toe_base = offset_m(index);
      const double y = -(ankle_height_m() - r) - toe_base[1];
      foot_geoms_.push_back(capsule({0, y, 0}, {o[0], y, o[2]}, r, "toes"));
    } else if (c == "Spine") {
      ellipsoid(Scaled(o, 0.5), {0.075 * H, 0.5 * length + 0.02 * H, 0.055 * H}, "abdomen");
    } else if (c == "Spine1") {
      ellipsoid(Scaled(o, 0.5), {0.085 * H, 0.5 * length + 0.025 * H, 0.06 * H}, "chest");
    } else if (c == "Neck1" || c == "Head") {
      capsule(origin, o, kNeckRadius * H, "neck");
    } else if (c == "Head_End") {
      ellipsoid(Scaled(o, 0.5), {0.045 * H, std::max(0.5 * length, 0.06 * H), 0.055 * H}, "head");
    } else if (EndsWith(c, "ForeArm")) {
      capsule(origin, o, kUpperArmRadius * H, "upperarm");
    } else if (EndsWith(c, "Arm")) {
      capsule(origin, o, kClavicleRadius * H, "clavicle");
    } else if (EndsWith(c, "Hand")) {
      capsule(origin, o, kForearmRadius * H, "forearm");
    } else if (EndsWith(c, "HandIndex1")) {
      capsule(origin, o, kPalmRadius * H, "palm");
    } else if (EndsWith(c, "HandIndex1_End")) {
      capsule(origin, o, kFingerRadius * H, "fingers");
    } else {
      capsule(origin, o, kOtherRadius * H, "bone");
    }
  }
}

void Mannequin::AppendBody(int index, int depth, std::string& xml) {
  const std::string pad(static_cast<std::size_t>(2 * depth), ' ');
  const std::string& name = body_name(index);
  xml += pad + "<body name=\"" + name + "\" pos=\"" + Fmt(offset_m(index)) + "\">\n";
  xml += pad + "  <joint name=\"" + name + "\" type=\"" + (index == 0 ? "free" : "ball") + "\"/>\n";
  // Kinematic playback only: a token inertia keeps the compiler happy for geom-less bodies.
  xml += pad + "  <inertial pos=\"0 0 0\" mass=\"1\" diaginertia=\"0.01 0.01 0.01\"/>\n";
  AppendGeoms(index, depth, xml);
  for (int child : clip_.Children(index)) {
    if (!clip_.joints[static_cast<std::size_t>(child)].end_site) {
      AppendBody(child, depth + 1, xml);
    }
  }
  xml += pad + "</body>\n";
}

void Mannequin::BuildMjcf() {
  std::string xml;
  xml += "<mujoco model=\"trigait_mannequin\">\n";
  xml += "  <compiler angle=\"radian\"/>\n";
  xml += "  <option gravity=\"0 0 0\"/>\n";
  xml += "  <default><geom contype=\"0\" conaffinity=\"0\" rgba=\"0.8 0.6 0.5 1\"/></default>\n";
  xml += "  <worldbody>\n";
  xml += "    <geom name=\"floor\" type=\"plane\" size=\"0 0 1\" rgba=\"0.5 0.5 0.5 1\"/>\n";
  foot_geoms_.clear();
  AppendBody(0, 2, xml);
  xml += "  </worldbody>\n";
  xml += "</mujoco>\n";
  mjcf_ = std::move(xml);
}

}  // namespace trigait::sim
