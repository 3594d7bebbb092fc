#include "sim/bvh.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace trigait::sim {
namespace {

// A whitespace tokenizer that remembers the line of every token.
class Tokenizer {
 public:
  Tokenizer(const std::string& text, std::string source)
      : text_(text), source_(std::move(source)) {}

  bool AtEnd() {
    SkipSpace();
    return pos_ >= text_.size();
  }
  int line() const { return line_; }

  std::string Next(const char* what) {
    SkipSpace();
    if (pos_ >= text_.size()) Fail(std::string("unexpected end of file, expected ") + what);
    token_line_ = line_;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !IsSpace(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }

  void Expect(const std::string& keyword) {
    const std::string token = Next(keyword.c_str());
    if (token != keyword) FailAtToken("expected '" + keyword + "', found '" + token + "'");
  }

  double NextNumber(const char* what) {
    const std::string token = Next(what);
    errno = 0;
    char* end = nullptr;
    const double value = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(value)) {
      FailAtToken(std::string("expected a number (") + what + "), found '" + token + "'");
    }
    return value;
  }

  int NextInt(const char* what) {
    const double value = NextNumber(what);
    if (value != std::floor(value) || value < 0 || value > 1e7) {
      FailAtToken(std::string("expected a non-negative integer (") + what + ")");
    }
    return static_cast<int>(value);
  }

  [[noreturn]] void FailAtToken(const std::string& message) const {
    throw std::runtime_error("BVH " + source_ + " line " + std::to_string(token_line_) + ": " +
                             message);
  }
  [[noreturn]] void Fail(const std::string& message) const {
    throw std::runtime_error("BVH " + source_ + " line " + std::to_string(line_) + ": " + message);
  }

 private:
  static bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
  void SkipSpace() {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }

  const std::string& text_;
  std::string source_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int token_line_ = 1;
};

BvhChannel ParseChannel(Tokenizer& tokens) {
  const std::string name = tokens.Next("a channel name");
  if (name == "Xposition") return BvhChannel::kXposition;
  if (name == "Yposition") return BvhChannel::kYposition;
  if (name == "Zposition") return BvhChannel::kZposition;
  if (name == "Xrotation") return BvhChannel::kXrotation;
  if (name == "Yrotation") return BvhChannel::kYrotation;
  if (name == "Zrotation") return BvhChannel::kZrotation;
  tokens.FailAtToken("unknown channel '" + name + "'");
}

// Parses "{ OFFSET ... [CHANNELS ...] (JOINT ...|End Site ...)* }" after a joint's name.
void ParseJointBody(Tokenizer& tokens, BvhClip& clip, int index, int depth) {
  if (depth > 64) tokens.Fail("hierarchy nested deeper than 64 joints");
  tokens.Expect("{");
  tokens.Expect("OFFSET");
  for (int axis = 0; axis < 3; ++axis) {
    clip.joints[static_cast<std::size_t>(index)].offset[static_cast<std::size_t>(axis)] =
        tokens.NextNumber("offset");
  }
  while (true) {
    const std::string keyword = tokens.Next("CHANNELS, JOINT, End or }");
    if (keyword == "}") return;
    if (keyword == "CHANNELS") {
      BvhJoint& joint = clip.joints[static_cast<std::size_t>(index)];
      if (joint.end_site) tokens.FailAtToken("an End Site has no channels");
      if (!joint.channels.empty()) tokens.FailAtToken("CHANNELS given twice");
      const int count = tokens.NextInt("channel count");
      if (count < 1 || count > 6) tokens.FailAtToken("channel count must be 1..6");
      joint.first_channel = clip.channel_count;
      for (int i = 0; i < count; ++i) joint.channels.push_back(ParseChannel(tokens));
      clip.channel_count += count;
    } else if (keyword == "JOINT" || keyword == "End") {
      BvhJoint child;
      child.parent = index;
      if (keyword == "JOINT") {
        child.name = tokens.Next("a joint name");
      } else {
        tokens.Expect("Site");
        child.name = clip.joints[static_cast<std::size_t>(index)].name + "_End";
        child.end_site = true;
      }
      if (clip.joints[static_cast<std::size_t>(index)].end_site) {
        tokens.FailAtToken("an End Site cannot have children");
      }
      if (clip.joints.size() >= 1000) tokens.FailAtToken("more than 1000 joints");
      clip.joints.push_back(child);
      ParseJointBody(tokens, clip, static_cast<int>(clip.joints.size()) - 1, depth + 1);
    } else {
      tokens.FailAtToken("unexpected '" + keyword + "' in joint " +
                         clip.joints[static_cast<std::size_t>(index)].name);
    }
  }
}

}  // namespace

int BvhClip::FindJoint(const std::string& name) const {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

const std::vector<std::string>& CanonicalJointNames() {
  static const std::vector<std::string> names = {
      "Hips",         "LHipJoint",      "LeftUpLeg",      "LeftLeg",         "LeftFoot",
      "LeftToeBase",  "RHipJoint",      "RightUpLeg",     "RightLeg",        "RightFoot",
      "RightToeBase", "LowerBack",      "Spine",          "Spine1",          "Neck",
      "Neck1",        "Head",           "LeftShoulder",   "LeftArm",         "LeftForeArm",
      "LeftHand",     "LeftFingerBase", "LeftHandIndex1", "LThumb",          "RightShoulder",
      "RightArm",     "RightForeArm",   "RightHand",      "RightFingerBase", "RightHandIndex1",
      "RThumb"};
  return names;
}

int NormalizeJointNames(BvhClip& clip, const std::map<std::string, std::string>& joint_map) {
  // Other namings, file name -> trigait's: CMU's ASF names, then the Daz/Poser-friendly
  // conversion's (whose trunk has fewer joints: abdomen and chest stand for Spine and Spine1).
  static const std::vector<std::pair<std::string, std::string>> kAliases = {
      {"root", "Hips"},
      {"lhipjoint", "LHipJoint"},
      {"lfemur", "LeftUpLeg"},
      {"ltibia", "LeftLeg"},
      {"lfoot", "LeftFoot"},
      {"ltoes", "LeftToeBase"},
      {"rhipjoint", "RHipJoint"},
      {"rfemur", "RightUpLeg"},
      {"rtibia", "RightLeg"},
      {"rfoot", "RightFoot"},
      {"rtoes", "RightToeBase"},
      {"lowerback", "LowerBack"},
      {"upperback", "Spine"},
      {"thorax", "Spine1"},
      {"lowerneck", "Neck"},
      {"upperneck", "Neck1"},
      {"head", "Head"},
      {"lclavicle", "LeftShoulder"},
      {"lhumerus", "LeftArm"},
      {"lradius", "LeftForeArm"},
      {"lwrist", "LeftHand"},
      {"lhand", "LeftFingerBase"},
      {"lfingers", "LeftHandIndex1"},
      {"lthumb", "LThumb"},
      {"rclavicle", "RightShoulder"},
      {"rhumerus", "RightArm"},
      {"rradius", "RightForeArm"},
      {"rwrist", "RightHand"},
      {"rhand", "RightFingerBase"},
      {"rfingers", "RightHandIndex1"},
      {"rthumb", "RThumb"},
      {"hip", "Hips"},
      {"lButtock", "LHipJoint"},
      {"lThigh", "LeftUpLeg"},
      {"lShin", "LeftLeg"},
      {"lFoot", "LeftFoot"},
      {"rButtock", "RHipJoint"},
      {"rThigh", "RightUpLeg"},
      {"rShin", "RightLeg"},
      {"rFoot", "RightFoot"},
      {"abdomen", "Spine"},
      {"chest", "Spine1"},
      {"neck", "Neck"},
      {"lCollar", "LeftShoulder"},
      {"lShldr", "LeftArm"},
      {"lForeArm", "LeftForeArm"},
      {"lHand", "LeftHand"},
      {"rCollar", "RightShoulder"},
      {"rShldr", "RightArm"},
      {"rForeArm", "RightForeArm"},
      {"rHand", "RightHand"}};
  int renamed = 0;
  // Renames joint `index` (and its end site) to `name`.
  const auto rename = [&](int index, const std::string& name) {
    if (clip.FindJoint(name) >= 0) {
      throw std::runtime_error("BVH joint '" + clip.joints[static_cast<std::size_t>(index)].name +
                               "' cannot become '" + name + "': the clip has a joint of that name");
    }
    const std::string old_end = clip.joints[static_cast<std::size_t>(index)].name + "_End";
    clip.joints[static_cast<std::size_t>(index)].name = name;
    for (BvhJoint& joint : clip.joints) {
      if (joint.end_site && joint.parent == index && joint.name == old_end)
        joint.name = name + "_End";
    }
    ++renamed;
  };
  for (const auto& [canonical, file_name] : joint_map) {
    const int index = clip.FindJoint(file_name);
    if (index < 0) {
      throw std::runtime_error("the joint map gives " + canonical + " as '" + file_name +
                               "', which the clip has no joint of");
    }
    if (file_name != canonical) rename(index, canonical);
  }
  for (const auto& [file_name, canonical] : kAliases) {
    if (clip.FindJoint(canonical) >= 0) continue;
    const int index = clip.FindJoint(file_name);
    if (index >= 0 && !clip.joints[static_cast<std::size_t>(index)].end_site)
      rename(index, canonical);
  }
  return renamed;
}

std::vector<int> BvhClip::Children(int index) const {
  std::vector<int> children;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].parent == index) children.push_back(static_cast<int>(i));
  }
  return children;
}

BvhClip ParseBvh(const std::string& text, const std::string& source_name) {
  Tokenizer tokens(text, source_name);
  BvhClip clip;
  // Hierarchy: one root.
  tokens.Expect("HIERARCHY");
  tokens.Expect("ROOT");
  BvhJoint root;
  root.name = tokens.Next("the root's name");
  clip.joints.push_back(root);
  ParseJointBody(tokens, clip, 0, 0);

  // Motion header.
  tokens.Expect("MOTION");
  tokens.Expect("Frames:");
  const int frame_count = tokens.NextInt("frame count");
  tokens.Expect("Frame");
  tokens.Expect("Time:");
  clip.frame_time_s = tokens.NextNumber("frame time");
  if (!(clip.frame_time_s > 1e-5 && clip.frame_time_s < 10.0)) {
    tokens.FailAtToken("frame time must be in (1e-5, 10) s");
  }
  if (frame_count < 1) tokens.FailAtToken("the clip has no frames");
  if (clip.channel_count < 1) tokens.Fail("the hierarchy has no channels");

  // Frames: one line each with channel_count values.
  clip.frames.reserve(static_cast<std::size_t>(frame_count));
  int previous_line = -1;
  for (int f = 0; f < frame_count; ++f) {
    if (tokens.AtEnd()) {
      tokens.Fail("file ends after " + std::to_string(f) + " of " + std::to_string(frame_count) +
                  " frames");
    }
    const int frame_line = tokens.line();
    if (frame_line == previous_line) {
      tokens.Fail("frame " + std::to_string(f - 1) + " has more than " +
                  std::to_string(clip.channel_count) + " values");
    }
    std::vector<double> values(static_cast<std::size_t>(clip.channel_count));
    for (auto& value : values) {
      value = tokens.NextNumber("channel value");
    }
    if (tokens.line() != frame_line) {
      throw std::runtime_error("BVH " + source_name + " line " + std::to_string(frame_line) +
                               ": frame " + std::to_string(f) + " has fewer than " +
                               std::to_string(clip.channel_count) + " values");
    }
    previous_line = tokens.line();
    clip.frames.push_back(std::move(values));
  }
  if (!tokens.AtEnd()) tokens.Fail("more values than " + std::to_string(frame_count) + " frames");
  return clip;
}

BvhClip LoadBvh(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw std::runtime_error("cannot read motion clip '" + path + "'");
  std::ostringstream buffer;
  buffer << file.rdbuf();
  return ParseBvh(buffer.str(), path);
}

double WrapDeg(double angle_deg) {
  double wrapped = std::fmod(angle_deg, 360.0);
  if (wrapped > 180.0) wrapped -= 360.0;
  if (wrapped <= -180.0) wrapped += 360.0;
  return wrapped;
}

int RemoveSingleFrameSpikes(BvhClip& clip, double threshold_deg) {
  int replaced = 0;
  const std::size_t frame_count = clip.frames.size();
  if (frame_count < 3) return 0;
  for (const BvhJoint& joint : clip.joints) {
    for (std::size_t k = 0; k < joint.channels.size(); ++k) {
      const BvhChannel channel = joint.channels[k];
      if (channel != BvhChannel::kXrotation && channel != BvhChannel::kYrotation &&
          channel != BvhChannel::kZrotation) {
        continue;
      }
      const std::size_t c = static_cast<std::size_t>(joint.first_channel) + k;
      // A spike: far from both neighbours, which agree with each other.
      for (std::size_t f = 1; f + 1 < frame_count; ++f) {
        const double before = clip.frames[f - 1][c];
        const double value = clip.frames[f][c];
        const double after = clip.frames[f + 1][c];
        const double neighbours = WrapDeg(after - before);
        if (std::abs(WrapDeg(value - before)) > threshold_deg &&
            std::abs(WrapDeg(value - after)) > threshold_deg &&
            std::abs(neighbours) < 0.5 * threshold_deg) {
          clip.frames[f][c] = before + 0.5 * neighbours;
          ++replaced;
        }
      }
    }
  }
  return replaced;
}

}  // namespace trigait::sim
