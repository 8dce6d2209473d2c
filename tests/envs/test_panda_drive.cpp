// The drive system G: holding, limits, the gain trade-off, tracking, reach of the Panda box, determinism.
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <cstring>

#include <gtest/gtest.h>

#include "core/config.hpp"
#include "core/error.hpp"
#include "core/rng.hpp"
#include "core/robot/robot_model.hpp"
#include "envs/panda_drive.hpp"

namespace isc3 {
namespace {

const RobotModel& panda() {
  static const RobotModel model = RobotModel::load_urdf(std::string(ISC3_SOURCE_DIR) + "/assets/panda/panda.urdf");
  return model;
}

// The P law of docs/spec.md §3.3 step 7, once per slot: v = K (target - hand), in m/s from mm.
Eigen::Vector3d p_law(double gain_s, const Eigen::Vector3d& target_mm, const PandaDrive& drive) {
  return gain_s * (target_mm - drive.hand_position_mm()) * 1e-3;
}

struct StepResponse {
  double overshoot_mm = 0;  // furthest past the target along the step
  double rise_s = 0;        // 10 % -> 90 % of the step
  double settle_s = 0;      // last time the error left the +-1 mm band
  int crossings = 0;        // times the error changed sign by more than 0.1 mm (ringing)
  double error_at_250ms_mm = 0;
};

StepResponse step_response(double gain_s, const Eigen::Vector3d& step_mm, double duration_s = 2.0,
                           const DriveParams* params = nullptr) {
  Config cfg;
  PandaDrive drive = params ? PandaDrive(cfg, panda(), *params) : PandaDrive(cfg, panda());
  const Eigen::Vector3d start = drive.hand_position_mm();
  const Eigen::Vector3d target = start + step_mm;
  const Eigen::Vector3d dir = step_mm.normalized();
  const double size = step_mm.norm();
  StepResponse r;
  double t10 = -1, t90 = -1;
  int last_sign = 0;
  const int slots = static_cast<int>(duration_s * cfg.time.slot_hz);
  for (int s = 1; s <= slots; ++s) {
    drive.step_slot(p_law(gain_s, target, drive));
    const double t = s * drive.slot_s();
    const double progress = (drive.hand_position_mm() - start).dot(dir);
    if (t10 < 0 && progress >= 0.1 * size) t10 = t;
    if (t90 < 0 && progress >= 0.9 * size) t90 = t;
    r.overshoot_mm = std::max(r.overshoot_mm, progress - size);
    const double err = size - progress;
    if (std::abs(err) > 1.0) r.settle_s = t;
    if (std::abs(err) > 0.1) {
      const int sign = err > 0 ? 1 : -1;
      if (last_sign != 0 && sign != last_sign) ++r.crossings;
      last_sign = sign;
    }
    if (s == static_cast<int>(0.25 * cfg.time.slot_hz)) r.error_at_250ms_mm = err;
  }
  r.rise_s = t90 > 0 && t10 > 0 ? t90 - t10 : duration_s;
  return r;
}

TEST(PandaDrive, GainTradeOffIsReal) {
  std::printf("Step responses, P law v = K (target - hand) once per 120 Hz slot:\n");
  for (double size : {50.0, 10.0}) {
    const Eigen::Vector3d step(size, 0, 0);
    const StepResponse k3 = step_response(3, step), k10 = step_response(10, step), k30 = step_response(30, step);
    for (auto [k, r] : {std::pair{3, k3}, {10, k10}, {30, k30}})
      std::printf("  %2.0f mm step, K = %2d 1/s: overshoot %6.2f mm, rise 10-90%% %.3f s, settle(1 mm) %.3f s, "
                  "sign changes %2d, error at 250 ms %6.2f mm\n",
                  size, k, r.overshoot_mm, r.rise_s, r.settle_s, r.crossings, r.error_at_250ms_mm);
    // K_max rings measurably more than a middle gain ...
    EXPECT_GT(k30.overshoot_mm, k10.overshoot_mm + 0.05 * size);
    EXPECT_GE(k30.crossings, 2);
    EXPECT_LT(k10.overshoot_mm, 0.02 * size);
    // ... and a low gain lags.
    EXPECT_GT(k3.rise_s, 2.5 * k10.rise_s);
    EXPECT_GT(k3.error_at_250ms_mm, 3 * std::abs(k10.error_at_250ms_mm));
    EXPECT_GT(k3.error_at_250ms_mm, 0.4 * size);
  }
}

TEST(PandaDrive, HoldsItsPoseUnderGravityFor10Seconds) {
  Config cfg;
  PandaDrive drive(cfg, panda());
  for (const Eigen::Vector3d& hand_mm : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(200, -200, 200), Eigen::Vector3d(-200, 200, 0)}) {
    drive.reset_hand_mm(hand_mm);
    const Eigen::Vector3d start = drive.hand_position_mm();
    EXPECT_LT((start - hand_mm).norm(), 1e-2);
    double drift = 0;
    for (int s = 0; s < 1200; ++s) {
      drive.step_slot(Eigen::Vector3d::Zero());
      drift = std::max(drift, (drive.hand_position_mm() - start).norm());
    }
    std::printf("hold at (%4.0f, %4.0f, %3.0f) mm for 10 s: max drift %.4f mm\n", hand_mm.x(), hand_mm.y(), hand_mm.z(), drift);
    EXPECT_LT(drift, 1.0);
    EXPECT_TRUE(drive.healthy());
  }
}

TEST(PandaDrive, JointAndTorqueLimitsHoldOverLongRandomRuns) {
  Config cfg;
  PandaDrive drive(cfg, panda());
  Rng rng = Rng::stream(42, "drive-limits");
  DriveStats worst;
  long slots = 0, contacts = 0, saturations = 0;
  for (int episode = 0; episode < 24; ++episode) {
    drive.reset();
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    double gain = 10;
    for (int s = 0; s < 600; ++s) {
      if (s % 60 == 0) {
        // Targets up to 50 mm beyond the Panda box (its far top corners are at the edge of the arm's
        // reach), gains up to 30, and sometimes raw speed commands at the Cartesian limit: the drive
        // must still keep every joint inside its limits.
        for (int a = 0; a < 2; ++a) target[a] = rng.uniform(-250, 250);
        target.z() = rng.uniform(-50, 450);
        gain = rng.uniform(0, 30);
      }
      Eigen::Vector3d v = p_law(gain, target, drive);
      if (episode % 3 == 2) v = 1.7 * (target - drive.hand_position_mm()).normalized();
      Eigen::Vector3d force(rng.normal(0, 5), rng.normal(0, 5), rng.normal(0, 5));
      drive.step_slot(v, force);
      ASSERT_TRUE(drive.healthy()) << "episode " << episode << " slot " << s << " q " << drive.q().transpose()
                                   << " dq " << drive.dq().transpose() << " hand " << drive.hand_position_mm().transpose();
    }
    const DriveStats& st = drive.stats();
    worst.max_torque_ratio = std::max(worst.max_torque_ratio, st.max_torque_ratio);
    worst.max_velocity_ratio = std::max(worst.max_velocity_ratio, st.max_velocity_ratio);
    worst.min_limit_distance_rad = std::min(worst.min_limit_distance_rad, st.min_limit_distance_rad);
    slots += st.slots, contacts += st.contact_substeps, saturations += st.torque_saturations;
  }
  std::printf("%ld random slots (%ld substeps): max |tau|/tau_max %.3f (%ld saturated joint-substeps), "
              "max |dq|/dq_max %.3f, closest approach to a joint limit %.4f rad, %ld substeps in table contact\n",
              slots, slots * drive.params().substeps, worst.max_torque_ratio, saturations, worst.max_velocity_ratio,
              worst.min_limit_distance_rad, contacts);
  EXPECT_LE(worst.max_torque_ratio, 1.0);
  EXPECT_GT(worst.min_limit_distance_rad, 0.0);
  EXPECT_LT(worst.max_velocity_ratio, 2.0);  // transients (table contacts); the targets stay within 0.95
}

TEST(PandaDrive, TracksA100MmPerSecondCircle) {
  Config cfg;
  PandaDrive drive(cfg, panda());
  const double radius_mm = 50, speed_mm_s = 100, omega = speed_mm_s / radius_mm;
  const Eigen::Vector3d centre(0, 0, 200);
  auto circle = [&](double t) -> Eigen::Vector3d { return centre + radius_mm * Eigen::Vector3d(std::cos(omega * t), std::sin(omega * t), 0); };
  auto circle_velocity = [&](double t) -> Eigen::Vector3d { return speed_mm_s * Eigen::Vector3d(-std::sin(omega * t), std::cos(omega * t), 0); };
  const double period_s = 2 * M_PI / omega;
  std::printf("100 mm/s circle (radius 50 mm), target known exactly, error over the second lap:\n");
  for (bool feedforward : {false, true})
    for (double gain : {10.0, 15.0, 30.0}) {
      drive.reset_hand_mm(circle(0));
      double sum2 = 0, worst = 0;
      int n = 0;
      const int slots = static_cast<int>(2 * period_s * cfg.time.slot_hz);
      for (int s = 0; s < slots; ++s) {
        const double t = s * drive.slot_s();
        // The target of the coming slot end; feedforward adds its velocity (config control.feedforward).
        const Eigen::Vector3d target = circle(t + drive.slot_s());
        Eigen::Vector3d v = p_law(gain, target, drive);
        if (feedforward) v += circle_velocity(t + drive.slot_s()) * 1e-3;
        drive.step_slot(v);
        if (t + drive.slot_s() >= period_s) {
          const double e = (drive.hand_position_mm() - target).norm();
          sum2 += e * e, worst = std::max(worst, e), ++n;
        }
      }
      const double rms = std::sqrt(sum2 / n);
      std::printf("  %s K = %2.0f 1/s: rms %.3f mm, max %.3f mm (P-law lag v/K = %.2f mm)\n",
                  feedforward ? "P + feedforward," : "P only,         ", gain, rms, worst, speed_mm_s / gain);
      if (feedforward) {
        EXPECT_LT(rms, 2.0);
      } else {
        // Steady lag of the discrete P law: v/K, less the one slot of motion the command already covers.
        EXPECT_NEAR(rms, speed_mm_s / gain - speed_mm_s * drive.slot_s(), 0.15 * speed_mm_s / gain);
      }
      EXPECT_TRUE(drive.healthy());
    }
}

// Every point of a 5 x 5 x 5 grid over the Panda box, driven there from home by the P law (not just
// solved): reached within 1 mm, the hand on its held axis (tilted outwards, drive.hand_tilt_length_m)
// within 1 deg, every joint clear of its limits by more than the IK's own margin.
TEST(PandaDrive, ThePandaBoxGridIsReachedPointingDown) {
  Config cfg;
  PandaDrive drive(cfg, panda());
  const auto& lo = cfg.spaces.panda_lo_mm;
  const auto& hi = cfg.spaces.panda_hi_mm;
  const int n = 5;
  double worst_mm = 0, worst_deg = 0, worst_margin = 1e9, max_axis_tilt = 0;
  Eigen::VectorXd joint_margin = Eigen::VectorXd::Constant(7, 1e9);
  Eigen::Vector3d worst_margin_at = Eigen::Vector3d::Zero();
  int points = 0, reached = 0;
  for (int ix = 0; ix < n; ++ix)
    for (int iy = 0; iy < n; ++iy)
      for (int iz = 0; iz < n; ++iz) {
        const Eigen::Vector3d target(lo[0] + ix * (hi[0] - lo[0]) / (n - 1), lo[1] + iy * (hi[1] - lo[1]) / (n - 1),
                                     lo[2] + iz * (hi[2] - lo[2]) / (n - 1));
        drive.reset();
        for (int s = 0; s < 480; ++s) drive.step_slot(p_law(10, target, drive));
        const double tilt = std::acos(std::clamp(drive.hand_pose().linear().col(2).dot(drive.hand_axis_at_mm(target)), -1.0, 1.0)) * 180 / M_PI;
        const double err = (drive.hand_position_mm() - target).norm();
        max_axis_tilt = std::max(max_axis_tilt, std::acos(-drive.hand_axis_at_mm(target).z()) * 180 / M_PI);
        double margin = 1e9;
        for (int j = 0; j < 7; ++j) {
          const JointModel& jm = *drive.kinematics().joints()[j];
          const double m = std::min(drive.q()[j] - jm.lower, jm.upper - drive.q()[j]);
          joint_margin[j] = std::min(joint_margin[j], m);
          margin = std::min(margin, m);
        }
        if (margin < worst_margin) worst_margin = margin, worst_margin_at = target;
        ++points;
        if (err < 1.0 && tilt < 1.0) {
          ++reached;
          worst_mm = std::max(worst_mm, err), worst_deg = std::max(worst_deg, tilt);
        } else {
          std::printf("  not reached: (%4.0f, %4.0f, %3.0f) mm, error %.2f mm, tilt %.2f deg, joint margin %.3f rad\n",
                      target.x(), target.y(), target.z(), err, tilt, margin);
        }
        EXPECT_TRUE(drive.healthy());
      }
  std::printf("Panda box: %d of %d grid points reached from home in 4 s at K = 10 (worst %.3f mm, tilt %.3f deg); "
              "held axis up to %.1f deg from straight down; smallest joint-limit margin %.3f rad at (%.0f, %.0f, %.0f) mm; per joint:",
              reached, points, worst_mm, worst_deg, max_axis_tilt, worst_margin, worst_margin_at.x(), worst_margin_at.y(), worst_margin_at.z());
  for (int j = 0; j < 7; ++j) std::printf(" %.3f", joint_margin[j]);
  std::printf(" rad\n");
  EXPECT_EQ(reached, points);
  EXPECT_GT(worst_margin, 2 * drive.params().limit_margin_rad);
}

TEST(PandaDrive, SameSeedGivesBitIdenticalJointStates) {
  Config cfg;
  auto run = [&](PandaDrive& drive) {
    Rng rng = Rng::stream(7, "drive-determinism");
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    for (int s = 0; s < 10000; ++s) {
      if (s % 120 == 0) target = Eigen::Vector3d(rng.uniform(-200, 200), rng.uniform(-200, 200), rng.uniform(0, 400));
      drive.step_slot(p_law(15, target, drive), Eigen::Vector3d(rng.normal(0, 2), rng.normal(0, 2), rng.normal(0, 2)));
    }
    Eigen::VectorXd state(14);
    state << drive.q(), drive.dq();
    return state;
  };
  PandaDrive a(cfg, panda()), b(cfg, panda());
  const Eigen::VectorXd sa = run(a), sb = run(b);
  a.reset();
  const Eigen::VectorXd sa2 = run(a);
  EXPECT_EQ(std::memcmp(sa.data(), sb.data(), sizeof(double) * 14), 0) << (sa - sb).transpose();
  EXPECT_EQ(std::memcmp(sa.data(), sa2.data(), sizeof(double) * 14), 0) << (sa - sa2).transpose();
  EXPECT_TRUE(a.healthy());
}

// Down towards a target below the table, by the P law (K = 10, 0.2 m/s at first) or at the Cartesian
// speed limit (1.7 m/s): the lowest the TCP gets, where it ends, and the substeps in table contact.
struct Descent {
  double min_z_mm = 1e9, end_z_mm = 0;
  long contacts = 0;
  bool healthy = true;
};
Descent descend(const DriveParams& params, bool full_speed) {
  Config cfg;
  PandaDrive drive(cfg, panda(), params);
  Descent d;
  for (int s = 0; s < 240; ++s) {
    const Eigen::Vector3d target(0, 0, -150);  // 50 mm below the table top (workspace origin z = 100 mm)
    drive.step_slot(full_speed ? Eigen::Vector3d(0, 0, -1.7) : p_law(10, target, drive));
    d.min_z_mm = std::min(d.min_z_mm, drive.hand_position_m().z() * 1e3);
  }
  d.end_z_mm = drive.hand_position_m().z() * 1e3;
  d.contacts = drive.stats().contact_substeps;
  d.healthy = drive.healthy();
  return d;
}

TEST(PandaDrive, TheFloorAndTheWallsStopTheHandBeforeTheTable) {
  Config cfg;
  const DriveParams walls = DriveParams::from_config(cfg);
  DriveParams floor_only = walls;
  floor_only.walls_lo_m.setConstant(-INFINITY);
  floor_only.walls_hi_m.setConstant(INFINITY);
  DriveParams no_floor = floor_only;
  no_floor.min_tcp_height_m = -INFINITY;
  for (bool full_speed : {false, true}) {
    const Descent w = descend(walls, full_speed), f = descend(floor_only, full_speed), t = descend(no_floor, full_speed);
    std::printf("down %s: walls (bottom wall at %.0f mm) min %.2f end %.2f mm, %ld contacts; floor only (%.0f mm) min %.2f "
                "end %.2f mm, %ld contacts; no floor: end %.2f mm, %ld contacts\n",
                full_speed ? "at 1.7 m/s" : "by the P law", walls.walls_lo_m.z() * 1e3, w.min_z_mm, w.end_z_mm, w.contacts,
                floor_only.min_tcp_height_m * 1e3, f.min_z_mm, f.end_z_mm, f.contacts, t.end_z_mm, t.contacts);
    // The bottom wall of the default drive (50 mm below the Panda box) and the software floor stop
    // the hand without touching the table and without overshoot past them.
    EXPECT_NEAR(w.end_z_mm, walls.walls_lo_m.z() * 1e3, 0.5);
    EXPECT_GT(w.min_z_mm, walls.walls_lo_m.z() * 1e3 - 1.0);
    EXPECT_NEAR(f.end_z_mm, 20.0, 0.5);
    EXPECT_GT(f.min_z_mm, 19.0);
    EXPECT_EQ(w.contacts, 0);
    EXPECT_EQ(f.contacts, 0);
    // Without the floor the table itself stops the hand: the finger tips reach 7 mm below the TCP.
    EXPECT_GT(t.contacts, 0);
    EXPECT_GT(t.end_z_mm, -10.0);
    EXPECT_TRUE(w.healthy && f.healthy && t.healthy);
  }
}

TEST(PandaDrive, BadInputGivesClearErrors) {
  Config cfg;
  PandaDrive drive(cfg, panda());
  EXPECT_THROW(drive.step_slot(Eigen::Vector3d(NAN, 0, 0)), Error);
  Eigen::VectorXd q = drive.q_home();
  q[3] = 0.5;  // joint 4 must stay below -0.0698 rad
  EXPECT_THROW(drive.reset(q), Error);
  EXPECT_THROW(drive.reset_hand_mm(Eigen::Vector3d(2000, 0, 0)), Error);
  Config far = cfg;
  far.spaces.workspace_origin_m = {1.5, 0, 0.1};
  EXPECT_THROW(PandaDrive(far, panda()), Error);
}

}  // namespace
}  // namespace isc3
