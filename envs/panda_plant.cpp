// The Plant of the teleoperation environment: the ODE Panda through its drive system.
#include <mutex>

#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/robot/robot_model.hpp"
#include "envs/panda_drive.hpp"
#include "envs/plant.hpp"

namespace isc3 {
namespace {

// The model is parsed once per process and shared (read-only) by every plant.
std::shared_ptr<const RobotModel> panda_model() {
  static std::mutex mu;
  static std::shared_ptr<const RobotModel> model;
  std::lock_guard<std::mutex> lk(mu);
  if (!model) model = std::make_shared<RobotModel>(RobotModel::load_urdf(assets_dir() + "/panda/panda.urdf"));
  return model;
}

class PandaPlant final : public Plant {
 public:
  explicit PandaPlant(const Config& cfg) : model_(panda_model()), drive_(cfg, *model_) {
    home_pose_ = [&] {
      drive_.reset();
      return drive_.hand_pose();
    }();
  }

  void reset(const Eigen::Vector3d& hand_mm) override {
    Eigen::Isometry3d target = home_pose_;
    target.translation() = drive_.workspace_origin_m() + hand_mm / 1000.0;
    const auto& kin = drive_.kinematics();
    const auto ik = kin.solve_pose(target, drive_.q_home(), drive_.q_home());
    if (!ik.converged || ik.position_error_m > 1e-4)
      throw Error("Panda reset: the hand position (" + std::to_string(hand_mm.x()) + ", " + std::to_string(hand_mm.y()) +
                  ", " + std::to_string(hand_mm.z()) + ") mm is not reachable pointing down (IK error " +
                  std::to_string(ik.position_error_m * 1000) + " mm)");
    drive_.reset(ik.q);
  }
  Eigen::Vector3d hand_mm() const override { return drive_.hand_position_mm(); }
  void step_slot(const Eigen::Vector3d& v, const Eigen::Vector3d& f) override { drive_.step_slot(v, f); }
  bool healthy() const override { return drive_.healthy(); }
  Eigen::VectorXd joint_positions() const override { return drive_.q(); }
  const PandaDrive& drive() const { return drive_; }

 private:
  std::shared_ptr<const RobotModel> model_;
  PandaDrive drive_;
  Eigen::Isometry3d home_pose_;
};

}  // namespace

std::unique_ptr<Plant> make_panda_plant(const Config& cfg) { return std::make_unique<PandaPlant>(cfg); }

}  // namespace isc3
