#include "sim/world.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "sim/data_paths.h"
#include "sim/trc.h"

namespace trigait::sim {
namespace {

std::string Fmt(double value) {
  std::ostringstream out;
  out.precision(9);
  out << value;
  return out.str();
}

std::string BoardMjcf(const BoardConfig& board) {
  const double yaw_rad = board.yaw_deg * std::numbers::pi / 180.0;
  // Box half sizes: x along the board's width, y its thickness (the face normal), z height.
  return "<mujoco model=\"trigait_board\">\n"
         "  <compiler angle=\"radian\"/>\n"
         "  <worldbody>\n"
         "    <geom name=\"floor\" type=\"plane\" size=\"0 0 1\" contype=\"0\" "
         "conaffinity=\"0\"/>\n"
         "    <geom name=\"board\" type=\"box\" contype=\"0\" conaffinity=\"0\" pos=\"" +
         Fmt(board.p_W_center_m.x) + " " + Fmt(board.p_W_center_m.y) + " " +
         Fmt(board.p_W_center_m.z) + "\" size=\"" + Fmt(0.5 * board.width_m) + " " +
         Fmt(0.5 * board.thickness_m) + " " + Fmt(0.5 * board.height_m) + "\" euler=\"0 0 " +
         Fmt(yaw_rad) +
         "\"/>\n"
         "  </worldbody>\n"
         "</mujoco>\n";
}

}  // namespace

core::ConfigProblems BoardConfig::Problems() const {
  core::ConfigCheck check;
  check
      .Require(p_W_center_m.IsFinite() && std::abs(p_W_center_m.x) <= 1000.0 &&
                   std::abs(p_W_center_m.y) <= 1000.0 && std::abs(p_W_center_m.z) <= 1000.0,
               "center_m", "coordinates must be finite and within 1000 m")
      .Range("width_m", width_m, 0.001, 20.0)
      .Range("height_m", height_m, 0.001, 20.0)
      .Range("thickness_m", thickness_m, 0.001, 20.0)
      .Range("yaw_deg", yaw_deg, -360.0, 360.0);
  return check.problems();
}

core::ConfigProblems SceneConfig::Problems() const {
  core::ConfigCheck check;
  if (kind == Kind::kStaticBoard) {
    check.Nested("board", board.Problems());
  } else {
    check.Nested("walk", walk.Problems());
  }
  return check.problems();
}

World::World(const SceneConfig& config) : config_(config) {
  core::ThrowIfInvalid("scene", config.Problems());
  if (config.kind == SceneConfig::Kind::kStaticBoard) {
    mjcf_ = BoardMjcf(config.board);
    Load(mjcf_);
    target_m_ = config.board.p_W_center_m;
    tracked_points_ = TrackedPointsOf(config);
    mj_kinematics(model_, data_);
    posed_ = true;
    return;
  }

  // The walk: clip, mannequin, motion.
  BvhClip clip;
  if (config.walk.is_marker_recording()) {
    // A marker recording (and its standing trial) becomes a clip.
    const std::string walk_path = DataPath(config.walk.clip_path);
    const TrcFile walk_trial = ReadTrc(walk_path);
    std::optional<TrcFile> static_trial;
    std::string static_path;
    if (!config.walk.static_trial_path.empty()) {
      static_path = DataPath(config.walk.static_trial_path);
      static_trial = ReadTrc(static_path);
    }
    clip = ClipFromMarkers(walk_trial, walk_path, static_trial ? &*static_trial : nullptr,
                           static_path, config.walk.markers, &marker_report_);
  } else {
    clip = LoadBvh(DataPath(config.walk.clip_path));
  }
  NormalizeJointNames(clip, config.walk.joint_map);
  RemoveSingleFrameSpikes(clip);
  mannequin_ = std::make_unique<Mannequin>(clip, config.walk.subject_height_m);
  walk_ = std::make_unique<WalkMotion>(clip, *mannequin_, config.walk);
  mjcf_ = mannequin_->Mjcf();
  Load(mjcf_);

  // Where each BVH joint's rotation goes in qpos.
  const BvhClip& hierarchy = mannequin_->clip();
  joint_qpos_address_.assign(hierarchy.joints.size(), -1);
  for (std::size_t j = 0; j < hierarchy.joints.size(); ++j) {
    if (hierarchy.joints[j].end_site) continue;
    const int id = mj_name2id(model_, mjOBJ_JOINT, hierarchy.joints[j].name.c_str());
    if (id < 0) throw std::runtime_error("mannequin has no joint " + hierarchy.joints[j].name);
    joint_qpos_address_[j] = model_->jnt_qposadr[id];
  }
  // The tracked joints' bodies.
  const std::pair<core::JointId, const char*> bodies[] = {
      {core::JointId::kHipLeft, "LeftUpLeg"},  {core::JointId::kHipRight, "RightUpLeg"},
      {core::JointId::kKneeLeft, "LeftLeg"},   {core::JointId::kKneeRight, "RightLeg"},
      {core::JointId::kAnkleLeft, "LeftFoot"}, {core::JointId::kAnkleRight, "RightFoot"}};
  for (const auto& [joint, name] : bodies) {
    const int id = mj_name2id(model_, mjOBJ_BODY, name);
    if (id < 0) throw std::runtime_error(std::string("mannequin has no body ") + name);
    point_body_[static_cast<int>(joint)] = id;
  }
  tracked_points_ = TrackedPointsOf(config);

  // The chains from the root to the tracked bodies (each body's BVH joint is named as it).
  std::vector<bool> on_chain(static_cast<std::size_t>(model_->nbody), false);
  for (const int body : point_body_) {
    for (int b = body; b > 0; b = model_->body_parentid[b])
      on_chain[static_cast<std::size_t>(b)] = true;
  }
  chain_joints_.assign(hierarchy.joints.size(), false);
  for (int b = 1; b < model_->nbody; ++b) {  // MuJoCo numbers parents before children
    if (!on_chain[static_cast<std::size_t>(b)]) continue;
    const char* name = mj_id2name(model_, mjOBJ_BODY, b);
    int bvh_joint = -1;
    for (std::size_t j = 0; j < hierarchy.joints.size(); ++j) {
      if (name != nullptr && hierarchy.joints[j].name == name) bvh_joint = static_cast<int>(j);
    }
    if (bvh_joint < 0)
      throw std::runtime_error(std::string("mannequin body without a joint: ") + name);
    chain_bodies_.push_back(b);
    chain_bvh_joint_.push_back(bvh_joint);
    chain_joints_[static_cast<std::size_t>(bvh_joint)] = true;
  }
  GroundTheWalk();
}

std::vector<core::JointId> World::TrackedPointsOf(const SceneConfig& config) {
  if (config.kind == SceneConfig::Kind::kStaticBoard) return {core::JointId::kTarget};
  return {core::kGaitJoints.begin(), core::kGaitJoints.end()};
}

World::~World() {
  if (data_ != nullptr) mj_deleteData(data_);
  if (model_ != nullptr) mj_deleteModel(model_);
}

void World::Load(const std::string& xml) {
  // MuJoCo 2.2.2 loads XML from a file or a virtual file system; the VFS is ~2 MB.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* kName = "trigait_scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), kName, static_cast<int>(xml.size())) != 0) {
    throw std::runtime_error("MuJoCo: cannot create the scene file in its VFS");
  }
  const int index = mj_findFileVFS(vfs.get(), kName);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1000] = "";
  model_ = mj_loadXML(kName, vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (model_ == nullptr)
    throw std::runtime_error(std::string("MuJoCo cannot load the scene: ") + error);
  data_ = mj_makeData(model_);
  if (data_ == nullptr) throw std::runtime_error("MuJoCo: mj_makeData failed");
}

void World::ApplyPose(const MannequinPose& pose) {
  mjtNum* qpos = data_->qpos;
  const int root = joint_qpos_address_[0];
  qpos[root + 0] = pose.p_W_root_m.x;
  qpos[root + 1] = pose.p_W_root_m.y;
  qpos[root + 2] = pose.p_W_root_m.z;
  for (int i = 0; i < 4; ++i) qpos[root + 3 + i] = pose.q_W_root[static_cast<std::size_t>(i)];
  for (std::size_t j = 1; j < joint_qpos_address_.size(); ++j) {
    const int address = joint_qpos_address_[j];
    if (address < 0) continue;
    for (int i = 0; i < 4; ++i) qpos[address + i] = pose.q_joint[j][static_cast<std::size_t>(i)];
  }
  mj_kinematics(model_, data_);
}

void World::GroundTheWalk() {
  // Over one cycle, the lowest point of the soles (foot and toe capsules) must touch z = 0.
  std::vector<int> geoms;
  for (const std::string& name : mannequin_->foot_geom_names()) {
    const int id = mj_name2id(model_, mjOBJ_GEOM, name.c_str());
    if (id >= 0 && model_->geom_type[id] == mjGEOM_CAPSULE) geoms.push_back(id);
  }
  if (geoms.empty()) throw std::runtime_error("mannequin has no foot geoms");
  walk_->set_ground_offset_m(0.0);
  const int frames = walk_->cycle().frame_count;
  const double frame_time_s = walk_->cycle().duration_s / frames;
  double lowest_m = std::numeric_limits<double>::infinity();
  for (int k = 0; k < frames; ++k) {
    ApplyPose(walk_->PoseAt(core::SecondsToNs(k * frame_time_s - config_.walk.start_offset_s)));
    for (int id : geoms) {
      // Capsule: centre +/- half-length along its local z, minus the radius.
      const double centre_z = data_->geom_xpos[3 * id + 2];
      const double axis_z = data_->geom_xmat[9 * id + 8];
      const double half_length = model_->geom_size[3 * id + 1];
      const double radius = model_->geom_size[3 * id + 0];
      lowest_m = std::min(lowest_m, centre_z - std::abs(axis_z) * half_length - radius);
    }
  }
  walk_->set_ground_offset_m(-lowest_m);
  posed_ = false;
  SetTime(0);
}

void World::SetTime(core::TimeNs true_time_ns) {
  if (posed_ && true_time_ns == time_ns_) return;
  time_ns_ = true_time_ns;
  posed_ = true;
  if (walk_ == nullptr) return;  // the board never moves
  ApplyPose(walk_->PoseAt(true_time_ns));
}

core::Vec3 World::TruePoint(core::JointId joint) const {
  if (std::find(tracked_points_.begin(), tracked_points_.end(), joint) == tracked_points_.end()) {
    throw std::invalid_argument("this scene does not track " + std::string(core::JointName(joint)));
  }
  if (joint == core::JointId::kTarget) return target_m_;
  const int body = point_body_[static_cast<int>(joint)];
  return {data_->xpos[3 * body], data_->xpos[3 * body + 1], data_->xpos[3 * body + 2]};
}

const core::Vec3* World::PoseChains(core::TimeNs true_time_ns) {
  // The time's slot: a multiplicative hash (Knuth's 2^64 / golden ratio) of the time, whose
  // top bits spread times that differ in any bits over the slots.
  constexpr int kSlotBits = std::countr_zero(kChainCacheSize);
  const std::size_t slot = static_cast<std::size_t>(
      (static_cast<std::uint64_t>(true_time_ns) * 0x9E3779B97F4A7C15ULL) >> (64 - kSlotBits));
  ChainPose& entry = chain_cache_[slot];
  if (entry.filled && entry.time_ns == true_time_ns) return entry.points;
  const MannequinPose pose = walk_->PoseAt(true_time_ns, &chain_joints_);
  // Each chain body's position and orientation in W, as mj_kinematics composes them: the free
  // root from its pose; a child at its parent's position plus its offset turned by the
  // parent's orientation, turned by its fixed frame, then by its ball joint (normalized).
  std::vector<mjtNum>& xpos = chain_xpos_;
  std::vector<mjtNum>& xquat = chain_xquat_;
  xpos.assign(3 * static_cast<std::size_t>(model_->nbody), 0.0);
  xquat.assign(4 * static_cast<std::size_t>(model_->nbody), 0.0);
  for (std::size_t i = 0; i < chain_bodies_.size(); ++i) {
    const int b = chain_bodies_[i];
    mjtNum* p = xpos.data() + 3 * b;
    mjtNum* q = xquat.data() + 4 * b;
    const int bvh_joint = chain_bvh_joint_[i];
    if (bvh_joint == 0) {
      p[0] = pose.p_W_root_m.x;
      p[1] = pose.p_W_root_m.y;
      p[2] = pose.p_W_root_m.z;
      for (int k = 0; k < 4; ++k) q[k] = pose.q_W_root[static_cast<std::size_t>(k)];
      mju_normalize4(q);
      continue;
    }
    const int parent = model_->body_parentid[b];
    mju_rotVecQuat(p, model_->body_pos + 3 * b, xquat.data() + 4 * parent);
    mju_addTo3(p, xpos.data() + 3 * parent);
    mju_mulQuat(q, xquat.data() + 4 * parent, model_->body_quat + 4 * b);
    mjtNum local[4];
    for (int k = 0; k < 4; ++k) {
      local[k] = pose.q_joint[static_cast<std::size_t>(bvh_joint)][static_cast<std::size_t>(k)];
    }
    mju_normalize4(local);
    mju_mulQuat(q, q, local);
    mju_normalize4(q);
  }
  entry.filled = true;
  entry.time_ns = true_time_ns;
  for (const core::JointId joint : tracked_points_) {
    const int body = point_body_[static_cast<int>(joint)];
    entry.points[static_cast<int>(joint)] = {xpos[3 * static_cast<std::size_t>(body)],
                                             xpos[3 * static_cast<std::size_t>(body) + 1],
                                             xpos[3 * static_cast<std::size_t>(body) + 2]};
  }
  return entry.points;
}

core::Vec3 World::TruePointAt(core::JointId joint, core::TimeNs true_time_ns) {
  if (walk_ == nullptr || joint == core::JointId::kTarget) return TruePoint(joint);  // checks it
  if (std::find(tracked_points_.begin(), tracked_points_.end(), joint) == tracked_points_.end()) {
    return TruePoint(joint);  // throws
  }
  return PoseChains(true_time_ns)[static_cast<int>(joint)];
}

}  // namespace trigait::sim
