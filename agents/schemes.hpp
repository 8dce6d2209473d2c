#pragma once
// Every scheme of docs/spec.md §7 by name: what the Tx, the Rx and the controller of the environment are.
// `isc3 eval --schemes case1,kalman,...` and the sweep build schemes only through here.
//
// A name may carry parameters: "deadband_hold:k=0.05,thr=1", "case2:s=6", "kalman:accel=0.2".
// Learned schemes load their files from a models directory (default assets/models/; env.sfe_model and
// env.sfr_model, when set, name the SFE and SFR instead):
//   sfe_mine.isc3nn, sfr_lstm.isc3nn                       (the SI engineers' SFE and SFR)
//   <case>_update.isc3nn, <case>_gain.isc3nn               (HR-MADRL trainer; case = hr-madrl, case3, ...)
//     also looked up as <case>/<case>_update.isc3nn
//   scpc.json, semccc.json                                 (agents/scpc.hpp, agents/semccc.hpp)
// When a file is missing, building the scheme throws SchemeUnavailable saying which file.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/error.hpp"
#include "agents/env_builder.hpp"
#include "envs/teleop_env.hpp"

namespace isc3 {

class SchemeUnavailable : public Error {
 public:
  using Error::Error;
};

struct SchemeInfo {
  std::string name;          // base name
  std::string family;        // "paper", "reference", "bound"
  bool learned = false;      // needs model files
  std::string params;        // "k=0.03 thr=0.5" (defaults)
  std::string description;
};
const std::vector<SchemeInfo>& scheme_catalog();
// Every scheme of the catalogue with its default parameters (Case 2 expanded into S = 2, 3, 4).
std::vector<std::string> all_scheme_names();

// What a scheme puts into an env; agents/env_builder.hpp turns it into environments.
struct SchemeBuild {
  std::string name;                 // as requested (with parameters)
  Config cfg;                       // the env's configuration for this scheme (e.g. feed-forward on)
  bool noise_free = false;          // run the channel without noise (the row keeps the grid's PSNR)
  EnvModules modules;               // both policies always set; rx / sfe null: the env's defaults
  std::string description;          // human-readable (files used, parameters)
};

// Splits "base:k=v,k2=v2" into the base and its parameters; throws isc3::Error on bad syntax.
std::string parse_scheme_spec(const std::string& spec, std::map<std::string, double>* params);

// Builds a scheme (use EnvBuilder::for_scheme to get environments). Throws SchemeUnavailable when
// model files are missing, isc3::Error for unknown names or parameters (the message lists the known
// ones). env.sfe_model / env.sfr_model, when set, replace the models dir's SFE / SFR.
SchemeBuild build_scheme(const std::string& spec, const Config& cfg, const std::string& models_dir);

// The default models directory: assets_dir()/models.
std::string default_models_dir();

}  // namespace isc3
