// The panda-gym-style Reach task: spaces, rewards, limits, a scripted policy succeeds, seeding.
#include <cmath>
#include <cstdio>
#include <cstring>

#include <gtest/gtest.h>

#include "core/config.hpp"
#include "core/error.hpp"
#include "core/robot/robot_model.hpp"
#include "envs/panda_reach.hpp"

namespace isc3 {
namespace {

const RobotModel& panda() {
  static const RobotModel model = RobotModel::load_urdf(std::string(ISC3_SOURCE_DIR) + "/assets/panda/panda.urdf");
  return model;
}

TEST(PandaReach, RewardsMatchPandaGym) {
  const Eigen::Vector3d a(0, 0, 0), near(0.03, 0, 0), far(0.1, 0, 0);
  EXPECT_EQ(PandaReach::compute_reward(a, near, false, 0.05), 0.0);
  EXPECT_EQ(PandaReach::compute_reward(a, far, false, 0.05), -1.0);
  EXPECT_DOUBLE_EQ(PandaReach::compute_reward(a, far, true, 0.05), -0.1);
  EXPECT_DOUBLE_EQ(PandaReach::compute_reward(a, near, true, 0.05), -0.03);
}

TEST(PandaReach, GoalsStayInTheBoxAndSeedsRepeat) {
  Config cfg;
  PandaReach env(cfg, panda());
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (int e = 0; e < 200; ++e) {
    const ReachObservation o = env.reset();
    lo = lo.cwiseMin(o.desired_goal), hi = hi.cwiseMax(o.desired_goal);
    EXPECT_LT(o.achieved_goal.norm(), 1e-5);  // home: the hand on the workspace origin, at rest
    EXPECT_LT(o.observation.tail<3>().norm(), 1e-9);
  }
  EXPECT_GE(lo.minCoeff(), -0.15);
  EXPECT_LE(hi.head<2>().maxCoeff(), 0.15);
  EXPECT_GE(lo.z(), 0.0);
  EXPECT_LE(hi.z(), 0.3);
  EXPECT_GT(hi.z() - lo.z(), 0.25);  // the whole range is used
  const Eigen::Vector3d g1 = env.reset(123).desired_goal, g2 = env.reset(123).desired_goal;
  EXPECT_EQ(std::memcmp(g1.data(), g2.data(), sizeof(double) * 3), 0);
}

TEST(PandaReach, ActionMovesTheHandByAtMostFiveCentimetres) {
  Config cfg;
  PandaReach env(cfg, panda());
  env.reset(1);
  Eigen::Vector3d before = env.reset(1).achieved_goal;
  double max_move = 0;
  for (int s = 0; s < 20; ++s) {
    const ReachStep st = env.step(Eigen::Vector3d(5.0, 0.0, 1.0));  // clipped to (1, 0, 1)
    max_move = std::max(max_move, (st.obs.achieved_goal - before).norm());
    before = st.obs.achieved_goal;
  }
  std::printf("largest hand move per step with |a| = sqrt(2): %.4f m (panda-gym: at most 0.05 * sqrt(2))\n", max_move);
  EXPECT_LE(max_move, 0.05 * std::sqrt(2.0) * 1.05);
  EXPECT_GT(max_move, 0.03);
  EXPECT_THROW(env.step(Eigen::Vector3d(NAN, 0, 0)), Error);
}

TEST(PandaReach, AScriptedPolicySucceedsAndEpisodesEnd) {
  Config cfg;
  for (bool dense : {false, true}) {
    ReachParams p;
    p.dense_reward = dense;
    PandaReach env(cfg, panda(), p);
    int successes = 0, episodes = 50;
    double steps_total = 0;
    for (int e = 0; e < episodes; ++e) {
      ReachObservation o = env.reset(e);
      for (int s = 0; s < 60; ++s) {
        // The classic scripted Reach policy: a = (goal - hand) / 0.05, clipped.
        const ReachStep st = env.step((o.desired_goal - o.achieved_goal) / 0.05);
        o = st.obs;
        if (dense) {
          EXPECT_LE(st.reward, 0.0);
        }
        if (st.terminated || st.truncated) {
          successes += st.is_success;
          steps_total += env.elapsed_steps();
          EXPECT_LE(env.elapsed_steps(), 50);
          if (st.truncated) {
            EXPECT_EQ(env.elapsed_steps(), 50);
          }
          if (!dense) {
            EXPECT_EQ(st.reward, st.is_success ? 0.0 : -1.0);
          }
          break;
        }
      }
    }
    std::printf("scripted policy, %s reward: %d / %d successes, %.1f steps per episode\n", dense ? "dense" : "sparse",
                successes, episodes, steps_total / episodes);
    EXPECT_EQ(successes, episodes);
  }
  // A policy that does nothing is truncated at 50 steps (unless the goal is within 5 cm of home).
  PandaReach env(cfg, panda());
  int truncated = 0;
  for (int e = 0; e < 5; ++e) {
    const ReachObservation o = env.reset(100 + e);
    const bool near_home = o.desired_goal.norm() <= 0.05;
    for (int s = 0; s < 50; ++s) {
      const ReachStep st = env.step(Eigen::Vector3d::Zero());
      if (st.terminated || st.truncated) {
        truncated += st.truncated;
        EXPECT_EQ(st.truncated, !near_home);
        break;
      }
    }
  }
  EXPECT_GE(truncated, 4);
}

}  // namespace
}  // namespace isc3
