#include "envs/panda_reach.hpp"

#include <algorithm>

#include "core/error.hpp"

namespace isc3 {
namespace {

DriveParams reach_drive_params(const Config& config, const ReachParams& p) {
  if (!(p.control_hz > 0) || p.substeps < 1 || p.max_steps < 1)
    throw Error("PandaReach: control_hz must be > 0, substeps >= 1 and max_steps >= 1");
  for (int a = 0; a < 3; ++a)
    if (!(p.goal_lo_m[a] <= p.goal_hi_m[a])) throw Error("PandaReach: goal_lo_m must be <= goal_hi_m on every axis");
  DriveParams d = DriveParams::from_config(config);
  d.slot_hz = p.control_hz;
  d.substeps = p.substeps;
  return d;
}

}  // namespace

PandaReach::PandaReach(const Config& config, const RobotModel& model, const ReachParams& params)
    : params_(params), drive_(config, model, reach_drive_params(config, params)), rng_(Rng::stream(config.seed, "reach")) {}

ReachObservation PandaReach::reset(std::optional<uint64_t> seed) {
  if (seed) rng_ = Rng::stream(*seed, "reach");
  drive_.reset();
  for (int a = 0; a < 3; ++a) goal_[a] = rng_.uniform(params_.goal_lo_m[a], params_.goal_hi_m[a]);
  steps_ = 0;
  return observe();
}

ReachStep PandaReach::step(const Eigen::Vector3d& action) {
  if (!action.allFinite()) throw Error("PandaReach::step: the action is not finite");
  const Eigen::Vector3d a = action.cwiseMax(-1.0).cwiseMin(1.0);
  // panda-gym: target = hand + 0.05 a, with the target kept above the table (here: the box floor).
  const Eigen::Vector3d hand = drive_.hand_position_mm() * 1e-3;
  Eigen::Vector3d target = hand + params_.action_scale_m * a;
  target.z() = std::max(target.z(), 0.0);
  drive_.step_slot((target - hand) / drive_.slot_s());
  ++steps_;
  ReachStep out;
  out.obs = observe();
  const double distance = (out.obs.achieved_goal - goal_).norm();
  out.reward = compute_reward(out.obs.achieved_goal, goal_, params_.dense_reward, params_.distance_threshold_m);
  out.is_success = distance <= params_.distance_threshold_m;
  out.terminated = out.is_success || !drive_.healthy();
  out.truncated = !out.terminated && steps_ >= params_.max_steps;
  return out;
}

double PandaReach::compute_reward(const Eigen::Vector3d& achieved, const Eigen::Vector3d& desired, bool dense,
                                  double threshold_m) {
  const double d = (achieved - desired).norm();
  return dense ? -d : (d > threshold_m ? -1.0 : 0.0);
}

ReachObservation PandaReach::observe() const {
  ReachObservation o;
  o.achieved_goal = drive_.hand_position_mm() * 1e-3;
  o.observation << o.achieved_goal, drive_.hand_velocity_m_s();
  o.desired_goal = goal_;
  return o;
}

}  // namespace isc3
