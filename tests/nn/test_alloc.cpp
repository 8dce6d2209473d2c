// The batch-1 inference paths allocate nothing, and neither do the learned modules of a slot, the plant's
// drive or a whole env slot. Counted in this test binary by a replaced global operator new and by
// interposing malloc & co. (Eigen allocates with malloc, not operator new), both
// forwarding to glibc's allocator.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include <cmath>
#include <memory>
#include <string>

#include "agents/env_builder.hpp"
#include "agents/policy_models.hpp"
#include "agents/sfe_mine.hpp"
#include "agents/sfr_lstm.hpp"
#include "core/nn/nn.hpp"
#include "core/rng.hpp"
#include "core/robot/robot_model.hpp"
#include "envs/panda_drive.hpp"

// AddressSanitizer owns malloc and operator new: interposing them as below crashes an ASan build
// before main (scripts/sanitize.sh). There the counting tests are replaced by one skipped test; the
// normal build runs them.
#if defined(__SANITIZE_ADDRESS__)
#define ISC3_TEST_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ISC3_TEST_UNDER_ASAN 1
#endif
#endif

#ifdef ISC3_TEST_UNDER_ASAN
TEST(NnAllocations, NeedTheRealAllocator) {
  GTEST_SKIP() << "allocation counting interposes malloc, which AddressSanitizer replaces";
}
#else
namespace {
std::atomic<long> g_allocations{0};
}

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);

void* malloc(size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
void* aligned_alloc(size_t alignment, size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, size_t alignment, size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(alignment, n);
  return *out ? 0 : ENOMEM;
}
void free(void* p) { __libc_free(p); }
}

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }

namespace isc3::nn {
namespace {

template <typename F>
long allocations_during(F&& f) {
  const long before = g_allocations.load();
  f();
  return g_allocations.load() - before;
}

TEST(NnAllocations, CounterSeesBothKindsOfAllocation) {
  EXPECT_GE(allocations_during([] { delete new std::vector<int>(10); }), 2);
  EXPECT_GE(allocations_during([] { Eigen::MatrixXf m(64, 64); m.setZero(); }), 1);
}

template <typename S>
void check_mlp() {
  Rng rng(1);
  Mlp<S> mlp({6, 64, 128, 128, 64, 1}, Activation::Relu, Activation::Identity, rng);
  VecX<S> x = VecX<S>::Random(6);
  S sum = 0;
  EXPECT_EQ(allocations_during([&] {
              for (int k = 0; k < 100; ++k) {
                x[0] = S(k) / 100;
                sum += mlp.infer(x)[0];
              }
            }),
            0);
  EXPECT_TRUE(std::isfinite(double(sum)));
}

TEST(NnAllocations, MlpInferAllocatesNothing) {
  check_mlp<float>();
  check_mlp<double>();
}

template <typename S>
void check_lstm() {
  Rng rng(2);
  Lstm<S> lstm(3, 64, 3, rng);
  LstmState<S> state = lstm.zero_state();
  VecX<S> x = VecX<S>::Random(3);
  EXPECT_EQ(allocations_during([&] {
              lstm.reset();
              for (int k = 0; k < 100; ++k) {
                lstm.step(x);
                lstm.step(x, state);
              }
            }),
            0);
  EXPECT_TRUE(lstm.state().h.allFinite());
}

TEST(NnAllocations, LstmStepAllocatesNothing) {
  check_lstm<float>();
  check_lstm<double>();
}

template <typename S>
void check_encoder_decoder() {
  Rng rng(3);
  EncoderDecoderConfig cfg;  // docs/spec.md §5: 3 -> 3x64 LSTM, T = 80, M = 20
  LstmEncoderDecoder<S> sfr(cfg, rng);
  MatX<S> window = MatX<S>::Random(3, cfg.input_steps);
  MatX<S> prediction(3, cfg.output_steps);
  EXPECT_EQ(allocations_during([&] {
              for (int k = 0; k < 5; ++k) {
                window(0, 0) = S(k);
                sfr.predict(window, prediction);
              }
            }),
            0);
  EXPECT_TRUE(prediction.allFinite());
}

TEST(NnAllocations, EncoderDecoderPredictAllocatesNothing) {
  check_encoder_decoder<float>();
  check_encoder_decoder<double>();
}

// The learned modules of a slot on the committed models (assets/models), as the env calls them: the SFE
// statistic, the D3QN update policy, the streaming SFR receiver and the TD3 gain policy. Their first call
// is made before counting (nothing is allocated lazily), then 300 slots allocate nothing.
TEST(NnAllocations, LearnedSlotModulesAllocateNothing) {
  const std::string dir = std::string(ISC3_SOURCE_DIR) + "/assets/models/";
  const Config cfg;
  auto sfe = load_mine_extractor(dir + "sfe_mine.isc3nn");
  auto update = load_update_policy(dir + "hr-madrl_update.isc3nn", cfg);
  auto gain = load_gain_policy(dir + "hr-madrl_gain.isc3nn", cfg);
  SfrStreamingReconstructor sfr(std::make_shared<const SfrModel>(SfrModel::load(dir + "sfr_lstm.isc3nn")));
  std::unique_ptr<Reconstructor> sfr_copy = sfr.clone();
  const TxView tx;
  double sum = 0;
  auto slot = [&](int k) {
    const Eigen::Vector3d v(std::sin(0.1 * k), std::cos(0.1 * k), 0.01 * k), vs(0.5, -0.5, 0.1);
    const double m = sfe->statistic(v, vs);
    sum += update->act(UpdateObs(m, double(k % 20), 40.0), tx);
    sfr.push(v);
    sfr_copy->push(v);
    GainObs g;
    g << sfr.predict() - v, double(k % 2), 40.0;
    sum += gain->act(g) + m;
  };
  slot(0);
  EXPECT_EQ(allocations_during([&] {
              for (int k = 1; k <= 300; ++k) slot(k);
            }),
            0);
  EXPECT_TRUE(std::isfinite(sum));
  EXPECT_EQ(sfr.predict(), sfr_copy->predict());  // a clone steps the same way
}

// A whole slot allocates nothing, plant included: an hr-madrl env (the committed models) and a plain one
// (built-in policies, distance SFE, hold at the Rx), each over 500 slots after 50 warm-up slots (the
// drive evaluates into its workspace, the channel keeps packets in flight in a fixed ring).
TEST(NnAllocations, EnvSlotAllocatesNothing) {
  Config c;
  c.env.psnr_mode = "fixed";
  auto learned = EnvBuilder::for_scheme("hr-madrl", c, std::string(ISC3_SOURCE_DIR) + "/assets/models").make();
  Config pc = c;
  pc.env.update_policy = "always";
  pc.env.gain_policy = "fixed";
  auto plain = EnvBuilder::from_config(pc).make();
  auto count = [&](TeleopEnv& env) {
    env.reset(1);
    for (int k = 0; k < 50; ++k) env.step_auto();
    return allocations_during([&] {
      for (int k = 0; k < 500; ++k) env.step_auto();
    });
  };
  EXPECT_EQ(count(*learned), 0);
  EXPECT_EQ(count(*plain), 0);
}

// The drive alone at its edges: with the software walls off, 450 slots of full-speed commands stretch the
// arm until joints pass the IK's stop margin (held at their stops, the task solved again with the other
// joints), with a push on the TCP in a sixth of them; with the yaw free and held. Nothing is allocated.
// (Table contacts are not part of it: ODE grows its own step and contact arenas the first time a world
// has that many contacts, and the software floor keeps the arm off the table.)
TEST(NnAllocations, DriveSlotAllocatesNothingAtItsLimits) {
  static const RobotModel model = RobotModel::load_urdf(std::string(ISC3_SOURCE_DIR) + "/assets/panda/panda.urdf");
  const Config cfg;
  const Eigen::Vector3d commands[] = {{-1.7, 0, 0}, {1.7, 0, 0}, {1, 1, -1}};
  for (const bool hold_yaw : {false, true}) {
    DriveParams p = DriveParams::from_config(cfg);
    p.hold_yaw = hold_yaw;
    p.walls_lo_m.setConstant(-INFINITY);
    p.walls_hi_m.setConstant(INFINITY);
    PandaDrive drive(cfg, model, p);
    drive.step_slot(Eigen::Vector3d::Zero());
    EXPECT_EQ(allocations_during([&] {
                for (int k = 0; k < 450; ++k)
                  drive.step_slot(commands[k / 150], k % 60 < 10 ? Eigen::Vector3d(0, 0, -20) : Eigen::Vector3d::Zero());
              }),
              0)
        << "hold_yaw " << hold_yaw;
    EXPECT_TRUE(drive.healthy());
    EXPECT_EQ(drive.stats().contact_substeps, 0);
    EXPECT_LT(drive.stats().min_limit_distance_rad, p.limit_margin_rad) << "hold_yaw " << hold_yaw;
  }
}

}  // namespace
}  // namespace isc3::nn
#endif  // ISC3_TEST_UNDER_ASAN
