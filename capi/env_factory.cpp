#include "capi/env_factory.hpp"

#include <cmath>
#include <cstring>

#include "capi/capi_internal.hpp"
#include "envs/spaces.hpp"

namespace isc3 {

std::shared_ptr<const EnvBuilder> builder_from_config(const Config& cfg) {
  try {
    return std::make_shared<const EnvBuilder>(EnvBuilder::from_config(cfg));
  } catch (const IoError&) {
    throw;
  } catch (const Error& e) {
    throw capi::ConfigError(e.what());
  }
}

std::shared_ptr<const EnvBuilder> builder_from_def(const isc3_env_def& def) {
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
  return builder_from_config(cfg);
}

namespace {
void copy_space(const Space& from, isc3_space_spec* s) {
  std::memset(s, 0, sizeof *s);
  s->struct_size = sizeof *s;
  std::strncpy(s->name, from.name.c_str(), sizeof s->name - 1);
  s->dtype = from.discrete ? ISC3_INT32 : ISC3_FLOAT32;
  s->discrete = from.discrete ? 1 : 0;
  s->n = from.n;
  s->ndim = 1;
  s->shape[0] = from.dim();
  for (int j = 0; j < from.dim(); ++j) {
    s->low[j] = from.low[size_t(j)];
    s->high[j] = from.high[size_t(j)];
  }
}
}  // namespace

void fill_specs(const Config& cfg, int agent, isc3_space_spec* obs, isc3_space_spec* act) {
  const AgentSpaces s = agent_spaces(cfg, agent == ISC3_AGENT_UPDATE ? AgentId::Update : AgentId::Gain);
  if (obs) copy_space(s.observation, obs);
  if (act) copy_space(s.action, act);
}

}  // namespace isc3
