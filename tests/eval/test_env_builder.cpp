// The one env builder: every model file is read once however many envs use it, the envs it makes
// share the weights and nothing else, and the C ABI's config env and the evaluation's scheme env are
// the same env when they name the same files.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <thread>

#include "agents/env_builder.hpp"
#include "agents/schemes.hpp"
#include "core/error.hpp"
#include "core/nn/tensor_file.hpp"
#include "envs/spaces.hpp"
#include "envs/vector_env.hpp"

using namespace isc3;
namespace fs = std::filesystem;

namespace {

const std::string kModels = default_models_dir();

Config learned_config() {
  Config c;
  c.episode.length_slots = 200;
  c.episode.warmup_slots = 20;
  c.env.psnr_mode = "fixed";
  c.channel.psnr_db = 20;
  c.env.sfe_model = kModels + "/sfe_mine.isc3nn";
  c.env.sfr_model = kModels + "/sfr_lstm.isc3nn";
  c.env.update_policy = "model";
  c.env.update_model = kModels + "/hr-madrl_update.isc3nn";
  c.env.gain_policy = "model";
  c.env.gain_model = kModels + "/hr-madrl_gain.isc3nn";
  return c;
}

// Plays one episode with the env's own policies.
std::vector<SlotInfo> play(TeleopEnv& env, uint64_t seed) {
  env.reset(seed);
  std::vector<SlotInfo> out;
  while (!env.needs_reset()) out.push_back(env.step_auto());
  return out;
}

}  // namespace

TEST(EnvBuilder, AVectorEnvOfEightLearnedEnvsReadsEachModelFileOnce) {
  const int64_t before = nn::TensorFileReader::files_read();
  const EnvBuilder b = EnvBuilder::from_config(learned_config());
  EXPECT_EQ(nn::TensorFileReader::files_read() - before, 4);  // SFE, SFR, T, F
  VectorEnv v(8, 2, [&](int) { return b.make(); });
  v.reset(11, nullptr);
  std::vector<SlotInfo> info(8);
  for (int s = 0; s < 15; ++s) v.step(nullptr, nullptr, info.data(), nullptr, nullptr);  // inside the warm-up
  EXPECT_EQ(nn::TensorFileReader::files_read() - before, 4);
  // Every env sends in warm-up, and the learned stack ran without a fault.
  for (const auto& i : info) {
    EXPECT_EQ(i.a, 1);
    EXPECT_FALSE(i.fault);
  }
}

TEST(EnvBuilder, EnvsThatShareWeightsKeepTheirOwnStateAndEqualAFreshBuild) {
  const EnvBuilder b = EnvBuilder::from_config(learned_config());
  auto e1 = b.make(), e2 = b.make();
  // Interleave two episodes with different seeds on envs that share the SFR and policies.
  e1->reset(3);
  e2->reset(4);
  std::vector<SlotInfo> s1, s2;
  while (!e1->needs_reset() || !e2->needs_reset()) {
    if (!e1->needs_reset()) s1.push_back(e1->step_auto());
    if (!e2->needs_reset()) s2.push_back(e2->step_auto());
  }
  const auto fresh = EnvBuilder::from_config(learned_config()).make();
  const auto r1 = play(*fresh, 3);
  const auto r2 = play(*fresh, 4);
  ASSERT_EQ(s1.size(), r1.size());
  ASSERT_EQ(s2.size(), r2.size());
  long sent = 0;
  for (size_t i = 0; i < r1.size(); ++i) {
    EXPECT_EQ(s1[i].a, r1[i].a) << i;
    EXPECT_EQ(s1[i].x_bar, r1[i].x_bar) << i;
    EXPECT_EQ(s1[i].x_tilde, r1[i].x_tilde) << i;
    sent += r1[i].a;
  }
  for (size_t i = 0; i < r2.size(); ++i) EXPECT_EQ(s2[i].x_bar, r2[i].x_bar) << i;
  // The learned update policy skips some samples after warm-up at 20 dB (else the test shows nothing).
  EXPECT_LT(sent, long(r1.size()));
}

TEST(EnvBuilder, MakeFromTwoThreadsGivesEqualEnvs) {
  const EnvBuilder b = EnvBuilder::from_config(learned_config());
  std::vector<SlotInfo> r[2];
  std::thread t0([&] { auto e = b.make(); r[0] = play(*e, 9); });
  std::thread t1([&] { auto e = b.make(); r[1] = play(*e, 9); });
  t0.join();
  t1.join();
  ASSERT_EQ(r[0].size(), r[1].size());
  for (size_t i = 0; i < r[0].size(); ++i) EXPECT_EQ(r[0][i].x_bar, r[1][i].x_bar) << i;
}

TEST(EnvBuilder, TheConfigEnvAndTheSchemeEnvAreTheSameEnv) {
  // The C ABI builds from [env]; `isc3 eval --schemes hr-madrl` from the models dir. Same files,
  // same episode, bit for bit.
  Config c = learned_config();
  const auto from_cfg = EnvBuilder::from_config(c).make();
  Config plain = c;
  plain.env.sfe_model.clear();
  plain.env.sfr_model.clear();
  const auto from_scheme = EnvBuilder::for_scheme("hr-madrl", plain, kModels).make();
  const auto a = play(*from_cfg, 21), b = play(*from_scheme, 21);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].a, b[i].a) << i;
    EXPECT_EQ(a[i].x_bar, b[i].x_bar) << i;
  }
}

TEST(EnvBuilder, ASchemeUsesTheSfeAndSfrThatEnvNames) {
  Config c;
  c.env.sfe_model = "/nonexistent/other_sfe.isc3nn";
  // The scheme's own SFE would be found in the models dir; [env]'s key wins, so the missing file is named.
  try {
    EnvBuilder::for_scheme("hr-madrl", c, kModels);
    FAIL() << "built with a missing env.sfe_model";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/other_sfe.isc3nn"), std::string::npos) << e.what();
  }
  // Copies of the SFE and SFR elsewhere: the scheme reads those, and its policies from the models dir.
  const fs::path dir = fs::temp_directory_path() / ("isc3_builder_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  fs::copy_file(kModels + "/sfe_mine.isc3nn", dir / "sfe.isc3nn", fs::copy_options::overwrite_existing);
  fs::copy_file(kModels + "/sfr_lstm.isc3nn", dir / "sfr.isc3nn", fs::copy_options::overwrite_existing);
  c.env.sfe_model = (dir / "sfe.isc3nn").string();
  c.env.sfr_model = (dir / "sfr.isc3nn").string();
  const EnvBuilder b = EnvBuilder::for_scheme("hr-madrl", c, kModels);
  EXPECT_NE(b.modules().find("SFE=" + c.env.sfe_model), std::string::npos) << b.modules();
  EXPECT_NE(b.modules().find("SFR=" + c.env.sfr_model), std::string::npos) << b.modules();
  EXPECT_NE(b.modules().find("T=" + kModels + "/hr-madrl_update.isc3nn"), std::string::npos) << b.modules();
  EXPECT_THROW(EnvBuilder::for_scheme("case5", c, "/nonexistent/models"), SchemeUnavailable);
  fs::remove_all(dir);
}

TEST(EnvBuilder, ModelPoliciesWithoutFilesAreAClearError) {
  Config c;
  c.env.update_policy = "model";
  try {
    EnvBuilder::from_config(c);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("env.update_model"), std::string::npos) << e.what();
  }
}

TEST(EnvSpaces, TheLayoutIsWrittenOnceAndTheBoundsFollowTheConfig) {
  Config c;
  c.episode.length_slots = 500;
  const AgentSpaces u = agent_spaces(c, AgentId::Update), g = agent_spaces(c, AgentId::Gain);
  EXPECT_EQ(u.observation.dim(), kUpdateObsDim);
  EXPECT_EQ(g.observation.dim(), kGainObsDim);
  EXPECT_EQ(kUpdateObsDim, 3);
  EXPECT_EQ(kGainObsDim, 5);
  EXPECT_TRUE(u.action.discrete);
  EXPECT_EQ(u.action.n, 2);
  EXPECT_DOUBLE_EQ(u.observation.high[1], 500.0);   // τ̂ ≤ the episode length
  EXPECT_NEAR(u.observation.high[2], 4.8e7, 1.0);   // σ² at −20 dB: 480 000 mm² × 100
  EXPECT_TRUE(std::isinf(g.observation.low[0]));
  EXPECT_DOUBLE_EQ(g.action.low[0], -1.0);
  EXPECT_DOUBLE_EQ(g.action.high[0], 1.0);
  // A real episode's observations lie inside the spaces.
  const auto env = EnvBuilder::from_config(learned_config()).make();
  const AgentSpaces ue = agent_spaces(env->config(), AgentId::Update), ge = agent_spaces(env->config(), AgentId::Gain);
  env->reset(5);
  while (!env->needs_reset()) {
    for (int j = 0; j < kUpdateObsDim; ++j) {
      EXPECT_GE(env->update_obs()[j], ue.observation.low[size_t(j)]);
      EXPECT_LE(env->update_obs()[j], ue.observation.high[size_t(j)]);
    }
    env->step_auto();
    const GainObs n = env->next_gain_obs();
    for (int j = 0; j < kGainObsDim; ++j) {
      EXPECT_GE(n[j], ge.observation.low[size_t(j)]);
      EXPECT_LE(n[j], ge.observation.high[size_t(j)]);
    }
  }
}

TEST(EnvSpaces, TheNextGainObservationIsTheRxStateAfterTheMotion) {
  const auto env = EnvBuilder::from_config(learned_config()).make();
  env->reset(8);
  const GainObs g0 = env->next_gain_obs();
  EXPECT_EQ(g0.head<4>(), Eigen::Vector4d::Zero());
  EXPECT_DOUBLE_EQ(g0[4], env->sigma2_mm2());
  for (int s = 0; s < 40; ++s) {
    const SlotInfo i = env->step_auto();
    const GainObs n = env->next_gain_obs();
    EXPECT_EQ(Vec3(n.head<3>()), Vec3(i.x_tilde - i.x_bar)) << s;
    EXPECT_EQ(n[3], i.delivered ? 1.0 : 0.0);
  }
}
