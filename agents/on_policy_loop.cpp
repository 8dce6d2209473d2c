// The on-policy loop of Case 7: T and F by PPO (agents/ppo.hpp), one episode is one rollout.
//
//   for each episode:
//     reset the env (seed from (seed, episode), PSNR in the training range)
//     per slot: a_i = 1 in warm-up (not part of the rollout: the action is not the policy's), else
//               a_i ~ π_T(·|ŝ_i); k_i ~ π_F(·|s_i), the env applies clip(k_i, −1, 1); record
//               (s, action, log π, V, scaled reward, d) for both agents
//     the segment's end is a time limit (bootstrap with V of the last state) unless
//     segment_end_is_terminal; a physics fault drops the slot
//     PPO update over the rollout: GAE, then epochs of clipped-objective minibatch steps
#include <algorithm>
#include <chrono>

#include "agents/ppo.hpp"
#include "agents/resumable_run.hpp"
#include "agents/rl_loop.hpp"
#include "core/rng.hpp"

namespace isc3 {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

class OnPolicyLoop final : public RlLoop {
 public:
  OnPolicyLoop(const Config& cfg, const TrainerOptions& opt)
      : cfg_(cfg),
        opt_(opt),
        scale_(obs_scale_of(cfg)),
        init_rng_(Rng::stream(cfg.seed, "rl-init")),
        explore_rng_(Rng::stream(cfg.seed, "rl-explore")),
        update_rng_(Rng::stream(cfg.seed, "rl-update")),
        env_(make_rl_env(cfg)),
        ppo_(ppo_options(cfg), init_rng_) {}

  EpisodeOutcome run_episode(int64_t episode) override {
    EpisodeOutcome out;
    const auto t0 = Clock::now();
    const long slots = collect(training_episode_seed(cfg_.seed, episode));
    out.collect_s = seconds_since(t0);

    const auto t1 = Clock::now();
    const PpoStats st = ppo_.update(rollout_, update_rng_);
    updates_ += st.gradient_steps;
    out.update_s = seconds_since(t1);
    out.gradient_updates = st.gradient_steps;

    EpisodeRecord& rec = out.record;
    rec = record_of(env_->summary(), episode, slots);
    rec.loss_update = st.update_policy_loss;
    rec.loss_gain = st.gain_policy_loss;
    rec.updates = updates_;
    rec.wall_s = seconds_since(t0);
    return out;
  }

  std::vector<PolicyOut> policies() const override {
    return {{"update", PolicyKind::PpoUpdate, &ppo_.update_logits()}, {"gain", PolicyKind::PpoGain, &ppo_.gain_mean()}};
  }

  int64_t save_into(nn::TensorFileWriter& out) override {
    put_values(out, "on_policy.counters", {double(updates_)});
    put_rng(out, "rng.init", init_rng_);
    put_rng(out, "rng.explore", explore_rng_);
    put_rng(out, "rng.update", update_rng_);
    ppo_.save_into(out, "ppo.");
    return 0;
  }

  void load_from(const nn::TensorFileReader& in) override {
    updates_ = int64_t(get_values(in, "on_policy.counters", 1)[0]);
    get_rng(in, "rng.init", init_rng_);
    get_rng(in, "rng.explore", explore_rng_);
    get_rng(in, "rng.update", update_rng_);
    ppo_.load_from(in, "ppo.");
  }

 private:
  // One env episode into rollout_; returns the slots played.
  long collect(uint64_t seed) {
    Eigen::Vector3f su = normalise_update_obs(env_->reset(seed), scale_);
    const double reward_scale = learning_reward_scale(cfg_, *env_);
    PpoRollout& r = rollout_;
    r.clear();
    long slots = 0;
    while (true) {
      const bool warmup = env_->tx_view().warmup;
      float logp_a = 0, value_u = 0, logp_k = 0, value_g = 0;
      const int a = warmup ? 1 : ppo_.act_update(su, explore_rng_, &logp_a, &value_u);
      const Eigen::Matrix<float, 5, 1> sg = normalise_gain_obs(env_->act_update(a), scale_);
      const float k = ppo_.act_gain(sg, explore_rng_, &logp_k, &value_g);  // log π is of the raw k
      const SlotInfo info = env_->act_gain(std::clamp(double(k), -1.0, 1.0));
      ++slots;
      if (info.fault) break;
      const bool terminal = info.terminated && opt_.segment_end_is_terminal;
      if (!warmup) {
        r.su.push_back(su);
        r.a.push_back(info.a);
        r.logp_a.push_back(logp_a);
        r.value_u.push_back(value_u);
        r.r_update.push_back(float(reward_scale * info.reward_update));
        r.sg.push_back(sg);
        r.k.push_back(k);
        r.logp_k.push_back(logp_k);
        r.value_g.push_back(value_g);
        r.r_gain.push_back(float(reward_scale * info.reward_gain));
        r.done.push_back(terminal ? 1.f : 0.f);
      }
      if (info.terminated || info.truncated) {
        if (!terminal && r.size() > 0) {  // time limit: no S' observed, bootstrap with V of the last state
          r.last_value_u = r.value_u.back();
          r.last_value_g = r.value_g.back();
        }
        break;
      }
      su = normalise_update_obs(env_->update_obs(), scale_);
    }
    return slots;
  }

  const Config cfg_;
  const TrainerOptions opt_;
  const ObsScale scale_;
  Rng init_rng_, explore_rng_, update_rng_;
  std::unique_ptr<TeleopEnv> env_;
  Ppo ppo_;
  PpoRollout rollout_;
  int64_t updates_ = 0;  // gradient steps so far
};

}  // namespace

std::unique_ptr<RlLoop> make_on_policy_loop(const Config& cfg, const TrainerOptions& opt) {
  return std::make_unique<OnPolicyLoop>(cfg, opt);
}

}  // namespace isc3
