#pragma once
// The one place a teleoperation environment is assembled (docs/architecture.md). The C ABI, the
// trainers, the evaluation harness and the CLI all build their envs here:
//
//   auto b = isc3::EnvBuilder::from_config(cfg);                      // what [env] names (C ABI)
//   auto b = isc3::EnvBuilder::for_training(cfg);                     // both agents external
//   auto b = isc3::EnvBuilder::for_scheme("hr-madrl", cfg, models);   // a scheme (agents/schemes.hpp)
//   std::unique_ptr<isc3::TeleopEnv> env = b.make();                  // as many as needed
//
// A builder validates the config and reads every file once: the trajectory source (env.trajectories)
// and the learned modules. Learned weights are immutable and shared by every env it makes (the
// model/data split of MuJoCo); each env owns only its mutable state: plant, channel, recurrent
// states and activations. make() is const and may be called from several threads at once.
//
// Which files: env.sfe_model / env.sfr_model, when set, name the SFE and the SFR wherever an env uses
// a learned SFE or SFR; otherwise a scheme takes sfe_mine.isc3nn / sfr_lstm.isc3nn from its models
// directory. A scheme's policies (and SCPC's or SemCCC's model) always come from its models directory.
// from_config loads env.update_model / env.gain_model when env.update_policy / env.gain_policy is
// "model"; the other policy names are the env's built-ins (envs/teleop_env.hpp).
#include <memory>
#include <string>

#include "core/config.hpp"
#include "envs/teleop_env.hpp"

namespace isc3 {

// Prototypes cloned into each env. A null member leaves the env's own: the built-in policy that
// [env] names (or an external agent), the selector with hold at the Rx, the distance SFE.
struct EnvModules {
  std::shared_ptr<const UpdatePolicy> update;
  std::shared_ptr<const GainPolicy> gain;
  std::shared_ptr<const Receiver> rx;
  std::shared_ptr<const FeatureExtractor> sfe;
};

class EnvBuilder {
 public:
  // Throw isc3::Error (a scheme's missing files: SchemeUnavailable) naming the key or file.
  static EnvBuilder from_config(const Config& cfg);
  static EnvBuilder for_training(const Config& cfg);
  static EnvBuilder for_scheme(const std::string& spec, const Config& cfg, const std::string& models_dir = "");

  std::unique_ptr<TeleopEnv> make() const;

  const Config& config() const { return cfg_; }        // the env's config (a scheme may turn on feed-forward)
  const std::string& name() const { return name_; }    // the scheme as requested, or "config" / "training"
  const std::string& modules() const { return description_; }  // files and parameters in use
  bool noise_free() const { return noise_free_; }      // the channel adds no noise (the row keeps its PSNR)
  // The PSNR to reset an episode with for a requested one: a noise-free scheme's channel runs at
  // 300 dB (σ_c ≈ 1e-12 mm; the sensing noise stays), every other scheme's at the requested PSNR.
  double episode_psnr_db(double requested_db) const { return noise_free_ ? 300.0 : requested_db; }
  const std::shared_ptr<const TrajectorySource>& source() const { return source_; }

 private:
  EnvBuilder(Config cfg, std::string name, EnvModules modules, std::string description, bool noise_free);

  Config cfg_;
  std::string name_;
  EnvModules modules_;
  std::string description_;
  bool noise_free_ = false;
  std::shared_ptr<const TrajectorySource> source_;
};

}  // namespace isc3
