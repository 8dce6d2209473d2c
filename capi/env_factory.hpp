#pragma once
// Builds teleoperation environments from a configuration: the trajectory source (shared between
// the envs of a vector env), the plant, and the semantic modules and policies named in [env]
// (model files are loaded through agents/). Used by the C ABI and the CLI.
#include <memory>

#include "core/config.hpp"
#include "envs/teleop_env.hpp"
#include "isc3/isc3.h"

namespace isc3 {

struct EnvSetup {
  Config cfg;
  std::shared_ptr<const TrajectorySource> source;
};

// From a C definition: config file, then TOML text, then the def's overrides. Throws
// capi::ConfigError for configuration problems.
EnvSetup setup_from_def(const isc3_env_def& def);
EnvSetup setup_from_config(const Config& cfg);
// Env i of a setup (i only matters for vector envs; each env owns its modules).
std::unique_ptr<TeleopEnv> make_env(const EnvSetup& setup, int index);
// Observation and action spaces of an agent (bounds follow the config).
void fill_specs(const Config& cfg, int agent, isc3_space_spec* obs, isc3_space_spec* act);

}  // namespace isc3
