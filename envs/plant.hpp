#pragma once
// What the teleoperation environment needs of the robot: a hand that follows a velocity command.
// The Panda implementation (envs/panda_plant.cpp) wraps the ODE drive system G of docs/spec.md §3.8.
// Positions are Panda-space mm (relative to the workspace origin, docs/spec.md §2); commands are m/s.
#include <memory>

#include <Eigen/Core>

#include "core/config.hpp"

namespace isc3 {

class Plant {
 public:
  virtual ~Plant() = default;
  // Put the arm at rest with the hand (TCP) at hand_mm (the drive holds its axis, docs/panda.md).
  virtual void reset(const Eigen::Vector3d& hand_mm) = 0;
  virtual Eigen::Vector3d hand_mm() const = 0;
  // One slot (time.substeps physics steps) holding the Cartesian hand velocity command (m/s, base
  // frame) and an external force on the hand (N).
  virtual void step_slot(const Eigen::Vector3d& hand_velocity_m_s, const Eigen::Vector3d& force_n) = 0;
  // False once the state holds NaN/Inf (the env then ends the episode and reports a fault).
  virtual bool healthy() const = 0;
  virtual Eigen::VectorXd joint_positions() const = 0;  // rad, for rendering
};

// The ODE Panda (assets/panda/panda.urdf).
std::unique_ptr<Plant> make_panda_plant(const Config& cfg);

}  // namespace isc3
