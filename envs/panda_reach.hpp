#pragma once
// A single-agent Reach task shaped like panda-gym's PandaReach-v3, on the ODE Panda and its drive
// system, so that panda-gym users find a familiar task:
//   action       a in [-1, 1]^3 (clipped): the hand moves to hand + 0.05 m * a (z clipped at the box floor)
//                within one control step; the drive turns that into a velocity command (m/s).
//   observation  hand position (m) and velocity (m/s), 6 values; achieved_goal = hand position;
//                desired_goal = goal. Positions are relative to the workspace origin
//                (spaces.workspace_origin_m, robot base frame), like panda-gym's table-centred frame.
//   goal         uniform in [-0.15, 0.15]^2 x [0, 0.3] m.
//   reward       sparse: -1 if the distance > 0.05 m else 0; dense: -distance (m).
//   episode      terminated on success (distance <= 0.05 m), truncated after 50 steps (panda-gym v3).
// Rates: panda-gym's own, 25 Hz control with 20 physics substeps at 500 Hz (ReachParams); the drive's
// joint controller runs at every substep.
#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "core/config.hpp"
#include "core/rng.hpp"
#include "core/robot/robot_model.hpp"
#include "envs/panda_drive.hpp"

namespace isc3 {

struct ReachParams {
  double control_hz = 25.0;          // panda-gym: 1 / (20 * 0.002 s)
  int substeps = 20;                 // physics steps per control step (500 Hz)
  bool dense_reward = false;         // panda-gym reward_type "sparse" (default) or "dense"
  double distance_threshold_m = 0.05;
  int max_steps = 50;
  double action_scale_m = 0.05;
  Eigen::Vector3d goal_lo_m{-0.15, -0.15, 0.0};
  Eigen::Vector3d goal_hi_m{0.15, 0.15, 0.3};
};

struct ReachObservation {
  Eigen::Matrix<double, 6, 1> observation;  // hand position (m), hand velocity (m/s)
  Eigen::Vector3d achieved_goal;            // hand position (m)
  Eigen::Vector3d desired_goal;             // goal (m)
};

struct ReachStep {
  ReachObservation obs;
  double reward = 0;
  bool terminated = false;  // success
  bool truncated = false;   // step limit
  bool is_success = false;
};

class PandaReach {
 public:
  PandaReach(const Config& config, const RobotModel& model, const ReachParams& params = {});

  // With a seed, the goal stream restarts from it (Gymnasium's reset(seed=...)); without, it continues.
  ReachObservation reset(std::optional<uint64_t> seed = std::nullopt);
  ReachStep step(const Eigen::Vector3d& action);

  static double compute_reward(const Eigen::Vector3d& achieved, const Eigen::Vector3d& desired, bool dense,
                               double threshold_m);
  const PandaDrive& drive() const { return drive_; }
  const ReachParams& params() const { return params_; }
  int elapsed_steps() const { return steps_; }

 private:
  ReachObservation observe() const;

  ReachParams params_;
  PandaDrive drive_;
  Rng rng_;
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  int steps_ = 0;
};

}  // namespace isc3
