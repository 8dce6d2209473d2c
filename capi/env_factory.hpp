#pragma once
// The C ABI's side of building environments: a definition becomes a Config and the one env builder
// (agents/env_builder.hpp) that makes the envs. The builder is what an isc3 model is: immutable, it
// holds the loaded files that every env it makes shares.
#include <memory>

#include "agents/env_builder.hpp"
#include "core/config.hpp"
#include "isc3/isc3.h"

namespace isc3 {

// From a C definition: config file, then TOML text, then the def's overrides. Throws
// capi::ConfigError for configuration problems and IoError for files.
std::shared_ptr<const EnvBuilder> builder_from_def(const isc3_env_def& def);
std::shared_ptr<const EnvBuilder> builder_from_config(const Config& cfg);
// Observation and action spaces of an agent (bounds follow the config).
void fill_specs(const Config& cfg, int agent, isc3_space_spec* obs, isc3_space_spec* act);

}  // namespace isc3
