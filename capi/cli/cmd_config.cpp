#include <cstdio>

#include "capi/cli/commands.hpp"

namespace isc3::cli {

Config Global::load_config() const { return config_path.empty() ? Config{} : Config::from_file(config_path); }

int config_defaults() {
  std::fputs(Config{}.to_toml(true).c_str(), stdout);
  return 0;
}

int config_check(const Global& g) {
  const Config c = g.load_config();
  std::fputs(c.to_toml(false).c_str(), stdout);
  return 0;
}

}  // namespace isc3::cli
