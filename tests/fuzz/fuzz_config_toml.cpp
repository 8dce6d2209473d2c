// libFuzzer target: the TOML configuration (core/config.hpp, Config::from_toml).
// Any text either gives a Config that passes validate() and survives a round trip through
// to_toml() unchanged, or throws isc3::Error with a message. Anything else is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "core/config.hpp"
#include "core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  isc3::Config cfg;
  try {
    cfg = isc3::Config::from_toml(text, "fuzz.toml");
  } catch (const isc3::Error& e) {
    if (std::string_view(e.what()).empty()) {
      std::fprintf(stderr, "fuzz_config_toml: an Error without a message\n");
      std::abort();
    }
    return 0;
  }
  // An accepted config is a valid one, and what it writes reads back to the same config.
  const std::string once = cfg.to_toml(false);
  std::string twice;
  try {
    cfg.validate();
    twice = isc3::Config::from_toml(once, "fuzz-roundtrip.toml").to_toml(false);
  } catch (const isc3::Error& e) {
    std::fprintf(stderr, "fuzz_config_toml: accepted config does not survive a round trip: %s\n%s\n", e.what(),
                 once.c_str());
    std::abort();
  }
  if (once != twice) {
    std::fprintf(stderr, "fuzz_config_toml: round trip changed the config:\n%s\n---\n%s\n", once.c_str(), twice.c_str());
    std::abort();
  }
  return 0;
}
