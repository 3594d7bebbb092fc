#pragma once
// The simulated world: the walking mannequin (or the paper's static board) in MuJoCo, posed
// kinematically (mj_kinematics, no dynamics) at a given true time. Ground truth of the tracked
// points is read from the posed model: hip/knee/ankle centres are the positions of the bodies
// LeftUpLeg/LeftLeg/LeftFoot (and Right*), i.e. the BVH joint origins.
#include <memory>
#include <string>
#include <vector>

#include "core/config_check.h"
#include "core/joint.h"
#include "core/time.h"
#include "core/vec3.h"
#include "sim/mannequin.h"
#include "sim/walk_motion.h"

// MuJoCo's model and data types, declared as mujoco/mjmodel.h and mjdata.h do, so that users of
// World need no MuJoCo headers.
struct mjModel_;
struct mjData_;
typedef struct mjModel_ mjModel;  // NOLINT(modernize-use-using): must match MuJoCo's typedef
typedef struct mjData_ mjData;    // NOLINT(modernize-use-using)

namespace trigait::sim {

/// The paper's static planar target (Table II): a thin box standing on its edge, its faces
/// normal to the horizontal direction yaw_deg + 90 deg (yaw 0: faces toward -y and +y, i.e.
/// toward k1/k2 and toward k3). Visible from both faces.
struct BoardConfig {
  core::Vec3 p_W_center_m{0.915, 4.055, 0.41};
  double width_m = 0.6;
  double height_m = 0.6;
  double thickness_m = 0.01;
  double yaw_deg = 0.0;

  /// A finite centre within 1000 m, sizes of 1 mm to 20 m, yaw in [-360, 360].
  core::ConfigProblems Problems() const;
};

/// Which scene to build.
struct SceneConfig {
  enum class Kind { kWalk, kStaticBoard } kind = Kind::kWalk;
  WalkConfig walk;
  BoardConfig board;

  /// The Problems() of the scene's kind (fields prefixed "walk." or "board.").
  core::ConfigProblems Problems() const;
};

/// The mannequin (or board) in MuJoCo. Not thread-safe: one owner thread poses and renders.
class World {
 public:
  /// Builds the scene. Throws std::runtime_error naming the problem (missing clip file, bad BVH
  /// line N, MuJoCo load error) or std::invalid_argument (line too short, bad sizes).
  explicit World(const SceneConfig& config);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// The points with ground truth: the six gait joints, or {kTarget} for the board.
  const std::vector<core::JointId>& tracked_points() const { return tracked_points_; }
  /// The points a scene of this config tracks, without building it.
  static std::vector<core::JointId> TrackedPointsOf(const SceneConfig& config);

  /// Poses the model at `true_time_ns` (qpos + mj_kinematics); returns at once if unchanged.
  void SetTime(core::TimeNs true_time_ns);
  /// The time of the current pose.
  core::TimeNs time_ns() const { return time_ns_; }

  /// Ground truth of `joint` at the current time, world W, metres. Throws
  /// std::invalid_argument if the scene does not track `joint`.
  core::Vec3 TruePoint(core::JointId joint) const;
  /// Ground truth of `joint` at `true_time_ns` without posing the whole model: the rotations
  /// of the joints from the root to the tracked bodies alone, composed along those chains with
  /// MuJoCo's quaternion functions as mj_kinematics composes them (equal to SetTime then
  /// TruePoint to 1e-12 m, tested; a sixth of the cost). The points of recent times are kept
  /// (kChainCacheSize of them, by a hash of the time): a cycle asks for a few times over and
  /// over (each sensor's capture time, their mean), and the estimates of a time may come a few
  /// cycles after its frames (a fusion thread: rig/os/fusion_thread.h).
  /// Throws std::invalid_argument if the scene does not track `joint`.
  core::Vec3 TruePointAt(core::JointId joint, core::TimeNs true_time_ns);

  /// The model and its data (for the renderer; geom_xpos/geom_xmat are current after SetTime).
  const mjModel* model() const { return model_; }
  mjData* data() { return data_; }
  const mjData* data() const { return data_; }
  /// The generated MJCF text.
  std::string mjcf() const { return mjcf_; }

  const SceneConfig& config() const { return config_; }
  /// The walk (nullptr for the board scene).
  const WalkMotion* walk() const { return walk_.get(); }
  /// What the conversion of a TRC marker recording found (empty for a BVH clip or the board).
  const MarkerClipReport& marker_report() const { return marker_report_; }
  const Mannequin* mannequin() const { return mannequin_.get(); }

 private:
  void Load(const std::string& xml);
  void ApplyPose(const MannequinPose& pose);
  void GroundTheWalk();
  // The tracked points at `true_time_ns` along their chains (TruePointAt), by JointId: from
  // the cache, or posed into its oldest entry.
  const core::Vec3* PoseChains(core::TimeNs true_time_ns);

  SceneConfig config_;
  std::unique_ptr<Mannequin> mannequin_;
  std::unique_ptr<WalkMotion> walk_;
  MarkerClipReport marker_report_;
  std::string mjcf_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  std::vector<core::JointId> tracked_points_;
  int point_body_[7] = {-1, -1, -1, -1, -1, -1, -1};  // body id per JointId (walk)
  core::Vec3 target_m_;                               // board centre
  std::vector<int> joint_qpos_address_;               // per BVH joint, -1 if none
  core::TimeNs time_ns_ = 0;
  bool posed_ = false;
  // The chains to the tracked bodies: their bodies, parents first, each with its BVH joint;
  // a flag per BVH joint on a chain; the bodies' positions and orientations (scratch); the
  // last chain poses' times and points (by JointId), a ring.
  std::vector<int> chain_bodies_;
  std::vector<int> chain_bvh_joint_;
  std::vector<bool> chain_joints_;
  std::vector<double> chain_xpos_;  // mjtNum is double
  std::vector<double> chain_xquat_;
  struct ChainPose {
    bool filled = false;
    core::TimeNs time_ns = 0;
    core::Vec3 points[7];
  };
  static constexpr std::size_t kChainCacheSize = 256;  // a power of 2
  // By a hash of the time (PoseChains).
  std::vector<ChainPose> chain_cache_ = std::vector<ChainPose>(kChainCacheSize);
};

}  // namespace trigait::sim
