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
  explicit PandaPlant(const Config& cfg) : model_(panda_model()), drive_(cfg, *model_) {}

  // At rest with the hand on hand_mm; where that is out of reach (outside the Panda
  // box, docs/panda.md), at the nearest reachable point on the way from the workspace origin.
  void reset(const Eigen::Vector3d& hand_mm) override {
    for (int i = 10; i >= 0; --i) {
      try {
        drive_.reset_hand_mm(hand_mm * (i / 10.0));
        return;
      } catch (const Error&) {
        if (i == 0) throw;
      }
    }
  }
  Eigen::Vector3d hand_mm() const override { return drive_.hand_position_mm(); }
  void step_slot(const Eigen::Vector3d& v, const Eigen::Vector3d& f) override { drive_.step_slot(v, f); }
  bool healthy() const override { return drive_.healthy(); }
  Eigen::VectorXd joint_positions() const override { return drive_.q(); }
  const PandaDrive& drive() const { return drive_; }

 private:
  std::shared_ptr<const RobotModel> model_;
  PandaDrive drive_;
};

}  // namespace

std::unique_ptr<Plant> make_panda_plant(const Config& cfg) { return std::make_unique<PandaPlant>(cfg); }

}  // namespace isc3
