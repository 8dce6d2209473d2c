#pragma once
// The C ABI's side of building environments: a definition becomes a Config, and the one env builder
// (agents/env_builder.hpp) makes the envs, sharing its loaded files between the envs of a vector env.
#include <memory>

#include "agents/env_builder.hpp"
#include "core/config.hpp"
#include "envs/teleop_env.hpp"
#include "isc3/isc3.h"

namespace isc3 {

struct EnvSetup {
  Config cfg;
  std::shared_ptr<const EnvBuilder> builder;
};

// From a C definition: config file, then TOML text, then the def's overrides. Throws
// capi::ConfigError for configuration problems.
EnvSetup setup_from_def(const isc3_env_def& def);
EnvSetup setup_from_config(const Config& cfg);
// Env i of a setup (every env shares the setup's loaded modules and owns its mutable state).
std::unique_ptr<TeleopEnv> make_env(const EnvSetup& setup, int index);
// Observation and action spaces of an agent (bounds follow the config).
void fill_specs(const Config& cfg, int agent, isc3_space_spec* obs, isc3_space_spec* act);

}  // namespace isc3
