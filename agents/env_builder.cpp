#include "agents/env_builder.hpp"

#include "agents/policy_models.hpp"
#include "agents/schemes.hpp"
#include "agents/semantic_models.hpp"
#include "core/error.hpp"

namespace isc3 {

EnvBuilder::EnvBuilder(Config cfg, std::string name, EnvModules modules, std::string description, bool noise_free)
    : cfg_(std::move(cfg)),
      name_(std::move(name)),
      modules_(std::move(modules)),
      description_(std::move(description)),
      noise_free_(noise_free) {
  cfg_.validate();
  source_ = std::make_shared<const TrajectorySource>(cfg_, cfg_.env.trajectories);
}

namespace {

// The SFE and SFR that [env] names (empty keys: the env's fallbacks).
void add_semantic_modules(const Config& cfg, EnvModules& m, std::string& description) {
  const EnvConfig& ec = cfg.env;
  if (!ec.sfe_model.empty()) {
    m.sfe = load_sfe(ec.sfe_model, cfg);
    description += " SFE=" + ec.sfe_model;
  }
  if (!ec.sfr_model.empty()) {
    m.rx = std::make_shared<const SelectorReceiver>(load_sfr(ec.sfr_model, cfg));
    description += " SFR=" + ec.sfr_model;
  }
}

std::string trimmed(const std::string& s) { return s.empty() ? s : s.substr(1); }

}  // namespace

EnvBuilder EnvBuilder::from_config(const Config& cfg) {
  cfg.validate();
  EnvModules m;
  std::string d;
  add_semantic_modules(cfg, m, d);
  const EnvConfig& ec = cfg.env;
  if (ec.update_policy == "model") {
    if (ec.update_model.empty()) throw Error("env.update_model must name a model file when env.update_policy is \"model\"");
    m.update = load_update_policy(ec.update_model, cfg);
    d += " T=" + ec.update_model;
  }
  if (ec.gain_policy == "model") {
    if (ec.gain_model.empty()) throw Error("env.gain_model must name a model file when env.gain_policy is \"model\"");
    m.gain = load_gain_policy(ec.gain_model, cfg);
    d += " F=" + ec.gain_model;
  }
  return EnvBuilder(cfg, "config", std::move(m), trimmed(d), false);
}

EnvBuilder EnvBuilder::for_training(const Config& cfg) {
  Config c = cfg;
  c.env.update_policy = "external";
  c.env.gain_policy = "external";
  c.validate();
  EnvModules m;
  std::string d;
  add_semantic_modules(c, m, d);
  return EnvBuilder(std::move(c), "training", std::move(m), trimmed(d), false);
}

EnvBuilder EnvBuilder::for_scheme(const std::string& spec, const Config& cfg, const std::string& models_dir) {
  cfg.validate();
  SchemeBuild s = build_scheme(spec, cfg, models_dir);
  return EnvBuilder(std::move(s.cfg), spec, std::move(s.modules), std::move(s.description), s.noise_free);
}

std::unique_ptr<TeleopEnv> EnvBuilder::make() const {
  auto env = std::make_unique<TeleopEnv>(cfg_, source_);
  if (modules_.update) env->set_update_policy(modules_.update->clone());
  if (modules_.gain) env->set_gain_policy(modules_.gain->clone());
  if (modules_.rx) env->set_receiver(modules_.rx->clone());
  if (modules_.sfe) env->set_extractor(modules_.sfe->clone());
  return env;
}

}  // namespace isc3
