// Steps one isc3 episode from Node.js through koffi (npm install koffi), against libisc3.so.
//   node capi/node/episode.js [path/to/libisc3.so]        prints the episode's summary
//   node capi/node/episode.js --obs N [path/to/libisc3.so]  prints the first N update and gain
//                                                          observations as float32 bit patterns
// The library is also found through ISC3_LIBRARY. Same config, seed and actions as
// tests/capi/c_first_obs.c, whose output this must equal bit for bit.
'use strict';
const koffi = require('koffi');

const ABI_VERSION = 3;
const PSNR_FROM_CONFIG = -1e9;
const CONFIG = '[episode]\nlength_slots = 120\nwarmup_slots = 10\n[env]\npsnr_mode = "fixed"\n';
const SEED = 7;

function load(path) {
  const lib = koffi.load(path);
  const Id = koffi.struct('isc3_env_id', { index: 'uint32_t', generation: 'uint32_t' });
  const Def = koffi.struct('isc3_env_def', {
    struct_size: 'uint32_t', abi_version: 'int32_t', config_toml: 'const char *', config_path: 'const char *',
    psnr_db: 'double', episode_slots: 'int64_t', update_policy: 'const char *', gain_policy: 'const char *',
  });
  const Info = koffi.struct('isc3_step_info', {
    struct_size: 'uint32_t', a: 'int32_t', slot: 'int64_t', delivered: 'int32_t', warmup: 'int32_t',
    terminated: 'int32_t', truncated: 'int32_t', fault: 'int32_t', reserved: 'int32_t',
    reward_update: 'double', reward_gain: 'double', e_mm: 'double', gain_K: 'double', dc: 'double',
    sigma2_mm2: 'double', psnr_db: 'double', x_hat_b: koffi.array('double', 3), x_tilde: koffi.array('double', 3),
    x_bar: koffi.array('double', 3),
  });
  const Version = koffi.struct('isc3_version_info', {
    struct_size: 'uint32_t', major: 'int32_t', minor: 'int32_t', patch: 'int32_t', abi: 'int32_t',
  });
  const api = {
    sizes: { Def: koffi.sizeof(Def), Info: koffi.sizeof(Info) },
    version: lib.func('isc3_version_info isc3_version(void)'),
    lastError: lib.func('const char * isc3_last_error(void)'),
    create: lib.func('int isc3_env_create(const isc3_env_def *def, _Out_ isc3_env_id *out)'),
    destroy: lib.func('int isc3_env_destroy(isc3_env_id env)'),
    reset: lib.func('int isc3_env_reset(isc3_env_id env, uint64_t seed, _Out_ float *update_obs)'),
    stepUpdate: lib.func('int isc3_env_step_update(isc3_env_id env, int32_t a, _Out_ float *gain_obs)'),
    stepGain: lib.func('int isc3_env_step_gain(isc3_env_id env, float k, _Inout_ isc3_step_info *info, ' +
                       '_Out_ float *update_obs)'),
  };
  const v = api.version();
  if (v.abi !== ABI_VERSION || v.struct_size !== koffi.sizeof(Version))
    throw new Error(`libisc3 ABI ${v.abi}, this example expects ${ABI_VERSION}`);
  return api;
}

function check(api, status, call) {
  if (status !== 0) throw new Error(`${call} failed (status ${status}): ${api.lastError()}`);
}

// The default definition, as the header's inline isc3_default_env_def fills it.
function defaultDef(api) {
  return { struct_size: api.sizes.Def, abi_version: ABI_VERSION, config_toml: null, config_path: null,
           psnr_db: PSNR_FROM_CONFIG, episode_slots: 0, update_policy: null, gain_policy: null };
}

const hex = (f32) => Array.from(new Uint32Array(f32.buffer), (u) => u.toString(16).padStart(8, '0')).join(' ');

function main(argv) {
  let obsRows = 0;
  if (argv[0] === '--obs') {
    obsRows = Number(argv[1]);
    argv = argv.slice(2);
  }
  const path = argv[0] || process.env.ISC3_LIBRARY || 'libisc3.so';
  const api = load(path);
  const def = defaultDef(api);
  def.config_toml = CONFIG;
  const env = {};
  check(api, api.create(def, env), 'isc3_env_create');
  const uo = new Float32Array(3), go = new Float32Array(5);
  const info = { struct_size: api.sizes.Info };
  check(api, api.reset(env, SEED, uo), 'isc3_env_reset');
  let slots = 0, sent = 0, errSum = 0, done = false;
  const lines = [];
  while (!done) {
    if (slots < obsRows) lines.push(`update ${slots} ${hex(uo)}`);
    check(api, api.stepUpdate(env, slots % 3 === 0 ? 1 : 0, go), 'isc3_env_step_update');
    if (slots < obsRows) lines.push(`gain ${slots} ${hex(go)}`);
    check(api, api.stepGain(env, 0.25, info, uo), 'isc3_env_step_gain');
    sent += info.a;
    errSum += info.e_mm;
    slots += 1;
    done = info.terminated || info.truncated;
  }
  check(api, api.destroy(env), 'isc3_env_destroy');
  if (obsRows) console.log(lines.join('\n'));
  else console.log(`episode: ${slots} slots, ${sent} sent (dc ${info.dc.toFixed(4)}), mean error ${(errSum / slots).toFixed(4)} mm`);
}

main(process.argv.slice(2));
