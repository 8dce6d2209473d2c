// The Panda model: URDF facts, kinematics against the DH table, Jacobian and gravity against finite
// differences, ODE against FK.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/robot/robot_model.hpp"
#include "envs/kinematics.hpp"
#include "envs/ode_arm.hpp"
#include "envs/panda_drive.hpp"
#include "tests/support/franka_meshes.hpp"

namespace isc3 {
namespace {

const std::string kUrdf = std::string(ISC3_SOURCE_DIR) + "/assets/panda/panda.urdf";
const std::string kOfficialMeshes = isc3::test_support::franka_meshes_dir(ISC3_SOURCE_DIR);

const RobotModel& panda() {
  static const RobotModel model = RobotModel::load_urdf(kUrdf);
  return model;
}

// Franka's modified DH table, written out independently of the URDF.
Eigen::Matrix4d dh_product(const Eigen::VectorXd& q) {
  const double a[8] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088, 0};
  const double d[8] = {0.333, 0, 0.316, 0, 0.384, 0, 0, 0.107};
  const double alpha[8] = {0, -M_PI / 2, M_PI / 2, M_PI / 2, -M_PI / 2, M_PI / 2, M_PI / 2, 0};
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 8; ++i) {
    const double th = i < 7 ? q[i] : 0.0;
    const double ca = std::cos(alpha[i]), sa = std::sin(alpha[i]), ct = std::cos(th), st = std::sin(th);
    Eigen::Matrix4d row;  // RotX(alpha) TransX(a) RotZ(theta) TransZ(d), Craig's convention
    row << ct, -st, 0, a[i],
           st * ca, ct * ca, -sa, -d[i] * sa,
           st * sa, ct * sa, ca, d[i] * ca,
           0, 0, 0, 1;
    t = t * row;
  }
  Eigen::Matrix4d hand = Eigen::Matrix4d::Identity();  // -45 degrees about z, TCP 0.1034 m along z
  hand.topLeftCorner<3, 3>() = Eigen::AngleAxisd(-M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Matrix4d tcp = Eigen::Matrix4d::Identity();
  tcp(2, 3) = 0.1034;
  return t * hand * tcp;
}

Eigen::VectorXd random_q(uint64_t& state) {
  const RobotModel& m = panda();
  Eigen::VectorXd q(7);
  for (int i = 0; i < 7; ++i) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const double u = static_cast<double>(state >> 11) / 9007199254740992.0;
    const JointModel& j = m.joints[m.links[m.link_index("panda_link" + std::to_string(i + 1))].parent_joint];
    q[i] = j.lower + u * (j.upper - j.lower);
  }
  return q;
}

TEST(PandaModel, UrdfHasTheFrankaFacts) {
  const RobotModel& m = panda();
  ASSERT_EQ(m.num_q(), 7);
  EXPECT_EQ(m.links[0].name, "panda_link0");
  const double tau_max[7] = {87, 87, 87, 87, 12, 12, 12};
  const double dq_max[7] = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
  const double q_hi[7] = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
  double total_mass = 0;
  for (const auto& l : m.links) total_mass += l.mass;
  for (const JointModel& j : m.joints) {
    if (j.q_index < 0) continue;
    EXPECT_EQ(j.type, JointModel::Type::Revolute);
    EXPECT_DOUBLE_EQ(j.effort, tau_max[j.q_index]) << j.name;
    EXPECT_DOUBLE_EQ(j.velocity, dq_max[j.q_index]) << j.name;
    EXPECT_DOUBLE_EQ(j.upper, q_hi[j.q_index]) << j.name;
  }
  // Gaz et al.: link1 4.970684 kg; links 0-7 + hand + fingers.
  EXPECT_DOUBLE_EQ(m.links[m.link_index("panda_link1")].mass, 4.970684);
  EXPECT_NEAR(total_mass, 0.629769 + 4.970684 + 0.646926 + 3.228604 + 3.587895 + 1.225946 + 1.666555 + 0.735522 +
                              0.73 + 2 * 0.015, 1e-9);
  for (const auto& l : m.links)
    for (const auto& v : l.visuals) {
      ASSERT_EQ(v.type, Geometry::Type::Mesh);
      EXPECT_TRUE(std::filesystem::path(v.mesh_path).is_absolute()) << v.mesh_path;
      EXPECT_TRUE(std::filesystem::exists(v.mesh_path)) << v.mesh_path;
    }
  EXPECT_GE(m.links[m.link_index("panda_link5")].collisions.size(), 2u);
}

TEST(PandaModel, OfficialMeshDirectoryReplacesTheVisuals) {
  if (kOfficialMeshes.empty()) GTEST_SKIP() << "no official meshes (searched " << isc3::test_support::franka_meshes_search_path() << ")";
  const RobotModel m = RobotModel::load_urdf(kUrdf, kOfficialMeshes);
  int dae = 0;
  for (const auto& l : m.links)
    for (const auto& v : l.visuals) {
      EXPECT_TRUE(std::filesystem::exists(v.mesh_path));
      dae += v.mesh_path.size() > 4 && v.mesh_path.substr(v.mesh_path.size() - 4) == ".dae";
    }
  EXPECT_EQ(dae, 11);  // links 0-7, hand, two fingers
}

TEST(PandaModel, BadInputGivesClearErrors) {
  EXPECT_THROW(RobotModel::load_urdf("/nonexistent/panda.urdf"), Error);
  EXPECT_THROW(RobotModel::from_urdf_string("<robot name='x'><link name='a'/>", "/tmp"), Error);
  EXPECT_THROW(RobotModel::load_urdf(kUrdf, "/nonexistent-mesh-dir"), Error);
  try {
    RobotModel::from_urdf_string(
        "<robot name='x'><link name='a'><visual><geometry><mesh filename='missing.obj'/></geometry></visual></link></robot>",
        "/tmp");
    FAIL() << "no error for a missing mesh";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.obj"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ArmKinematics(panda(), "no_such_link"), Error);
}

TEST(PandaModel, AnImpossibleInertiaIsAnErrorNotAnAbort) {
  // A one-joint arm whose link inertia breaks the triangle inequality: ODE would abort in dBodySetMass;
  // the builder must refuse it with an isc3::Error that names the joint.
  const std::string xml =
      "<robot name='bad'><link name='base'/><link name='arm'><inertial><origin xyz='0 0 0'/><mass value='1'/>"
      "<inertia ixx='1' iyy='0.01' izz='0.01' ixy='0' ixz='0' iyz='0'/></inertial></link>"
      "<joint name='j' type='revolute'><parent link='base'/><child link='arm'/><axis xyz='0 0 1'/>"
      "<limit lower='-1' upper='1' velocity='1' effort='1'/></joint></robot>";
  const RobotModel m = RobotModel::from_urdf_string(xml, "/tmp");
  const ArmKinematics kin(m, "arm");
  try {
    OdeArm arm(m, kin);
    FAIL() << "no error for an impossible inertia";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'j'"), std::string::npos) << e.what();
  }
}

TEST(PandaModel, ForwardKinematicsEqualsTheDhProduct) {
  const ArmKinematics kin(panda(), "panda_hand_tcp");
  uint64_t state = 7;
  std::vector<Eigen::VectorXd> qs = {Eigen::VectorXd::Zero(7)};
  Eigen::VectorXd ready(7);
  ready << 0, -M_PI / 4, 0, -3 * M_PI / 4, 0, M_PI / 2, M_PI / 4;
  qs.push_back(ready);
  for (int k = 0; k < 20; ++k) qs.push_back(random_q(state));
  double worst = 0;
  for (const auto& q : qs) {
    const Eigen::Matrix4d expected = dh_product(q);
    const Eigen::Matrix4d fk = kin.forward(q).matrix();
    const Eigen::Matrix4d from_model = panda().link_poses(q)[panda().link_index("panda_hand_tcp")].matrix();
    worst = std::max({worst, (fk - expected).cwiseAbs().maxCoeff(), (from_model - expected).cwiseAbs().maxCoeff()});
  }
  std::printf("FK vs DH product: max |difference| %.3g over %zu poses\n", worst, qs.size());
  EXPECT_LT(worst, 1e-9);
  // The ready pose: TCP pointing down with its x along the base x, at (0.307, 0, 0.487) m.
  const Eigen::Isometry3d t = kin.forward(ready);
  EXPECT_NEAR(t.translation().x(), 0.3069, 1e-3);
  EXPECT_NEAR(t.translation().z(), 0.4867, 1e-3);
  EXPECT_NEAR((t.linear() - Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal())).norm(), 0, 1e-9);
}

TEST(PandaModel, JacobianMatchesFiniteDifferences) {
  const ArmKinematics kin(panda(), "panda_hand_tcp");
  uint64_t state = 11;
  double worst = 0;
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = random_q(state);
    const Matrix6Xd j = kin.jacobian(q);
    const double eps = 1e-6;
    for (int i = 0; i < 7; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += eps;
      qm[i] -= eps;
      const Eigen::Isometry3d tp = kin.forward(qp), tm = kin.forward(qm);
      Vector6d fd;
      fd << (tp.translation() - tm.translation()) / (2 * eps), ArmKinematics::rotation_error(tp.linear(), tm.linear()) / (2 * eps);
      worst = std::max(worst, (fd - j.col(i)).cwiseAbs().maxCoeff());
    }
  }
  std::printf("Jacobian vs central differences: max |difference| %.3g\n", worst);
  EXPECT_LT(worst, 1e-6);
}

TEST(PandaModel, GravityTorqueIsTheGradientOfPotentialEnergy) {
  const ArmKinematics kin(panda(), "panda_hand_tcp");
  const Eigen::Vector3d g(0, 0, -9.81);
  auto potential = [&](const Eigen::VectorXd& q) {
    std::vector<Eigen::Isometry3d> frames;
    kin.forward(q, &frames);
    double v = 0;
    for (int i = 0; i < 7; ++i) v -= kin.segments()[i].mass * g.dot(frames[i] * kin.segments()[i].com);
    return v;
  };
  uint64_t state = 5;
  double worst = 0;
  for (int k = 0; k < 10; ++k) {
    const Eigen::VectorXd q = random_q(state);
    const Eigen::VectorXd tau = kin.gravity_torque(q, g);
    for (int i = 0; i < 7; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += 1e-6;
      qm[i] -= 1e-6;
      worst = std::max(worst, std::abs((potential(qp) - potential(qm)) / 2e-6 - tau[i]));
    }
    const Eigen::MatrixXd m = kin.mass_matrix(q);
    EXPECT_LT((m - m.transpose()).norm(), 1e-12);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m).eigenvalues().minCoeff(), 0);
  }
  EXPECT_LT(worst, 1e-6);
  double total = 0;
  for (const auto& s : kin.segments()) total += s.mass;
  EXPECT_NEAR(total, 4.970684 + 0.646926 + 3.228604 + 3.587895 + 1.225946 + 1.666555 + 0.735522 + 0.73 + 0.03, 1e-9);
}

// M(q) against the kinetic energy it stands for: 1/2 dq^T M dq = sum over segments of 1/2 m |v_c|^2 +
// 1/2 w^T I_world w, with each segment's centre-of-mass velocity and angular velocity taken from central
// differences of the forward kinematics along dq.
TEST(PandaModel, MassMatrixGivesTheKineticEnergyOfTheSegments) {
  const ArmKinematics kin(panda(), "panda_hand_tcp");
  uint64_t state = 11;
  double worst = 0;
  for (int k = 0; k < 10; ++k) {
    const Eigen::VectorXd q = random_q(state);
    Eigen::VectorXd dq = random_q(state);  // any direction (rad/s)
    const double eps = 1e-6;
    std::vector<Eigen::Isometry3d> fp, fm, f0;
    kin.forward(q + eps * dq, &fp);
    kin.forward(q - eps * dq, &fm);
    kin.forward(q, &f0);
    double energy = 0;
    for (int i = 0; i < 7; ++i) {
      const SegmentInertia& s = kin.segments()[i];
      const Eigen::Vector3d v = (fp[i] * s.com - fm[i] * s.com) / (2 * eps);
      const Eigen::Vector3d w = ArmKinematics::rotation_error(fp[i].linear(), fm[i].linear()) / (2 * eps);
      const Eigen::Matrix3d r = f0[i].linear();
      energy += 0.5 * s.mass * v.squaredNorm() + 0.5 * w.dot(r * s.inertia * r.transpose() * w);
    }
    const Eigen::MatrixXd m = kin.mass_matrix(q);
    worst = std::max(worst, std::abs(0.5 * dq.dot(m * dq) - energy) / energy);
    EXPECT_EQ(m, m.transpose());
  }
  std::printf("1/2 dq^T M dq vs the segments' kinetic energy: max relative difference %.3g\n", worst);
  EXPECT_LT(worst, 1e-6);
}

TEST(PandaModel, OdeBodiesEqualForwardKinematicsAfterSettling) {
  Config cfg;
  PandaDrive drive(cfg, panda());
  for (int s = 0; s < 120; ++s) drive.step_slot(Eigen::Vector3d::Zero());
  std::vector<Eigen::Isometry3d> frames;
  drive.kinematics().forward(drive.q(), &frames);
  double worst_mm = 0, worst_rot = 0;
  for (int i = 0; i < 7; ++i) {
    const Eigen::Isometry3d ode = drive.physics().segment_frame(i);
    worst_mm = std::max(worst_mm, (ode.translation() - frames[i].translation()).norm() * 1e3);
    worst_rot = std::max(worst_rot, ArmKinematics::rotation_error(ode.linear(), frames[i].linear()).norm());
  }
  std::printf("ODE body frames vs FK(q from ODE joints) after 1 s: %.3g mm, %.3g rad\n", worst_mm, worst_rot);
  EXPECT_LT(worst_mm, 0.5);
  EXPECT_LT(worst_rot, 1e-3);
  // The drive's gravity torque comes from ODE's bodies: against the one of FK(q), per joint, and
  // against the same sums over the segment frames read from ODE.
  const Eigen::Vector3d g(0, 0, -9.81);
  Eigen::VectorXd tau_ode, tau_frames;
  drive.physics().gravity_torque(tau_ode);
  std::vector<Eigen::Isometry3d> bodies;
  for (int i = 0; i < 7; ++i) bodies.push_back(drive.physics().segment_frame(i));
  drive.kinematics().gravity_torque_at(bodies, g, tau_frames);
  const double tau_diff = (tau_ode - drive.kinematics().gravity_torque(drive.q(), g)).cwiseAbs().maxCoeff();
  const double same_sums = (tau_ode - tau_frames).cwiseAbs().maxCoeff();
  std::printf("gravity torque from ODE's bodies vs from FK(q): %.3g N m; vs the segment frames' sums: %.3g N m\n",
              tau_diff, same_sums);
  EXPECT_LT(tau_diff, 1e-4);
  EXPECT_LT(same_sums, 1e-11);
  EXPECT_GT(tau_ode.cwiseAbs().maxCoeff(), 10.0);  // a real load: joint 2 holds the arm
}

// The joint angle of hinge i from the segment frames read from ODE: the rotation of the child relative
// to the parent, with the joint origin's fixed rotation (the relative rotation at q = 0) taken out, is
// a turn about the joint axis, whose angle comes from its trace and skew part.
Eigen::VectorXd angles_from_frames(const OdeArm& arm, const ArmKinematics& kin) {
  std::vector<Eigen::Isometry3d> zero;
  kin.forward(Eigen::VectorXd::Zero(7), &zero);
  Eigen::VectorXd q(7);
  for (int i = 0; i < 7; ++i) {
    const Eigen::Matrix3d parent = i ? Eigen::Matrix3d(arm.segment_frame(i - 1).linear()) : Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d parent0 = i ? Eigen::Matrix3d(zero[i - 1].linear()) : Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d turn = (parent0.transpose() * zero[i].linear()).transpose() *
                                 (parent.transpose() * arm.segment_frame(i).linear());
    const Eigen::Vector3d skew(turn(2, 1) - turn(1, 2), turn(0, 2) - turn(2, 0), turn(1, 0) - turn(0, 1));
    q[i] = std::atan2(0.5 * skew.dot(kin.joints()[i]->axis), 0.5 * (turn.trace() - 1));
  }
  return q;
}

// read_state follows each hinge from its last reading by the small turn since (no atan2). Against the
// angles of the bodies' rotations: along the drive's circle, and through violent open-loop motion
// (joints slamming their stops) read every step (the series) and every 25th (the atan2 fallback for
// turns above 1e-3 rad), which must agree with each other at the common steps.
TEST(PandaModel, TrackedJointAnglesEqualTheBodiesRotations) {
  Config cfg;
  PandaDrive drive(cfg, panda());
  const ArmKinematics& kin = drive.kinematics();
  double worst_drive = 0;
  for (int s = 1; s <= 1200; ++s) {
    const double t = s * drive.slot_s();
    const Eigen::Vector3d target(100 * std::cos(4 * t), 100 * std::sin(4 * t), 150 + 50 * std::sin(t));
    drive.step_slot(15e-3 * (target - drive.hand_position_mm()));
    const Eigen::VectorXd ref = angles_from_frames(drive.physics(), kin);  // in (-pi, pi]; joint 6 reaches 3.75
    for (int i = 0; i < 7; ++i) worst_drive = std::max(worst_drive, std::abs(std::remainder(drive.q()[i] - ref[i], 2 * M_PI)));
  }
  std::printf("drive, 1200 slots on a circle: tracked angles vs the bodies' rotations %.3g rad\n", worst_drive);
  EXPECT_LT(worst_drive, 1e-10);

  OdeArmOptions o;
  o.table = false;
  OdeArm arm(panda(), kin, o);
  Eigen::VectorXd q, qd, tau(7);
  const double h = 1.0 / 12000;
  std::vector<Eigen::VectorXd> every_step;
  double rate_error = 0, max_rate = 0;
  for (int every : {1, 25}) {
    // Every joint turning at 2 rad/s (joint 6 at 3 rad/s), half the joints' rated torques swinging them back.
    Eigen::VectorXd qd0 = Eigen::VectorXd::Constant(7, 2.0);
    qd0[5] = 3.0;
    arm.set_state(drive.q_home(), qd0);
    double worst = 0, travelled = 0, between = 0;
    Eigen::VectorXd last = drive.q_home();
    for (int k = 1; k <= 6000; ++k) {
      for (int i = 0; i < 7; ++i) tau[i] = 0.5 * kin.joints()[i]->effort * std::sin(2 * M_PI * 3 * k * h + i);
      arm.step(tau, h);
      if (k % every) continue;
      arm.read_state(q, qd);
      const Eigen::VectorXd ref = angles_from_frames(arm, kin);
      for (int i = 0; i < 7; ++i) worst = std::max(worst, std::abs(std::remainder(q[i] - ref[i], 2 * M_PI)));
      travelled += (q - last).cwiseAbs().sum();
      last = q;
      if (every == 1) {
        // ODE moves the bodies with the new velocities: the step's change over h is the rate read.
        if (k > 1) rate_error = std::max(rate_error, ((q - every_step.back()) / h - qd).cwiseAbs().maxCoeff());
        max_rate = std::max(max_rate, qd.cwiseAbs().maxCoeff());
        every_step.push_back(q);
      }
      else between = std::max(between, (q - every_step[size_t(k - 1)]).cwiseAbs().maxCoeff());
    }
    std::printf("open loop, read every %d steps: tracked angles vs the bodies' rotations %.3g rad over %.1f rad "
                "of travel; vs reading every step %.3g rad\n", every, worst, travelled, between);
    EXPECT_LT(worst, 1e-8);  // the hinges' constraint error when they hit their stops
    EXPECT_GT(travelled, 5.0);
    if (every > 1) {
      EXPECT_LT(between, 1e-12);
    }
  }
  // A wrong axis or sign would miss by the rate itself; the stops' position correction (ERP) moves a
  // joint that hits one by more than its velocity does, about 1e-3 rad/s here.
  std::printf("open loop: (q_k - q_k-1) / h vs the rate read, worst %.3g rad/s (rates up to %.2f rad/s)\n",
              rate_error, max_rate);
  EXPECT_LT(rate_error, 1e-4 * max_rate);
  // set_state starts the tracking again from the new pose.
  arm.set_state(drive.q_home(), Eigen::VectorXd::Zero(7));
  arm.read_state(q, qd);
  EXPECT_LT((q - drive.q_home()).cwiseAbs().maxCoeff(), 1e-12);
}

// The gravity torque of FK holds ODE's arm in place: the benchmarks' bare floor (bench_env, bench_drive)
// steps the arm 50 slots from one pose with these torques and relies on it staying there.
TEST(PandaModel, GravityTorqueHoldsTheOdeArmInPlace) {
  Config cfg;
  PandaDrive home(cfg, panda());
  const ArmKinematics& kin = home.kinematics();
  OdeArmOptions o;
  OdeArm arm(panda(), kin, o);
  const Eigen::VectorXd q0 = home.solve_hand_mm(Eigen::Vector3d(50, 0, 200));
  const Eigen::VectorXd tau = kin.gravity_torque(q0, o.gravity_m_s2);
  arm.set_state(q0, Eigen::VectorXd::Zero(7));
  Eigen::VectorXd q, qd;
  for (int k = 0; k < 500; ++k) arm.step(tau, 1.0 / 12000);
  arm.read_state(q, qd);
  const double moved = (q - q0).cwiseAbs().maxCoeff(), rate = qd.cwiseAbs().maxCoeff();
  std::printf("500 steps (50 slots) held by the gravity torque: joints moved %.3g rad, rates %.3g rad/s\n", moved, rate);
  EXPECT_LT(moved, 1e-8);
  EXPECT_EQ(arm.contacts_last_step(), 0);
  // Without the torques the same arm falls: the bound above is not met by doing nothing.
  arm.set_state(q0, Eigen::VectorXd::Zero(7));
  for (int k = 0; k < 500; ++k) arm.step(Eigen::VectorXd::Zero(7), 1.0 / 12000);
  arm.read_state(q, qd);
  EXPECT_GT((q - q0).cwiseAbs().maxCoeff(), 1e-2);
}

}  // namespace
}  // namespace isc3
