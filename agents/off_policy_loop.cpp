// The off-policy loop of paper Algorithm 3: T by D3QN (or always sending, Case 3), F by TD3, SAC
// (Case 6) or the fixed gain (Case 5), one joint replay buffer for both agents.
//
//   1      for each episode:
//   2        δ_a² ← η_a δ_a²; reset the env (seed from (seed, episode), PSNR in the training range)
//   3-17     per slot: a_i = 1 in warm-up, else ε-greedy (exploring with a ~ B(p_a)); k_i = clip(μ(s_i)
//            + N(0, δ_a²)); store (S, A, R, S', d_o) when S' is complete
//   18-25    N_u updates: sample B; D3QN step; TD3 (or SAC) critic step; when j mod τ_d = 0 TD3's
//            actor and targets; D3QN's target when j mod d3qn_target_every = 0 (line 23 moves it
//            with TD3's: the default d3qn_target_every = τ_d = 3)
//   26       ε ← max(ε − ε_d, ε_min)
// With the rate knob ([agents] target_dc, agents/send_cost.hpp) each sampled batch's update rewards pay
// the current cost per send, and each episode ends with a dual step on that cost: from the duty cycle
// of the episode's greedy choices, or, with target_dc_greedy_every = k, only after every k-th episode,
// which T plays without exploring (its duty cycle then is the one an evaluation measures).
// With [agents] send_temperature = T > 0, T's own choices (not exploration's) are the soft send of
// agents/soft_send.hpp, σ(ΔQ / T) by error diffusion, and its policy file carries T.
// With [agents] gain_hold = N > 1, F decides in every N-th slot and holds k (agents/gain_hold.hpp); its
// learner samples the decisions' macro steps from a buffer of their own, and its policy file carries N.
// Then Case 3, which has no D3QN, keeps no joint buffer at all: nothing would learn from it.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "agents/d3qn.hpp"
#include "agents/gain_hold.hpp"
#include "agents/replay_buffer.hpp"
#include "agents/resumable_run.hpp"
#include "agents/rl_loop.hpp"
#include "agents/sac.hpp"
#include "agents/send_cost.hpp"
#include "agents/soft_send.hpp"
#include "agents/td3.hpp"
#include "core/rng.hpp"
#include "core/signal.hpp"

namespace isc3 {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

class OffPolicyLoop final : public RlLoop {
 public:
  OffPolicyLoop(const Config& cfg, const TrainerOptions& opt)
      : cfg_(cfg),
        a_(cfg_.agents),
        opt_(opt),
        scale_(obs_scale_of(cfg)),
        features_(update_features_of(cfg)),
        replay_(cfg.agents.replay, update_feature_dim(features_)),
        init_rng_(Rng::stream(cfg.seed, "rl-init")),
        explore_rng_(Rng::stream(cfg.seed, "rl-explore")),
        sample_rng_(Rng::stream(cfg.seed, "rl-replay")),
        update_rng_(Rng::stream(cfg.seed, "rl-update")),
        env_(make_rl_env(cfg)),
        soft_send_(a_.send_temperature),
        hold_(int(a_.gain_hold), a_.gamma),
        eps_(a_.eps_start),
        noise_var_(a_.td3_expl_var) {
    if (opt.scheme != Scheme::Case3) d3qn_.emplace(d3qn_options(cfg, opt.huber_td), init_rng_);
    if (opt.scheme == Scheme::HrMadrl || opt.scheme == Scheme::Case3) td3_.emplace(td3_options(cfg), init_rng_);
    if (opt.scheme == Scheme::Case6) sac_.emplace(sac_options(cfg), init_rng_);
    if (hold_.slots() > 1) gain_replay_.emplace(cfg.agents.replay);  // the trainer admits it only with TD3 or SAC
    if (a_.target_dc > 0) {  // the trainer admits it only with a D3QN update agent
      send_cost_.emplace(a_.target_dc, a_.target_dc_step, cfg.channel.train_psnr_lo_db, cfg.channel.train_psnr_hi_db,
                         int(a_.target_dc_knots), panda_range_sq_mm2(cfg.spaces),
                         a_.target_dc_mode == "set" ? SendCost::Kind::SetPoint : SendCost::Kind::Cap);
    }
  }

  EpisodeOutcome run_episode(int64_t episode) override {
    EpisodeOutcome out;
    const auto t0 = Clock::now();
    const int64_t k = a_.target_dc_greedy_every;
    greedy_episode_ = send_cost_ && k > 0 && episode % k == k - 1;
    const double eps = greedy_episode_ ? 0.0 : eps_;
    noise_var_ *= a_.td3_expl_decay;  // line 2: δ_a² ← η_a δ_a² at each episode start
    const long slots = collect(training_episode_seed(cfg_.seed, episode));
    out.collect_s = seconds_since(t0);
    if (send_cost_ && (k == 0 || greedy_episode_)) {  // the dual step
      const double dc = greedy_episode_ ? env_->summary().dc
                                        : greedy_duty_cycle(slots, counts_.warmup, counts_.greedy, counts_.greedy_sends);
      if (dc >= 0) send_cost_->observe(send_cost_->psnr_of_feature(counts_.sigma2_feature), dc);
    }

    const auto t1 = Clock::now();
    double loss_u = 0, loss_g = 0;
    const int n_u = update(&loss_u, &loss_g);
    updates_ += n_u;
    out.update_s = seconds_since(t1);
    out.gradient_updates = n_u;
    eps_ = std::max(eps_ - a_.eps_decay, a_.eps_min);  // line 26

    EpisodeRecord& rec = out.record;
    rec = record_of(env_->summary(), episode, slots);
    rec.eps = eps;
    rec.noise_var = td3_ ? noise_var_ : 0.0;
    rec.loss_update = loss_u;
    rec.loss_gain = loss_g;
    rec.updates = updates_;
    rec.send_cost = send_cost_ ? send_cost_->at_feature(counts_.sigma2_feature) : 0.0;
    rec.wall_s = seconds_since(t0);
    return out;
  }

  std::vector<PolicyOut> policies() const override {
    std::vector<PolicyOut> p;
    if (d3qn_) p.push_back({"update", PolicyKind::D3qnUpdate, &d3qn_->online(), soft_send_.temperature()});
    if (td3_) p.push_back({"gain", PolicyKind::Td3Gain, &td3_->actor(), 0, hold_.slots()});
    if (sac_) p.push_back({"gain", PolicyKind::SacGain, &sac_->actor(), 0, hold_.slots()});
    return p;
  }

  int64_t save_into(nn::TensorFileWriter& out) override {
    put_values(out, "off_policy.schedule", {eps_, noise_var_, double(updates_)});
    put_rng(out, "rng.init", init_rng_);
    put_rng(out, "rng.explore", explore_rng_);
    put_rng(out, "rng.replay", sample_rng_);
    put_rng(out, "rng.update", update_rng_);
    if (d3qn_) d3qn_->save_into(out, "d3qn.");
    if (td3_) td3_->save_into(out, "td3.");
    if (sac_) sac_->save_into(out, "sac.");
    if (send_cost_) put_values(out, "off_policy.send_cost", send_cost_->costs());
    int64_t bytes = joint_replay_used() ? replay_.save_into(out, replay_log_path(opt_), "replay.") : 0;
    if (gain_replay_) bytes += gain_replay_->save_into(out, gain_replay_log_path(opt_), "gain_replay.");
    return bytes;
  }

  void load_from(const nn::TensorFileReader& in) override {
    const std::vector<double> s = get_values(in, "off_policy.schedule", 3);
    eps_ = s[0];
    noise_var_ = s[1];
    updates_ = int64_t(s[2]);
    get_rng(in, "rng.init", init_rng_);
    get_rng(in, "rng.explore", explore_rng_);
    get_rng(in, "rng.replay", sample_rng_);
    get_rng(in, "rng.update", update_rng_);
    if (d3qn_) d3qn_->load_from(in, "d3qn.");
    if (td3_) td3_->load_from(in, "td3.");
    if (sac_) sac_->load_from(in, "sac.");
    if (send_cost_) send_cost_->set_costs(get_values(in, "off_policy.send_cost", int(a_.target_dc_knots)));
    if (joint_replay_used()) replay_.load_from(in, replay_log_path(opt_), "replay.");
    if (gain_replay_) gain_replay_->load_from(in, gain_replay_log_path(opt_), "gain_replay.");
  }

 private:
  // The joint buffer feeds D3QN, and F unless F has the macro steps' buffer of gain_hold.
  bool joint_replay_used() const { return d3qn_ || !gain_replay_; }

  // Lines 4-13: a_i = 1 in warm-up (and always in Case 3); otherwise ε-greedy exploring a ~ B(p_a).
  // counts_ tallies the warm-up slots and the greedy choices (for the send cost's duty cycle).
  int choose_update(const UpdateObsF& su, bool warmup) {
    if (warmup || !d3qn_) {
      counts_.warmup += warmup;
      return 1;
    }
    if (!greedy_episode_ && explore_rng_.bernoulli(eps_)) return explore_rng_.bernoulli(a_.p_a) ? 1 : 0;
    const int a = soft_send_.decide(d3qn_->q_gap(su));
    ++counts_.greedy;
    counts_.greedy_sends += a;
    return a;
  }

  // F's action k_i in [-1, 1] (part of A in line 15): TD3 with Gaussian exploration noise of variance
  // δ_a², SAC sampled, Case 5 the fixed gain (or the gain schedule).
  double choose_gain(const Eigen::Matrix<float, 5, 1>& sg, const GainObs& obs) {
    if (td3_) return std::clamp(double(td3_->act(sg)) + std::sqrt(noise_var_) * explore_rng_.normal(), -1.0, 1.0);
    if (sac_) return sac_->act_sample(sg, explore_rng_);
    return fixed_gain_.act(obs);
  }

  // F's action in a slot: a new one in every slot, or with gain_hold in every N-th slot, where the
  // decision before it closes into the gain buffer, and the held one in between.
  double gain_action(const GainObsF& sg, const GainObs& obs) {
    if (!gain_replay_) return choose_gain(sg, obs);
    if (hold_.due())
      if (std::optional<Transition> t = hold_.decide(sg, float(choose_gain(sg, obs)))) gain_replay_->add(*t);
    return double(hold_.action());
  }

  // One env episode into the replay buffer; returns the slots played. A transition is stored when
  // its S' = (ŝ_{i+1}, s_{i+1}) is complete, i.e. after the next slot's update phase. The segment's
  // end is a time limit (the last slot, without S', is dropped) unless segment_end_is_terminal
  // (stored with d_o = 1); a physics fault drops the slot.
  long collect(uint64_t seed) {
    UpdateObsF su = normalise_update_obs(env_->reset(seed), env_->tx_view(), scale_, features_);
    counts_ = {.sigma2_feature = su[2]};
    soft_send_.reset();
    hold_.reset();
    const double reward_scale = learning_reward_scale(cfg_, *env_);
    const bool joint = joint_replay_used();
    std::optional<Transition> pending;
    long slots = 0;
    while (true) {
      const int a = choose_update(su, env_->tx_view().warmup);
      const GainObs& obs_g = env_->act_update(a);
      const Eigen::Matrix<float, 5, 1> sg = normalise_gain_obs(obs_g, scale_);
      if (pending) {
        pending->sg_next = sg;
        if (joint) replay_.add(*pending);
        pending.reset();
      }
      const double k = gain_action(sg, obs_g);
      const SlotInfo info = env_->act_gain(k);
      ++slots;
      if (info.fault) break;
      if (gain_replay_) hold_.add(reward_scale * info.reward_gain);
      Transition t;
      t.su = su;
      t.sg = sg;
      t.a = info.a;
      t.k = float(k);
      t.r_update = float(reward_scale * info.reward_update);
      t.r_gain = float(reward_scale * info.reward_gain);
      if (info.terminated || info.truncated) {
        if (info.terminated && opt_.segment_end_is_terminal) {
          t.done = true;
          if (joint) replay_.add(t);
          if (gain_replay_)
            if (std::optional<Transition> g = hold_.terminal()) gain_replay_->add(*g);
        }
        break;
      }
      su = normalise_update_obs(env_->update_obs(), env_->tx_view(), scale_, features_);
      t.su_next = su;
      pending = t;
    }
    return slots;
  }

  // Lines 18-25: N_u updates once a buffer that a learner samples holds one batch; returns their count
  // and mean losses.
  int update(double* loss_u, double* loss_g) {
    const bool joint = joint_replay_used();
    if ((joint ? replay_.size() : gain_replay_->size()) < a_.batch) return 0;
    const int n_u = int(a_.updates_per_episode);
    for (int j = 1; j <= n_u; ++j) {
      if (joint) replay_.sample(int(a_.batch), sample_rng_, batch_);
      if (send_cost_) send_cost_->penalise(batch_);
      if (d3qn_) {
        *loss_u += d3qn_->update(batch_);
        if (Td3::delayed_update_due(j, int(a_.d3qn_target_every))) d3qn_->update_target();
      }
      const Batch* gain_batch = &batch_;  // F learns from the joint batch, or from its own with gain_hold
      if (gain_replay_) {
        gain_batch = nullptr;
        if (gain_replay_->size() >= a_.batch) {
          gain_replay_->sample(int(a_.batch), sample_rng_, gain_batch_);
          gain_batch = &gain_batch_;
        }
      }
      if (td3_ && gain_batch) *loss_g += td3_->update(*gain_batch, j, update_rng_).critic_loss;
      if (sac_ && gain_batch) *loss_g += sac_->update(*gain_batch, update_rng_).critic_loss;
    }
    if (n_u > 0) {
      *loss_u /= n_u;
      *loss_g /= n_u;
    }
    return n_u;
  }

  const Config cfg_;
  const AgentsConfig& a_;
  const TrainerOptions opt_;
  const ObsScale scale_;
  const UpdateFeatures features_;
  ReplayBuffer replay_;  // the joint transitions (unused, and empty, when joint_replay_used() is false)
  Rng init_rng_, explore_rng_, sample_rng_, update_rng_;
  std::unique_ptr<TeleopEnv> env_;
  std::optional<D3qn> d3qn_;
  std::optional<Td3> td3_;
  FixedGain fixed_gain_ = fixed_gain_of(cfg_);
  std::optional<Sac> sac_;
  std::optional<SendCost> send_cost_;  // the rate knob, when [agents] target_dc > 0
  SoftSend soft_send_;                 // T's own choices: argmax Q, or the soft send ([agents] send_temperature)
  GainHold hold_;                      // F's decision every gain_hold slots
  std::optional<ReplayBuffer> gain_replay_;  // F's macro steps, when gain_hold > 1
  bool greedy_episode_ = false;        // this episode T does not explore (target_dc_greedy_every)
  struct EpisodeCounts {
    double sigma2_feature = 0;  // the episode's normalised σ²
    long warmup = 0, greedy = 0, greedy_sends = 0;
  } counts_;
  double eps_, noise_var_;   // ε and δ_a² of the next episode
  int64_t updates_ = 0;      // gradient updates so far
  Batch batch_, gain_batch_;
};

}  // namespace

std::unique_ptr<RlLoop> make_off_policy_loop(const Config& cfg, const TrainerOptions& opt) {
  return std::make_unique<OffPolicyLoop>(cfg, opt);
}

}  // namespace isc3
