#include "capi/env_factory.hpp"

#include <cmath>
#include <cstring>

#include "agents/policy_models.hpp"
#include "agents/semantic_models.hpp"
#include "capi/capi_internal.hpp"
#include "core/signal.hpp"

namespace isc3 {

EnvSetup setup_from_config(const Config& cfg) {
  EnvSetup s;
  s.cfg = cfg;
  try {
    s.cfg.validate();
    s.source = std::make_shared<TrajectorySource>(s.cfg, s.cfg.env.trajectories);
  } catch (const IoError&) {
    throw;
  } catch (const Error& e) {
    throw capi::ConfigError(e.what());
  }
  return s;
}

EnvSetup setup_from_def(const isc3_env_def& def) {
  Config cfg;
  try {
    const bool have_path = def.config_path && *def.config_path;
    if (have_path && def.config_toml) throw Error("give config_path or config_toml, not both");
    if (have_path) cfg = Config::from_file(def.config_path);
    if (def.config_toml) cfg = Config::from_toml(def.config_toml, "config_toml");
    if (def.psnr_db != ISC3_PSNR_FROM_CONFIG) {
      if (!std::isfinite(def.psnr_db) || def.psnr_db < -20 || def.psnr_db > 120)
        throw Error("def.psnr_db = " + std::to_string(def.psnr_db) +
                    " is out of range [-20, 120] dB (ISC3_PSNR_FROM_CONFIG: use the config)");
      cfg.env.psnr_mode = "fixed";
      cfg.channel.psnr_db = def.psnr_db;
    }
    // The same names as [env] update_policy / gain_policy accept (core/config.cpp).
    auto policy = [](const char* given, const char* field, std::initializer_list<const char*> names, std::string& to) {
      if (!given) return;
      std::string list;
      for (const char* n : names) {
        if (std::strcmp(given, n) == 0) {
          to = n;
          return;
        }
        list += std::string(list.empty() ? "" : ", ") + "\"" + n + "\"";
      }
      const size_t len = strnlen(given, 64);
      throw Error(std::string("def.") + field + " = \"" + std::string(given, len) + (len == 64 ? "...\"" : "\"") +
                  " is not one of " + list);
    };
    policy(def.update_policy, "update_policy", {"external", "always", "every_s", "model"}, cfg.env.update_policy);
    policy(def.gain_policy, "gain_policy", {"external", "fixed", "model"}, cfg.env.gain_policy);
    if (def.episode_slots < 0 || def.episode_slots > 100000000)
      throw Error("def.episode_slots = " + std::to_string(def.episode_slots) + " is out of range [0, 1e8]");
    if (def.episode_slots > 0) cfg.episode.length_slots = def.episode_slots;
  } catch (const capi::ConfigError&) {
    throw;
  } catch (const IoError&) {
    throw;
  } catch (const Error& e) {
    throw capi::ConfigError(e.what());
  }
  return setup_from_config(cfg);
}

std::unique_ptr<TeleopEnv> make_env(const EnvSetup& setup, int) {
  auto env = std::make_unique<TeleopEnv>(setup.cfg, setup.source);
  const EnvConfig& ec = setup.cfg.env;
  // Model files named in [env]: a missing or bad file is a configuration error naming the key.
  auto need_file = [](const std::string& key, const std::string& path) {
    if (path.empty()) throw capi::ConfigError(key + " must name a model file when the policy is \"model\"");
  };
  try {
    if (!ec.sfe_model.empty()) env->set_extractor(load_sfe(ec.sfe_model, setup.cfg));
    if (!ec.sfr_model.empty()) env->set_reconstructor(load_sfr(ec.sfr_model, setup.cfg));
    if (ec.update_policy == "model") {
      need_file("env.update_model", ec.update_model);
      env->set_update_policy(load_update_policy(ec.update_model, setup.cfg));
    }
    if (ec.gain_policy == "model") {
      need_file("env.gain_model", ec.gain_model);
      env->set_gain_policy(load_gain_policy(ec.gain_model, setup.cfg));
    }
  } catch (const capi::ConfigError&) {
    throw;
  } catch (const IoError&) {
    throw;
  } catch (const Error& e) {
    throw capi::ConfigError(e.what());
  }
  return env;
}

namespace {
void set_space(isc3_space_spec* s, const char* name, isc3_dtype dtype, int discrete, int64_t n, int64_t dim,
               const double* lo, const double* hi) {
  std::memset(s, 0, sizeof *s);
  s->struct_size = sizeof *s;
  std::strncpy(s->name, name, sizeof s->name - 1);
  s->dtype = dtype;
  s->discrete = discrete;
  s->n = n;
  s->ndim = 1;
  s->shape[0] = dim;
  for (int64_t j = 0; j < dim; ++j) {
    s->low[j] = lo[j];
    s->high[j] = hi[j];
  }
}
}  // namespace

void fill_specs(const Config& cfg, int agent, isc3_space_spec* obs, isc3_space_spec* act) {
  const double inf = HUGE_VAL;  // +INFINITY: unbounded
  const double range_sq = panda_range_sq_mm2(cfg.spaces);
  const double s2_hi = sigma2_from_psnr(-20.0, range_sq);  // the lowest PSNR the config accepts
  if (agent == ISC3_AGENT_UPDATE) {
    const double tau_hi = double(cfg.episode.length_slots);  // tau never exceeds the episode
    const double lo[3] = {-inf, 0.0, 0.0}, hi[3] = {inf, tau_hi, s2_hi};
    if (obs) set_space(obs, "update.observation", ISC3_FLOAT32, 0, 0, 3, lo, hi);
    const double alo[1] = {0}, ahi[1] = {1};
    if (act) set_space(act, "update.action", ISC3_INT32, 1, 2, 1, alo, ahi);
  } else {
    const double lo[5] = {-inf, -inf, -inf, 0.0, 0.0}, hi[5] = {inf, inf, inf, 1.0, s2_hi};
    if (obs) set_space(obs, "gain.observation", ISC3_FLOAT32, 0, 0, 5, lo, hi);
    const double alo[1] = {-1}, ahi[1] = {1};
    if (act) set_space(act, "gain.action", ISC3_FLOAT32, 0, 0, 1, alo, ahi);
  }
}

}  // namespace isc3
