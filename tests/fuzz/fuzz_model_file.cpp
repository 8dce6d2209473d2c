// libFuzzer target: model files (core/nn/tensor_file.hpp, the one format every model, policy and
// checkpoint uses) and the loaders on top of it (agents/policy_models.hpp, agents/semantic_models.hpp).
//
// Input: one flags byte, then the file image. Flags bit 0 rewrites the declared size (offset 16) and
// bit 1 the FNV-1a trailer to match the image, so mutations get past the integrity checks and reach
// the record parser and the loaders; with the bits clear those checks themselves are fuzzed.
// A file whose description names a policy, an SFE or an SFR model is also given to that loader.
// Any input either loads or throws isc3::Error; anything else is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>

#include "agents/policy_models.hpp"
#include "agents/semantic_models.hpp"
#include "core/config.hpp"
#include "core/error.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"

namespace {
const std::string& scratch_path() {  // the loaders read paths: one file per fuzzing process, in RAM
  static const std::string p = "/dev/shm/isc3_fuzz_model_" + std::to_string(getpid()) + ".isc3nn";
  return p;
}
void write_scratch(const std::string& bytes) {
  std::ofstream f(scratch_path(), std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t flags = data[0];
  std::string bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  if ((flags & 1) && bytes.size() >= 24) {
    const uint64_t n = bytes.size();
    std::memcpy(bytes.data() + 16, &n, 8);
  }
  if ((flags & 2) && bytes.size() >= 8) {
    const uint64_t sum = isc3::hash_name(std::string_view(bytes.data(), bytes.size() - 8));
    std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);
  }
  std::string description;
  try {
    const isc3::nn::TensorFileReader in(bytes, "fuzz.isc3nn");
    description = in.description();
    for (const std::string& name : in.names()) (void)in.has(name);
    // A shape that is not the stored one is refused with a message, never read.
    float probe[4];
    for (const std::string& name : in.names()) {
      try {
        in.read(name, 2, 2, probe);
      } catch (const isc3::Error&) {
      }
    }
  } catch (const isc3::Error&) {
    return 0;
  }
  const isc3::Config cfg;
  const auto starts = [&](const char* prefix) { return description.rfind(prefix, 0) == 0; };
  try {
    if (starts("isc3-policy update")) {
      write_scratch(bytes);
      (void)isc3::load_update_policy(scratch_path(), cfg);
    } else if (starts("isc3-policy gain")) {
      write_scratch(bytes);
      (void)isc3::load_gain_policy(scratch_path(), cfg);
    } else if (starts("isc3 sfe")) {
      write_scratch(bytes);
      (void)isc3::load_sfe(scratch_path(), cfg);
    } else if (starts("isc3 sfr")) {
      write_scratch(bytes);
      (void)isc3::load_sfr(scratch_path(), cfg);
    }
  } catch (const isc3::Error&) {
  }
  return 0;
}
