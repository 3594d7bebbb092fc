#include "sim/world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "clip_text.h"
#include "sim/data_paths.h"

namespace trigait::sim {
namespace {

using core::JointId;
using core::kNsPerMs;
using core::TimeNs;

double Distance(const core::Vec3& a, const core::Vec3& b) { return (a - b).Norm(); }

class WalkWorldTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { world_ = new World(SceneConfig{}); }
  static void TearDownTestSuite() {
    delete world_;
    world_ = nullptr;
  }
  static World* world_;
};
World* WalkWorldTest::world_ = nullptr;

TEST_F(WalkWorldTest, LoadsInMujocoWithTheTrackedJoints) {
  ASSERT_NE(world_->model(), nullptr);
  EXPECT_EQ(world_->tracked_points().size(), 6u);
  EXPECT_NE(world_->mjcf().find("type=\"ball\""), std::string::npos);
  EXPECT_NE(world_->mjcf().find("type=\"free\""), std::string::npos);
  EXPECT_THROW(world_->TruePoint(JointId::kTarget), std::invalid_argument);
}

// The truth along the chains (TruePointAt) is the posed model's (SetTime, TruePoint) to 1e-12 m
// at any time, whichever was asked before; the board's target and unknown points as TruePoint.
TEST_F(WalkWorldTest, TheChainsTruthIsThePosedModels) {
  double worst_m = 0.0;
  for (TimeNs t = 0; t < 30'000 * kNsPerMs; t += 7'919'777) {  // odd steps: turns, both ways
    for (const JointId joint : world_->tracked_points()) {
      const core::Vec3 chain = world_->TruePointAt(joint, t);
      world_->SetTime(t);
      worst_m = std::max(worst_m, Distance(chain, world_->TruePoint(joint)));
      world_->SetTime(t + 1'000'000);  // the model elsewhere: the chain's points stay
      EXPECT_EQ(world_->TruePointAt(joint, t).x, chain.x);
    }
  }
  EXPECT_LT(worst_m, 1e-12);
  EXPECT_THROW(world_->TruePointAt(JointId::kTarget, 0), std::invalid_argument);
  SceneConfig board;
  board.kind = SceneConfig::Kind::kStaticBoard;
  World board_world(board);
  EXPECT_EQ(board_world.TruePointAt(JointId::kTarget, 5).x, board.board.p_W_center_m.x);
  EXPECT_THROW(board_world.TruePointAt(JointId::kHipLeft, 5), std::invalid_argument);
}

// The chains' cache of recent times: asking for more times than it keeps, in turns and back
// again, gives the posed model's points every time (an entry is never served for another time).
TEST_F(WalkWorldTest, TheChainsTruthIsTheSameAfterTheCacheCycles) {
  std::vector<TimeNs> times;
  for (int i = 0; i < 11; ++i) times.push_back(1'000'000'000 + i * 3'333'333);
  for (int round = 0; round < 3; ++round) {
    for (const TimeNs t : times) {
      const core::Vec3 chain = world_->TruePointAt(JointId::kAnkleRight, t);
      world_->SetTime(t);
      EXPECT_LT(Distance(chain, world_->TruePoint(JointId::kAnkleRight)), 1e-12) << t;
    }
    std::reverse(times.begin(), times.end());
  }
}

// Joint centres stay physically plausible over 20 s of the script (turns included):
// hip height 0.85-1.0 m for H = 1.76 m (Winter: 0.530 H = 0.93 m standing), knee-ankle distance
// equal to the shank 0.246 H and hip-knee to the thigh 0.245 H (rigid bones), one foot always
// near the floor (stance), no joint below the floor.
TEST_F(WalkWorldTest, JointCentresArePlausible) {
  const double H = 1.76;
  double min_hip = 1e9, max_hip = -1e9;
  for (TimeNs t = 0; t < 20'000 * kNsPerMs; t += 20 * kNsPerMs) {
    world_->SetTime(t);
    for (JointId hip : {JointId::kHipLeft, JointId::kHipRight}) {
      min_hip = std::min(min_hip, world_->TruePoint(hip).z);
      max_hip = std::max(max_hip, world_->TruePoint(hip).z);
    }
    EXPECT_NEAR(
        Distance(world_->TruePoint(JointId::kKneeLeft), world_->TruePoint(JointId::kAnkleLeft)),
        0.246 * H, 1e-9);
    EXPECT_NEAR(
        Distance(world_->TruePoint(JointId::kKneeRight), world_->TruePoint(JointId::kAnkleRight)),
        0.246 * H, 1e-9);
    EXPECT_NEAR(
        Distance(world_->TruePoint(JointId::kHipLeft), world_->TruePoint(JointId::kKneeLeft)),
        0.245 * H, 1e-9);
    const double left_ankle = world_->TruePoint(JointId::kAnkleLeft).z;
    const double right_ankle = world_->TruePoint(JointId::kAnkleRight).z;
    // Stance: the lower ankle is within a few cm of its standing height 0.039 H = 0.069 m.
    EXPECT_LT(std::min(left_ankle, right_ankle), 0.16) << "t = " << t;
    EXPECT_GT(std::min(left_ankle, right_ankle), 0.03) << "t = " << t;
    // Hip width: the hips stay 0.1-0.3 m apart.
    const double hip_width =
        Distance(world_->TruePoint(JointId::kHipLeft), world_->TruePoint(JointId::kHipRight));
    EXPECT_GT(hip_width, 0.1);
    EXPECT_LT(hip_width, 0.3);
  }
  EXPECT_GT(min_hip, 0.85);
  EXPECT_LT(max_hip, 1.0);
}

// The left hip is on the subject's left: (up x forward) points left.
TEST_F(WalkWorldTest, LeftIsLeft) {
  const WalkMotion& walk = *world_->walk();
  const WalkSegment& first = walk.segments().front();
  ASSERT_FALSE(first.turning);
  const TimeNs t = core::SecondsToNs(0.5 * (first.start_s + first.end_s));
  world_->SetTime(t);
  const core::Vec3 d = walk.line_direction();  // walking forward along the line
  const core::Vec3 left{-d.y, d.x, 0.0};       // z x d
  const core::Vec3 lr =
      world_->TruePoint(JointId::kHipLeft) - world_->TruePoint(JointId::kHipRight);
  EXPECT_GT(lr.x * left.x + lr.y * left.y, 0.1);
}

// The pelvis follows the script: 3 forward, 4 back, 4 forward, 5 back, 3 forward, mirrored on
// the second pass; its turning points are the script's cumulative step counts, step apart.
TEST_F(WalkWorldTest, PathFollowsTheScript) {
  const WalkMotion& walk = *world_->walk();
  const double step = walk.cycle().step_length_m;
  EXPECT_GT(step, 0.4);
  EXPECT_LT(step, 0.8);
  const std::vector<int> expected_steps = {3, -4, 4, -5, 3, -3, 4, -4, 5, -3};
  std::vector<const WalkSegment*> walks;
  for (const WalkSegment& segment : walk.segments()) {
    if (!segment.turning) walks.push_back(&segment);
  }
  ASSERT_EQ(walks.size(), expected_steps.size());
  const core::Vec3 start = world_->config().walk.line_start_m;
  const core::Vec3 d = walk.line_direction();
  auto along = [&](TimeNs t) {
    world_->SetTime(t);
    const core::Vec3 p =
        0.5 * (world_->TruePoint(JointId::kHipLeft) + world_->TruePoint(JointId::kHipRight)) -
        start;
    return p.x * d.x + p.y * d.y;
  };
  for (std::size_t i = 0; i < walks.size(); ++i) {
    const WalkSegment& s = *walks[i];
    EXPECT_NEAR(s.end_s - s.start_s, std::abs(expected_steps[i]) * 0.5 * walk.cycle().duration_s,
                1e-9);
    // The mid-hip travels the step count (up to the pelvis sway, a few cm).
    const double travelled =
        along(core::SecondsToNs(s.end_s) - 1) - along(core::SecondsToNs(s.start_s) + 1);
    EXPECT_NEAR(travelled, expected_steps[i] * step, 0.08) << "segment " << i;
  }
  // Everything within the 4 m line (the pelvis path, plus sway), and the range centred on it.
  double lowest = 1e9, highest = -1e9;
  for (TimeNs t = 0; t < core::SecondsToNs(walk.period_s()); t += 50 * kNsPerMs) {
    const double s = along(t);
    lowest = std::min(lowest, s);
    highest = std::max(highest, s);
  }
  EXPECT_NEAR(highest - lowest, 5 * step, 0.1);
  EXPECT_NEAR(0.5 * (highest + lowest), 2.0, 0.1);
  // The loop closes: the path repeats after one period (the legs' phase need not).
  for (double t_s : {0.3, 2.9, 7.7}) {
    const auto a = walk.PathAt(t_s);
    const auto b = walk.PathAt(t_s + walk.period_s());
    EXPECT_NEAR(a.s_m, b.s_m, 1e-9);
    EXPECT_NEAR(std::remainder(a.heading_rad - b.heading_rad, 2 * 3.141592653589793), 0.0, 1e-9);
  }
}

// Between frames at 30 Hz no joint jumps more than an ankle in swing can move (~5 m/s).
TEST_F(WalkWorldTest, MotionIsContinuous) {
  const WalkMotion& walk = *world_->walk();
  core::Vec3 previous[6];
  for (TimeNs t = 0; t < core::SecondsToNs(walk.period_s()) + kNsPerMs * 500; t += 33 * kNsPerMs) {
    world_->SetTime(t);
    for (int j = 0; j < 6; ++j) {
      const core::Vec3 p = world_->TruePoint(core::kGaitJoints[static_cast<std::size_t>(j)]);
      if (t > 0) {
        EXPECT_LT(Distance(p, previous[j]), 0.033 * 5.0) << "t = " << t << " joint " << j;
      }
      previous[j] = p;
    }
  }
}

TEST(WorldTest, TooShortLineSaysSo) {
  SceneConfig config;
  config.walk.line_end_m = {0.915, 3.555, 0.0};  // 1 m
  config.walk.fit_script_to_line = false;
  try {
    World world(config);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("too short for the script"), std::string::npos)
        << e.what();
  }
}

TEST(WorldTest, ScriptIsFittedToAShortLine) {
  // The paper's 3 m line: the clip's 0.72 m steps are shortened so the 5-step range fits.
  SceneConfig config;
  config.walk.line_start_m = {0.8, 2.2, 0.0};
  config.walk.line_end_m = {3.8, 2.2, 0.0};
  World world(config);
  const WalkMotion& walk = *world.walk();
  EXPECT_NEAR(walk.path_step_length_m(), 3.0 / 5.0, 1e-9);
  EXPECT_GT(walk.cycle().step_length_m, walk.path_step_length_m());
  // The pelvis never leaves the line's extent (plus the clip's lateral sway).
  for (double t_s = 0.0; t_s < walk.period_s(); t_s += 0.05) {
    world.SetTime(core::SecondsToNs(t_s));
    const core::Vec3 hip = world.TruePoint(core::JointId::kHipLeft);
    EXPECT_GT(hip.x, 0.8 - 0.3) << t_s;
    EXPECT_LT(hip.x, 3.8 + 0.3) << t_s;
    EXPECT_NEAR(hip.y, 2.2, 0.3) << t_s;
  }
}

TEST(WorldTest, MissingClipNamesThePath) {
  SceneConfig config;
  config.walk.clip_path = "motion/cmu/does_not_exist.bvh";
  try {
    World world(config);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("does_not_exist.bvh"), std::string::npos) << e.what();
  }
}

TEST(WorldTest, BadScriptIsRejected) {
  SceneConfig config;
  config.walk.script_steps = {3, 0};
  EXPECT_THROW(World{config}, std::invalid_argument);
  config.walk.script_steps = {};
  EXPECT_THROW(World{config}, std::invalid_argument);
}

TEST(WorldTest, OtherClipAndHeightWork) {
  SceneConfig config;
  config.walk.clip_path = "motion/cmu/07_06.bvh";
  config.walk.subject_height_m = 1.60;
  config.walk.line_start_m = {0, 0, 0};
  config.walk.line_end_m = {5, 0, 0};
  World world(config);
  world.SetTime(2 * core::kNsPerS);
  EXPECT_NEAR(Distance(world.TruePoint(JointId::kKneeLeft), world.TruePoint(JointId::kAnkleLeft)),
              0.246 * 1.60, 1e-9);
  // Walking along +x near y = 0.
  EXPECT_LT(std::abs(world.TruePoint(JointId::kHipLeft).y), 0.3);
}

TEST(WorldTest, BoardScene) {
  SceneConfig config;
  config.kind = SceneConfig::Kind::kStaticBoard;
  World world(config);
  ASSERT_EQ(world.tracked_points().size(), 1u);
  EXPECT_EQ(world.tracked_points()[0], JointId::kTarget);
  const core::Vec3 p = world.TruePointAt(JointId::kTarget, 5 * core::kNsPerS);
  EXPECT_DOUBLE_EQ(p.x, 0.915);
  EXPECT_DOUBLE_EQ(p.y, 4.055);
  EXPECT_DOUBLE_EQ(p.z, 0.41);
  EXPECT_THROW(world.TruePoint(JointId::kHipLeft), std::invalid_argument);
  config.board.width_m = 0.0;
  EXPECT_THROW(World{config}, std::invalid_argument);
}

// The scene's configuration problems: only those of its kind (a walk ignores the board), each
// field prefixed with its kind, and the World refuses them by name.
TEST(WorldTest, SceneProblemsAreThoseOfItsKind) {
  SceneConfig scene;
  scene.board.width_m = 0.0;  // the walk does not use the board
  EXPECT_TRUE(scene.Problems().empty());
  scene.kind = SceneConfig::Kind::kStaticBoard;
  ASSERT_EQ(scene.Problems().size(), 1u);
  EXPECT_EQ(scene.Problems()[0].field, "board.width_m");
  try {
    World world(scene);
    ADD_FAILURE() << "a board 0 m wide was built";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "scene: 'board.width_m' must be between 0.001 and 20, got 0");
  }
  scene.board.width_m = 0.6;
  scene.board.yaw_deg = 400.0;
  ASSERT_EQ(scene.Problems().size(), 1u);
  EXPECT_EQ(scene.Problems()[0].field, "board.yaw_deg");
}

// A clip in the ASF naming (sim/bvh.h: NormalizeJointNames) walks the same mannequin the same way.
TEST_F(WalkWorldTest, AClipInAnotherNamingWalksTheSame) {
  const std::string text = ClipRenamed({{"Hips", "root"},
                                        {"LeftUpLeg", "lfemur"},
                                        {"LeftLeg", "ltibia"},
                                        {"LeftFoot", "lfoot"},
                                        {"RightUpLeg", "rfemur"},
                                        {"RightLeg", "rtibia"},
                                        {"RightFoot", "rfoot"}});
  ASSERT_EQ(text.find("JOINT LeftUpLeg"), std::string::npos);
  const auto path = std::filesystem::temp_directory_path() / "trigait_world_test_asf.bvh";
  std::ofstream(path) << text;
  SceneConfig config;
  config.walk.clip_path = path.string();
  World renamed(config);
  for (const double t_s : {0.5, 7.3, 21.0}) {
    for (const core::JointId joint : {core::JointId::kHipLeft, core::JointId::kAnkleRight}) {
      const core::Vec3 a = world_->TruePointAt(joint, core::SecondsToNs(t_s));
      const core::Vec3 b = renamed.TruePointAt(joint, core::SecondsToNs(t_s));
      EXPECT_NEAR((a - b).Norm(), 0.0, 1e-9) << t_s;
    }
  }
}

}  // namespace
}  // namespace trigait::sim
