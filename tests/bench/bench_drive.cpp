// Physics and drive: the drive system's slots per second (10 substeps each, single thread) beside the
// bare ODE steps of the same model, MuJoCo 2.2.2 stepping the same URDF at the same rate, and the Reach
// task's steps per second beside panda-gym's PandaReach-v3 (ANCHORS.md: 672 steps/s).
//
//   build-XYZ/bin/bench_drive                         (ratios are printed after the table)
#include <benchmark/benchmark.h>

#include <ctime>
#include <cmath>
#include <cstdio>
#include <map>
#include <regex>
#include <string>

#include "core/config.hpp"
#include "core/fsutil.hpp"
#include "core/robot/robot_model.hpp"
#include "envs/ode_arm.hpp"
#include "envs/panda_drive.hpp"
#include "envs/panda_reach.hpp"

#ifdef ISC3_WITH_MUJOCO
#include <mujoco/mujoco.h>
#endif

namespace {

using namespace isc3;

const std::string kUrdf = std::string(ISC3_SOURCE_DIR) + "/assets/panda/panda.urdf";

const RobotModel& panda() {
  static const RobotModel model = RobotModel::load_urdf(kUrdf);
  return model;
}

std::map<std::string, double>& seconds_per_item() {
  static std::map<std::string, double> m;
  return m;
}

double thread_cpu_s() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Runs `body` (one item per call) under the benchmark loop and keeps the mean thread CPU time per item
// (CPU time, not wall time: the machine is shared and wall time swings with the load).
template <class F>
void timed(benchmark::State& state, const std::string& name, F&& body) {
  long items = 0;
  const double t0 = thread_cpu_s();
  for (auto _ : state) {
    body();
    ++items;
  }
  const double s = thread_cpu_s() - t0;
  seconds_per_item()[name] = s / std::max<long>(items, 1);
  state.SetItemsProcessed(items);
}

// The drive system: a 100 mm/s circle under the P law, one step_slot per item.
void drive_slot(benchmark::State& state, bool table) {
  Config cfg;
  DriveParams p = DriveParams::from_config(cfg);
  p.table = table;
  PandaDrive drive(cfg, panda(), p);
  drive.reset_hand_mm(Eigen::Vector3d(50, 0, 200));
  long s = 0;
  timed(state, table ? "drive" : "drive_no_table", [&] {
    const double t = (++s) * drive.slot_s();
    const Eigen::Vector3d target(50 * std::cos(2 * t), 50 * std::sin(2 * t), 200);
    drive.step_slot(15e-3 * (target - drive.hand_position_mm()));
    if (s % 12000 == 0) drive.reset_hand_mm(Eigen::Vector3d(50, 0, 200));
  });
}

// The same bodies, joints and table in ODE with constant gravity-holding torques: 10 dWorldSteps per item.
// The torques hold the arm at the drive's pose (within 1e-10 rad over 50 slots:
// PandaModel.GravityTorqueHoldsTheOdeArmInPlace); it is placed there again every 50 slots (set_state,
// 0.8 us, once per 50 items here, untimed in the paired loop) so the numerical drift never adds up.
void bare_ode_slot(benchmark::State& state, bool table) {
  Config cfg;
  const ArmKinematics kin(panda(), "panda_hand_tcp");
  OdeArmOptions o;
  o.table = table;
  OdeArm arm(panda(), kin, o);
  PandaDrive home(cfg, panda());
  const Eigen::VectorXd q = home.solve_hand_mm(Eigen::Vector3d(50, 0, 200));
  arm.set_state(q, Eigen::VectorXd::Zero(7));
  const Eigen::VectorXd tau = kin.gravity_torque(q, o.gravity_m_s2);
  const int substeps = static_cast<int>(cfg.time.substeps);
  const double h = 1.0 / (cfg.time.slot_hz * substeps);
  const Eigen::VectorXd rest = Eigen::VectorXd::Zero(7);
  long s = 0;
  timed(state, table ? "bare" : "bare_no_table", [&] {
    if (s++ % 50 == 0) arm.set_state(q, rest);
    for (int k = 0; k < substeps; ++k) arm.step(tau, h);
  });
}

// Drive slot and bare slot interleaved in one loop, each timed with the thread CPU clock: the ratio of
// the two sums is immune to the load swings of a shared machine that separate runs suffer.
void paired(benchmark::State& state, bool table) {
  Config cfg;
  DriveParams p = DriveParams::from_config(cfg);
  p.table = table;
  PandaDrive drive(cfg, panda(), p);
  drive.reset_hand_mm(Eigen::Vector3d(50, 0, 200));
  const ArmKinematics kin(panda(), "panda_hand_tcp");
  OdeArmOptions o;
  o.table = table;
  OdeArm arm(panda(), kin, o);
  const Eigen::VectorXd q = drive.solve_hand_mm(Eigen::Vector3d(50, 0, 200));
  const Eigen::VectorXd tau = kin.gravity_torque(q, o.gravity_m_s2), rest = Eigen::VectorXd::Zero(7);
  const int substeps = static_cast<int>(cfg.time.substeps);
  const double h = 1.0 / (cfg.time.slot_hz * substeps);
  double drive_s = 0, bare_s = 0;
  long s = 0;
  for (auto _ : state) {
    const double t = (++s) * drive.slot_s();
    const Eigen::Vector3d target(50 * std::cos(2 * t), 50 * std::sin(2 * t), 200);
    if (s % 50 == 1) arm.set_state(q, rest);
    const double t0 = thread_cpu_s();
    drive.step_slot(15e-3 * (target - drive.hand_position_mm()));
    const double t1 = thread_cpu_s();
    for (int k = 0; k < substeps; ++k) arm.step(tau, h);
    const double t2 = thread_cpu_s();
    drive_s += t1 - t0, bare_s += t2 - t1;
    if (s % 12000 == 0) drive.reset_hand_mm(Eigen::Vector3d(50, 0, 200));
  }
  const std::string key = table ? "paired" : "paired_no_table";
  seconds_per_item()[key + "_drive"] = drive_s / std::max<long>(s, 1);
  seconds_per_item()[key + "_bare"] = bare_s / std::max<long>(s, 1);
  state.counters["ratio"] = drive_s / bare_s;
}
void BM_DriveVsBarePaired(benchmark::State& state) { paired(state, true); }
void BM_DriveVsBarePairedNoTable(benchmark::State& state) { paired(state, false); }
BENCHMARK(BM_DriveVsBarePaired)->MinTime(3.0);
BENCHMARK(BM_DriveVsBarePairedNoTable)->MinTime(3.0);

void BM_DriveSlot(benchmark::State& state) { drive_slot(state, true); }
void BM_BareOdeSlot(benchmark::State& state) { bare_ode_slot(state, true); }
void BM_DriveSlotNoTable(benchmark::State& state) { drive_slot(state, false); }
void BM_BareOdeSlotNoTable(benchmark::State& state) { bare_ode_slot(state, false); }
BENCHMARK(BM_DriveSlot)->MinTime(2.0);
BENCHMARK(BM_BareOdeSlot)->MinTime(2.0);
BENCHMARK(BM_DriveSlotNoTable)->MinTime(2.0);
BENCHMARK(BM_BareOdeSlotNoTable)->MinTime(2.0);

#ifdef ISC3_WITH_MUJOCO
// MuJoCo loads the same URDF (visual meshes stripped: MuJoCo 2.2's URDF import cannot read OBJ, and
// visuals do not enter the dynamics); fixed links are fused like ODE's merged bodies. Euler at 1200 Hz,
// constant gravity-holding forces, contacts off (MuJoCo's URDF has no table).
void BM_MujocoSlot(benchmark::State& state) {
  Config cfg;
  std::string xml = read_file(kUrdf);
  xml = std::regex_replace(xml, std::regex("<visual>[\\s\\S]*?</visual>"), "");
  xml = std::regex_replace(xml, std::regex("<robot name=\"panda\">"),
                           "<robot name=\"panda\"><mujoco><compiler discardvisual=\"true\" fusestatic=\"true\"/></mujoco>");
  const std::string path = "/tmp/isc3_bench_panda_mujoco.urdf";
  write_file_atomic(path, xml);
  char error[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
  if (!m) {
    state.SkipWithError((std::string("MuJoCo could not load the URDF: ") + error).c_str());
    return;
  }
  const int substeps = static_cast<int>(cfg.time.substeps);
  m->opt.timestep = 1.0 / (cfg.time.slot_hz * substeps);
  m->opt.integrator = mjINT_EULER;
  m->opt.disableflags |= mjDSBL_CONTACT;
  mjData* d = mj_makeData(m);
  PandaDrive home(cfg, panda());
  const Eigen::VectorXd q = home.solve_hand_mm(Eigen::Vector3d(50, 0, 200));
  const ArmKinematics kin(panda(), "panda_hand_tcp");
  const Eigen::VectorXd tau = kin.gravity_torque(q, Eigen::Vector3d(0, 0, -9.81));
  for (int i = 0; i < std::min(7, m->nq); ++i) d->qpos[i] = q[i];
  mj_forward(m, d);
  timed(state, "mujoco", [&] {
    mj_resetData(m, d);  // from the same pose every slot, like the bare ODE loop
    for (int i = 0; i < std::min(7, m->nq); ++i) d->qpos[i] = q[i];
    for (int k = 0; k < substeps; ++k) {
      for (int i = 0; i < std::min(7, m->nv); ++i) d->qfrc_applied[i] = tau[i];
      mj_step(m, d);
    }
  });
  state.counters["nbody"] = m->nbody;
  mj_deleteData(d);
  mj_deleteModel(m);
}
BENCHMARK(BM_MujocoSlot)->MinTime(2.0);
#endif

// The Reach task at panda-gym's rates (25 Hz, 20 substeps at 500 Hz) under the scripted policy.
void BM_ReachStep(benchmark::State& state) {
  Config cfg;
  PandaReach env(cfg, panda());
  ReachObservation o = env.reset(0);
  uint64_t episode = 0;
  timed(state, "reach", [&] {
    const ReachStep st = env.step((o.desired_goal - o.achieved_goal) / 0.05);
    o = st.obs;
    if (st.terminated || st.truncated) o = env.reset(++episode);
  });
}
BENCHMARK(BM_ReachStep)->MinTime(2.0);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  auto& t = seconds_per_item();
  auto us = [&](const char* k) { return t.count(k) ? t[k] * 1e6 : NAN; };
  std::printf("\nPhysics and drive (one slot = 10 substeps at 1200 Hz, single thread, thread CPU time)\n");
  std::printf("  drive slot (IK + joint control + ODE, with table) %8.2f us  = %8.0f slots/s\n", us("drive"), 1e6 / us("drive"));
  std::printf("  bare ODE, same model, with table                  %8.2f us  = %8.0f slots/s, %.2f us per dWorldStep\n",
              us("bare"), 1e6 / us("bare"), us("bare") / 10);
  std::printf("  drive overhead ratio, separate runs               %8.3f x\n", us("drive") / us("bare"));
  std::printf("  drive overhead ratio, interleaved (the figure)    %8.3f x   (drive %.2f us / bare %.2f us; target <= 1.15)\n",
              us("paired_drive") / us("paired_bare"), us("paired_drive"), us("paired_bare"));
  std::printf("  the same without the table                        %8.3f x   (drive %.2f us / bare %.2f us)\n",
              us("paired_no_table_drive") / us("paired_no_table_bare"), us("paired_no_table_drive"), us("paired_no_table_bare"));
  std::printf("  without the table: drive %.2f us, bare %.2f us, ratio %.3f x\n", us("drive_no_table"), us("bare_no_table"),
              us("drive_no_table") / us("bare_no_table"));
  if (t.count("mujoco"))
    std::printf("  MuJoCo 2.2.2, same URDF, Euler, no contacts       %8.2f us  = %8.0f slots/s; bare ODE (no table) / MuJoCo = %.2f x\n",
                us("mujoco"), 1e6 / us("mujoco"), us("bare_no_table") / us("mujoco"));
  else
    std::printf("  MuJoCo: not built (cmake -DISC3_WITH_MUJOCO=ON) or filtered out\n");
  std::printf("  Reach step (25 Hz, 20 substeps at 500 Hz)         %8.2f us  = %8.0f steps/s = %.1f x panda-gym's 672 steps/s (target >= 5 x)\n",
              us("reach"), 1e6 / us("reach"), 1e6 / us("reach") / 672.0);
  return 0;
}
