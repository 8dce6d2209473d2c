#include "agents/schemes.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <sstream>

#include <toml++/toml.h>

#include "agents/baselines_classic.hpp"
#include "agents/classic_frontier.hpp"
#include "agents/policy_models.hpp"
#include "agents/scpc.hpp"
#include "agents/semantic_models.hpp"
#include "agents/semccc.hpp"
#include "core/fsutil.hpp"

namespace isc3 {

namespace fs = std::filesystem;

const std::vector<SchemeInfo>& scheme_catalog() {
  static const std::vector<SchemeInfo> c = {
      {"case1", "paper", false, "", "send every sample, fixed gain (Case 1)"},
      {"case2", "paper", false, "s=2", "send every S samples, the Rx holds, fixed gain (Case 2)"},
      {"case3", "paper", true, "", "send every sample, gain by TD3 (Case 3)"},
      {"case4", "paper", true, "", "proposed without SFR: the Rx holds the last value (Case 4)"},
      {"case5", "paper", true, "", "proposed without F: fixed gain, T by D3QN (Case 5)"},
      {"case6", "paper", true, "", "HR-MADRL with F trained by SAC (Case 6)"},
      {"case7", "paper", true, "", "T and F trained by PPO (Case 7)"},
      {"hr-madrl", "paper", true, "", "the proposed method: SFE, T by D3QN, SFR, F by TD3"},
      {"hr-madrl_ff", "reference", true, "", "the proposed method with the Rx velocity fed forward"},
      {"scpc", "paper", true, "", "SCPC after Meng et al. 2023: learned interval S and horizon H"},
      {"semccc", "paper", true, "thr=2 h=40", "SemCCC after Girgis et al. 2024: Koopman autoencoder predictor, mirrored trigger"},
      {"every_s_sfr", "reference", true, "s=4", "send every S samples (or rate=R of the slots), the Rx's SFR fills in, fixed gain (the SFR alone)"},
      {"skip_error", "reference", true, "thr=5", "Tx runs a copy of the Rx's SFR (noise-free; with [feedback] restarted from the fed-back state; oracle=1: the Rx's own), sends when the error it expects if it skips exceeds thr mm"},
      {"deadband_hold", "reference", false, "k=0.02 thr=0.5", "perceptual deadband (Weber fraction k), the Rx holds"},
      {"deadband_pred", "reference", false, "k=0.02 thr=0.5 h=20", "perceptual deadband with linear prediction at both ends"},
      {"send_on_delta", "reference", false, "delta=3", "send when the position moved by more than delta mm, the Rx holds"},
      {"kalman", "reference", false, "accel=0.1 s=1", "every S-th sample (or rate=R of the slots), constant-velocity Kalman filter at the Rx"},
      {"kalman_event", "reference", false, "thr=3 accel=0.1", "Kalman filter at the Rx; the Tx sends when its copy of the Rx is off by thr mm (as skip_error)"},
      {"kalman_ff", "reference", false, "accel=0.1 s=1", "kalman with its velocity fed forward in the controller"},
      {"mirror", "reference", false, "thr=3 h=20", "Tx mirrors the Rx's linear predictor, sends when off by thr mm"},
      {"noise_free", "bound", false, "", "every sample over a noise-free channel, fixed gain (the bound)"},
      {"hr-madrl-dc15", "shipped", true, "", "HR-MADRL at the rate point DC 0.15, chosen on val/ (assets/models/hr-madrl-dc15.md)"},
      {"hr-madrl-dc30", "shipped", true, "", "HR-MADRL at the rate point DC 0.3, chosen on val/ (assets/models/hr-madrl-dc30.md)"},
      {"hr-madrl-dc50", "shipped", true, "", "HR-MADRL at the rate point DC 0.5, chosen on val/ (assets/models/hr-madrl-dc50.md)"},
      {"classic-dc15", "classic", true, "", "the best fixed design at DC 0.15 over the one-way link, chosen on val/ (docs/classic.md)"},
      {"classic-dc30", "classic", true, "", "the best fixed design at DC 0.3 over the one-way link, chosen on val/ (docs/classic.md)"},
      {"classic-dc50", "classic", true, "", "the best fixed design at DC 0.5 over the one-way link, chosen on val/ (docs/classic.md)"},
      {"classic-dc100", "classic", true, "", "the best fixed design sending every sample, chosen on val/ (docs/classic.md)"},
      {"classic-fb-dc15", "classic", true, "", "the best fixed design at DC 0.15 with the feedback link, chosen on val/ (docs/classic.md)"},
      {"classic-fb-dc30", "classic", true, "", "the best fixed design at DC 0.3 with the feedback link, chosen on val/ (docs/classic.md)"},
      {"classic-fb-dc50", "classic", true, "", "the best fixed design at DC 0.5 with the feedback link, chosen on val/ (docs/classic.md)"},
  };
  return c;
}

std::vector<std::string> all_scheme_names() {
  std::vector<std::string> n;
  for (const auto& s : scheme_catalog()) {
    if (s.name == "case2") {
      for (int S : {2, 3, 4}) n.push_back("case2:s=" + std::to_string(S));
    } else {
      n.push_back(s.name);
    }
  }
  return n;
}

std::string default_models_dir() { return assets_dir() + "/models"; }

std::string parse_scheme_spec(const std::string& spec, std::map<std::string, double>* params) {
  const auto colon = spec.find(':');
  const std::string base = spec.substr(0, colon);
  if (base.empty()) throw Error("scheme \"" + spec + "\": empty name");
  if (colon == std::string::npos) return base;
  std::stringstream ss(spec.substr(colon + 1));
  std::string kv;
  while (std::getline(ss, kv, ',')) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == kv.size())
      throw Error("scheme \"" + spec + "\": parameter \"" + kv + "\" is not name=value");
    const std::string key = kv.substr(0, eq), val = kv.substr(eq + 1);
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(val, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != val.size() || !std::isfinite(v)) throw Error("scheme \"" + spec + "\": " + key + " = \"" + val + "\" is not a number");
    (*params)[key] = v;
  }
  return base;
}

namespace {

struct Params {
  std::string spec;
  std::map<std::string, double> values;
  std::map<std::string, bool> used;
  double get(const std::string& k, double def) {
    used[k] = true;
    auto it = values.find(k);
    return it == values.end() ? def : it->second;
  }
  bool has(const std::string& k) const { return values.count(k) > 0; }
  void check_all_used() const {
    for (const auto& [k, v] : values)
      if (!used.count(k)) {
        std::string known;
        for (const auto& [u, _] : used) known += (known.empty() ? "" : ", ") + u;
        throw Error("scheme \"" + spec + "\": unknown parameter \"" + k + "\" (known: " + (known.empty() ? "none" : known) + ")");
      }
  }
};

std::string find_model(const std::string& dir, const std::vector<std::string>& candidates) {
  for (const auto& c : candidates) {
    const std::string p = dir + "/" + c;
    if (fs::is_regular_file(p)) return p;
  }
  return {};
}

std::string require_model(const std::string& scheme, const std::string& dir, const std::vector<std::string>& candidates,
                          const std::string& what) {
  const std::string p = find_model(dir, candidates);
  if (p.empty())
    throw SchemeUnavailable("scheme " + scheme + ": needs " + what + " (" + dir + "/" + candidates.front() +
                            " not found; train it first, see docs/baselines.md)");
  return p;
}

// The SFE / SFR file: [env]'s key when set, else the models directory's.
std::string semantic_file(const std::string& scheme, const std::string& dir, const std::string& env_key_value,
                          const std::string& file, const std::string& what) {
  return env_key_value.empty() ? require_model(scheme, dir, {file}, what) : env_key_value;
}

// The SFR selector at the Rx, from env.sfr_model or the models directory; returns the file used.
std::string set_sfr_rx(SchemeBuild& b, const std::string& scheme, const std::string& dir) {
  const std::string p = semantic_file(scheme, dir, b.cfg.env.sfr_model, "sfr_lstm.isc3nn", "the SFR (LSTM) model");
  b.modules.rx = std::make_shared<const SelectorReceiver>(load_sfr(p, b.cfg));
  return p;
}

// T and F of a trained case, and the SI modules it runs with.
std::string load_learned(SchemeBuild& b, const std::string& scheme, const std::string& case_name, bool update,
                         bool gain, bool sfr, const std::string& dir) {
  const auto files = [&](const std::string& what) {
    return std::vector<std::string>{case_name + "_" + what + ".isc3nn", case_name + "/" + case_name + "_" + what + ".isc3nn"};
  };
  std::string mods;
  if (update) {
    const std::string p = require_model(scheme, dir, files("update"), "the trained update policy T of " + case_name);
    b.modules.update = load_update_policy(p, b.cfg);
    mods += " T=" + p;
  }
  if (gain) {
    const std::string p = require_model(scheme, dir, files("gain"), "the trained gain policy F of " + case_name);
    b.modules.gain = load_gain_policy(p, b.cfg);
    mods += " F=" + p;
  }
  if (update) {
    const std::string p = semantic_file(scheme, dir, b.cfg.env.sfe_model, "sfe_mine.isc3nn", "the SFE (MINE) model");
    b.modules.sfe = load_sfe(p, b.cfg);
    mods += " SFE=" + p;
  }
  if (sfr) {
    mods += " SFR=" + set_sfr_rx(b, scheme, dir);
  } else {
    b.modules.rx = std::make_shared<const SelectorReceiver>(std::make_unique<HoldReconstructor>());
    mods += " Rx=hold";
  }
  return mods.empty() ? mods : mods.substr(1);
}

// The shipped gain schedule: [control] gain_schedule_psnr_db and gain_schedule of DIR/gain_schedule.toml,
// else of assets/models/gain_schedule.toml (a training run's directory holds none).
void apply_shipped_schedule(Config& cfg, const std::string& scheme, const std::string& dir) {
  const std::string path = fs::is_regular_file(dir + "/gain_schedule.toml")
                               ? dir + "/gain_schedule.toml"
                               : require_model(scheme, default_models_dir(), {"gain_schedule.toml"},
                                               "the shipped gain schedule (scripts/ship_models.sh)");
  const Config sched = Config::from_file(path);
  if (sched.control.gain_schedule.empty()) throw Error(path + ": [control] gain_schedule is empty");
  cfg.control.gain_schedule_psnr_db = sched.control.gain_schedule_psnr_db;
  cfg.control.gain_schedule = sched.control.gain_schedule;
  cfg.validate();
}

// A shipped scheme's recipe, DIR/<name>.scheme.toml: the learned scheme it runs (base), the file
// prefix of its policies (its name), its run-time parameters (params, "trust_above=0", defaults that
// the scheme spec's own parameters override), and whether it runs on the shipped gain schedule
// (schedule = true). Written by scripts/ship_models.sh (docs/shipped.md).
struct Recipe {
  std::string base;
  std::map<std::string, double> params;
  bool schedule = false;
};

Recipe read_recipe(const std::string& scheme, const std::string& dir) {
  const std::string path = require_model(scheme, dir, {scheme + ".scheme.toml"}, "its recipe (scripts/ship_models.sh)");
  toml::table t;
  try {
    t = toml::parse(read_file(path, size_t(1) << 16), path);
  } catch (const toml::parse_error& e) {
    throw Error(path + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  Recipe r;
  for (const auto& [k, v] : t) {
    const std::string key(k.str());
    const std::string at = path + ":" + std::to_string(v.source().begin.line) + ": " + key;
    if (key == "base") {
      const auto b = v.is_string() ? v.value<std::string>() : std::nullopt;
      if (!b || (*b != "hr-madrl" && *b != "case3")) throw Error(at + " must be \"hr-madrl\" or \"case3\"");
      r.base = *b;
    } else if (key == "params") {
      const auto text = v.is_string() ? v.value<std::string>() : std::nullopt;
      if (!text) throw Error(at + " must be a string of name=value pairs (\"trust_above=0\")");
      if (!text->empty()) parse_scheme_spec("x:" + *text, &r.params);
    } else if (key == "schedule") {
      if (!v.is_boolean()) throw Error(at + " must be true or false");
      r.schedule = *v.value<bool>();
    } else {
      throw Error(at + ": unknown key (known: base, params, schedule)");
    }
  }
  if (r.base.empty()) throw Error(path + ": no base (\"hr-madrl\" or \"case3\")");
  return r;
}

}  // namespace

SchemeBuild build_scheme(const std::string& spec, const Config& cfg, const std::string& models_dir) {
  Params p;
  p.spec = spec;
  const std::string base_name = parse_scheme_spec(spec, &p.values);
  SchemeBuild b;
  b.name = spec;
  b.cfg = cfg;
  b.cfg.control.feedforward = false;
  b.cfg.env.update_policy = "external";  // the scheme's own policies replace [env]'s
  b.cfg.env.gain_policy = "external";
  const std::string dir = models_dir.empty() ? default_models_dir() : models_dir;
  std::ostringstream mods;
  // A shipped scheme: its recipe names the learned scheme it runs; its policy files carry its name.
  std::string base = base_name, prefix = base_name;
  bool schedule = p.get("sched", 0.0) != 0.0;
  const auto info = std::find_if(scheme_catalog().begin(), scheme_catalog().end(),
                                 [&](const SchemeInfo& s) { return s.name == base_name; });
  // A shipped scheme needs its recipe; any other learned scheme follows one when its directory has it.
  const bool classic = info != scheme_catalog().end() && info->family == "classic";
  if (info != scheme_catalog().end() && !classic &&
      (info->family == "shipped" || (info->learned && fs::is_regular_file(dir + "/" + base_name + ".scheme.toml")))) {
    const Recipe r = read_recipe(base_name, dir);
    base = r.base;
    schedule = schedule || r.schedule;
    const bool own_trust = p.has("trust") || p.has("trust_above");  // the spec's bound replaces the recipe's
    for (const auto& [k, v] : r.params)
      if (!p.has(k) && !(own_trust && (k == "trust" || k == "trust_above"))) p.values[k] = v;
    mods << "recipe=" << dir << "/" << base_name << ".scheme.toml ";
  }
  // sched=1: the shipped gain schedule in place of [control]'s gain.
  if (schedule) {
    apply_shipped_schedule(b.cfg, spec, dir);
    mods << "schedule=gain_schedule.toml ";
  }
  const double K = b.cfg.control.fixed_gain;
  // An explicit gain=K is a constant; otherwise control.fixed_gain or [control] gain_schedule.
  auto fixed_gain = [&] {
    return std::make_unique<FixedGain>(p.get("gain", K), b.cfg.control.k_max,
                                       p.has("gain") ? GainSchedule{} : gain_schedule_of(b.cfg));
  };
  // How the gain reads in the description: the constant, or "schedule".
  auto gain_text = [&] {
    const double k = p.get("gain", K);
    std::ostringstream t;
    if (!p.has("gain") && !b.cfg.control.gain_schedule.empty()) t << "K=schedule";
    else t << "K=" << k;
    return t.str();
  };
  // The S of the every-S schemes: an integer in [1, 1000].
  auto send_interval = [&](double fallback) {
    const double S = p.get("s", fallback);
    if (S < 1 || S > 1000 || S != std::floor(S)) throw Error("scheme \"" + spec + "\": s must be an integer in [1, 1000]");
    return S;
  };
  auto hold_rx = [] { return std::make_shared<const SelectorReceiver>(std::make_unique<HoldReconstructor>()); };
  // The Tx of the periodic schemes: every S-th slot (s=S), or rate=R of the slots evenly spread.
  auto periodic_tx = [&](double fallback_s) -> std::pair<std::unique_ptr<UpdatePolicy>, std::string> {
    if (p.has("rate")) {
      if (p.has("s")) throw Error("scheme \"" + spec + "\": give s (every S-th slot) or rate (a fraction of the slots), not both");
      const double r = p.get("rate", 1.0);
      if (!(r > 0 && r <= 1)) throw Error("scheme \"" + spec + "\": rate must be in (0, 1]");
      std::ostringstream t;
      t << "Tx=rate " << r;
      return {std::make_unique<PeriodicSend>(r), t.str()};
    }
    const long S = long(send_interval(fallback_s));
    if (S == 1) return {std::make_unique<AlwaysSend>(), "Tx=always"};
    return {std::make_unique<EverySSend>(S), "Tx=every " + std::to_string(S)};
  };
  // oracle=1 on an event trigger: the Tx knows the Rx's state exactly (the feedback link with no delay
  // and no loss), the bound of what knowing it can buy (docs/classic.md).
  auto oracle = [&] {
    if (p.get("oracle", 0.0) == 0.0) return std::string();
    b.cfg.feedback.enabled = true;
    b.cfg.feedback.delay_slots = 0;
    b.cfg.feedback.loss_p = 0.0;
    return std::string(" oracle (the Rx's state known)");
  };
  auto event_threshold = [&](double fallback) {
    const double thr = p.get("thr", fallback);
    if (!(thr >= 0) || thr > 1e4) throw Error("scheme \"" + spec + "\": thr must be in [0, 10000] mm");
    return thr;
  };
  auto kalman_accel = [&] {
    const double accel = p.get("accel", 0.1);
    if (!(accel > 0) || accel > 1e3) throw Error("scheme \"" + spec + "\": accel must be in (0, 1000] mm/slot^2");
    return accel;
  };

  if (base == "case1" || base == "noise_free") {
    b.modules.update = std::make_unique<AlwaysSend>();
    b.modules.gain = fixed_gain();
    b.modules.rx = hold_rx();
    b.noise_free = base == "noise_free";
    mods << "Tx=always Rx=hold " << gain_text() << (b.noise_free ? " channel noise-free" : "");
  } else if (base == "case2") {
    const double S = send_interval(2);
    b.modules.update = std::make_unique<EverySSend>(long(S));
    b.modules.gain = fixed_gain();
    b.modules.rx = hold_rx();
    mods << "Tx=every " << long(S) << " Rx=hold " << gain_text();
  } else if (base == "every_s_sfr") {
    auto [tx, tx_text] = periodic_tx(4);
    const std::string sfr = set_sfr_rx(b, spec, dir);
    b.modules.update = std::move(tx);
    b.modules.gain = fixed_gain();
    mods << tx_text << " SFR=" << sfr << " " << gain_text();
  } else if (base == "skip_error") {
    const double thr = event_threshold(5.0);
    const std::string sfr = set_sfr_rx(b, spec, dir);
    // The trigger asks for the Tx's copy of the Rx (needs_rx_mirror), so the env keeps one.
    b.modules.update = std::make_unique<SkipErrorTrigger>(thr);
    b.modules.gain = fixed_gain();
    mods << "Tx=skip_error(thr=" << thr << "mm, mirror of the SFR) SFR=" << sfr << " " << gain_text() << oracle();
  } else if (base == "kalman_event") {
    const double thr = event_threshold(3.0), accel = kalman_accel();
    b.modules.update = std::make_unique<SkipErrorTrigger>(thr);
    b.modules.gain = fixed_gain();
    b.modules.rx = std::make_shared<const PredictorReceiver>(std::make_unique<KalmanPredictor>(accel));
    mods << "Tx=skip_error(thr=" << thr << "mm, mirror of the Kalman filter) Rx=kalman(accel=" << accel << " mm/slot^2) "
         << gain_text() << oracle();
  } else if (classic) {
    const std::string path = require_model(spec, dir, {base_name + ".scheme.toml"}, "its recipe (scripts/classic_frontier.sh)");
    const ClassicRecipe r = read_classic_recipe(path);
    if (r.schedule && !schedule) {
      apply_shipped_schedule(b.cfg, spec, dir);
      mods << "schedule=gain_schedule.toml ";
    }
    if (r.feedback) {
      b.cfg.feedback.enabled = true;
      b.cfg.feedback.delay_slots = r.feedback_delay_slots;
      b.cfg.feedback.loss_p = r.feedback_loss_p;
    }
    // One receiver per kind of row: the SFR, or a Kalman filter per process noise.
    std::vector<std::unique_ptr<Receiver>> kinds;
    std::vector<size_t> kind_of_row;
    std::map<double, size_t> kind_of_accel;  // the SFR under accel = -1
    std::vector<double> psnr;
    for (const ClassicRow& row : r.rows) {
      const double key = row.sfr ? -1.0 : row.accel;
      auto it = kind_of_accel.find(key);
      if (it == kind_of_accel.end()) {
        if (row.sfr) {
          const std::string f = semantic_file(spec, dir, b.cfg.env.sfr_model, "sfr_lstm.isc3nn", "the SFR (LSTM) model");
          kinds.push_back(std::make_unique<SelectorReceiver>(load_sfr(f, b.cfg)));
        } else {
          kinds.push_back(std::make_unique<PredictorReceiver>(std::make_unique<KalmanPredictor>(row.accel)));
        }
        it = kind_of_accel.emplace(key, kinds.size() - 1).first;
      }
      kind_of_row.push_back(it->second);
      psnr.push_back(row.psnr_db);
      mods << row.psnr_db << "dB: " << (row.event ? "event thr=" : "rate ") << (row.event ? row.thr_mm : row.rate)
           << (row.sfr ? " SFR" : " kalman(accel=") << (row.sfr ? "" : std::to_string(row.accel) + ")") << "; ";
    }
    const PsnrRows at(psnr, panda_range_sq_mm2(b.cfg.spaces));
    b.modules.update = std::make_unique<ClassicTx>(r.rows, at);
    b.modules.rx = std::make_shared<const PsnrSwitchReceiver>(std::move(kinds), std::move(kind_of_row), at);
    b.modules.gain = fixed_gain();
    mods << "recipe=" << path << " " << gain_text();
    if (r.feedback) mods << " feedback(delay=" << r.feedback_delay_slots << " slots, loss=" << r.feedback_loss_p << ")";
  } else if (base == "deadband_hold" || base == "deadband_pred" || base == "send_on_delta" || base == "mirror") {
    TriggerRule rule;
    std::unique_ptr<RxPredictor> pred;
    if (base == "send_on_delta") {
      rule.threshold_mm = p.get("delta", 3.0);
    } else if (base == "mirror") {
      rule.threshold_mm = p.get("thr", 3.0);
    } else {
      rule.weber_k = p.get("k", 0.02);
      rule.threshold_mm = p.get("thr", 0.5);
    }
    if (rule.weber_k < 0 || rule.weber_k > 10 || rule.threshold_mm < 0 || rule.threshold_mm > 1e4)
      throw Error("scheme \"" + spec + "\": k must be in [0, 10] and the threshold in [0, 10000] mm");
    if (base == "deadband_pred" || base == "mirror") {
      const double h = p.get("h", 20);
      if (h < 0 || h > 1e5) throw Error("scheme \"" + spec + "\": h must be in [0, 100000] slots");
      pred = std::make_unique<LinearPredictor>(long(h));
    } else {
      pred = std::make_unique<HoldPredictor>();
    }
    b.modules.rx = std::make_shared<const PredictorReceiver>(pred->clone());
    mods << "Tx=mirror(" << pred->name() << ") k=" << rule.weber_k << " thr=" << rule.threshold_mm << "mm";
    b.modules.update = std::make_unique<MirrorTrigger>(std::move(pred), rule, base);
    b.modules.gain = fixed_gain();
    mods << " " << gain_text();
  } else if (base == "kalman" || base == "kalman_ff") {
    const double accel = kalman_accel();
    auto [tx, tx_text] = periodic_tx(1);
    b.modules.update = std::move(tx);
    b.modules.gain = fixed_gain();
    b.modules.rx = std::make_shared<const PredictorReceiver>(std::make_unique<KalmanPredictor>(accel));
    b.cfg.control.feedforward = base == "kalman_ff";
    mods << tx_text << " Rx=kalman(accel=" << accel << " mm/slot^2) " << gain_text() << (b.cfg.control.feedforward ? " feed-forward" : "");
  } else if (base == "scpc") {
    const std::string path = require_model(spec, dir, {"scpc.json"}, "the SCPC model (isc3 train scpc)");
    auto model = std::make_shared<const ScpcModel>(ScpcModel::load(path));
    b.modules.update = std::make_unique<ScpcUpdate>(model);
    b.modules.rx = std::make_shared<const PredictorReceiver>(std::make_unique<ScpcPredictor>(model));
    b.modules.gain = fixed_gain();
    mods << "SCPC=" << path << " " << gain_text();
  } else if (base == "semccc") {
    const std::string path = require_model(spec, dir, {"semccc.json"}, "the SemCCC model (isc3 train semccc)");
    auto model = std::make_shared<const KoopmanAE>(KoopmanAE::load(path));
    const double thr = p.get("thr", 2.0), h = p.get("h", 40);
    if (thr < 0 || h < 0) throw Error("scheme \"" + spec + "\": thr and h must be >= 0");
    TriggerRule rule;
    rule.threshold_mm = thr;
    b.modules.rx = std::make_shared<const PredictorReceiver>(std::make_unique<KoopmanPredictor>(model, long(h)));
    b.modules.update = std::make_unique<MirrorTrigger>(std::make_unique<KoopmanPredictor>(model, long(h)), rule, "semccc");
    b.modules.gain = fixed_gain();
    mods << "SemCCC=" << path << " thr=" << thr << "mm h=" << long(h) << " " << gain_text();
  } else if (base == "case3") {
    b.modules.update = std::make_unique<AlwaysSend>();
    mods << "Tx=always " << load_learned(b, spec, prefix, false, true, false, dir);
  } else if (base == "case4") {
    mods << load_learned(b, spec, "hr-madrl", true, true, false, dir);
  } else if (base == "case5") {
    mods << load_learned(b, spec, "case5", true, false, true, dir);
    b.modules.gain = fixed_gain();
    mods << " " << gain_text();
  } else if (base == "case6" || base == "case7" || base == "hr-madrl" || base == "hr-madrl_ff") {
    const std::string c = base == "hr-madrl_ff" ? "hr-madrl" : prefix;
    mods << load_learned(b, spec, c, true, true, true, dir);
    b.cfg.control.feedforward = base == "hr-madrl_ff";
    mods << (b.cfg.control.feedforward ? " feed-forward" : "");
  } else {
    std::string known;
    for (const auto& s : scheme_catalog()) known += (known.empty() ? "" : ", ") + s.name;
    throw Error("scheme \"" + spec + "\": unknown (known: " + known + ")");
  }
  // trust=delta on a learned gain (a trained network): keep it within ±delta of the fixed gain's (or the
  // schedule's) action; trust_above=delta: at most delta above it, any lower gain allowed. On other
  // schemes the parameters are left unused and refused below.
  const bool learned_gain = dynamic_cast<const NetGainPolicy*>(b.modules.gain.get()) != nullptr;
  if (learned_gain && (p.has("trust") || p.has("trust_above"))) {
    if (p.has("trust") && p.has("trust_above"))
      throw Error("scheme \"" + spec + "\": give trust (both sides) or trust_above (above only), not both");
    const std::string key = p.has("trust") ? "trust" : "trust_above";
    const double delta = p.get(key, 0.0);
    if (!(delta >= 0 && delta <= 2)) throw Error("scheme \"" + spec + "\": " + key + " must be in [0, 2] (action units)");
    const double below = key == "trust" ? delta : 2.0;
    b.modules.gain = std::make_shared<const TrustRegionGain>(b.modules.gain->clone(), fixed_gain_of(b.cfg), below, delta);
    mods << " " << key << "=" << delta;
  }
  p.check_all_used();
  b.description = mods.str();
  return b;
}

}  // namespace isc3
