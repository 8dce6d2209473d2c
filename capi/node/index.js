// isc3 for Node.js: the ISC3 teleoperation environment through libisc3's C ABI (capi/include/isc3/isc3.h),
// called with koffi. `Env` is one environment (two-phase slots: stepUpdate then stepGain, or step for both),
// `VectorEnv` n of them on the library's thread pool, `Model` one definition read once and shared by the envs
// made from it. Failures of the library throw `Isc3Error` with the C status and message; wrong JavaScript
// types throw TypeError. See docs/capi.md for the semantics.
//
// The library is found like the Python binding finds it: ISC3_LIBRARY, then the source tree
// (capi/node/../../build/lib/libisc3.so), then the install prefixes (lib/, lib/<multiarch>/ and lib64/ under
// the prefix of the running node and /usr/local), then the dynamic linker's own search (libisc3.so.0).
'use strict';

const fs = require('fs');
const path = require('path');

const ABI_VERSION = 3;
const PSNR_FROM_CONFIG = -1e9;
const UPDATE_OBS_DIM = 3;
const GAIN_OBS_DIM = 5;
const AGENTS = Object.freeze(['update', 'gain']);
const UPDATE_POLICIES = Object.freeze(['external', 'always', 'every_s', 'model']);
const GAIN_POLICIES = Object.freeze(['external', 'fixed', 'model']);
const LIBRARY_ENV = 'ISC3_LIBRARY';
const LIBRARY_FILE = 'libisc3.so';
const SYSTEM_NAMES = ['libisc3.so.0', 'libisc3.so'];

const Status = Object.freeze({
  OK: 0, INVALID_ARGUMENT: 1, STALE_HANDLE: 2, ABI_MISMATCH: 3, CONFIG: 4, IO: 5, STATE: 6, INTERNAL: 7,
});
const STATUS_NAMES = ['ok', 'invalid argument', 'stale handle', 'ABI mismatch', 'configuration', 'I/O', 'state',
  'internal'];

// A failed isc3 call: `status` is the C status code (see `Status`), `statusName` its name, and the message
// the library's (it names the call, the argument and the allowed range or the config key).
class Isc3Error extends Error {
  constructor(status, message) {
    super(`${message} [${STATUS_NAMES[status] || status}]`);
    this.name = 'Isc3Error';
    this.status = status;
    this.statusName = STATUS_NAMES[status] || String(status);
    this.detail = message;
  }
}

// libisc3.so is in none of the places `findLibrary` looks (the message lists them).
class LibraryNotFoundError extends Error {
  constructor(message) {
    super(message);
    this.name = 'LibraryNotFoundError';
  }
}

// ------------------------------------------------------------------ finding the library

function multiarch() {
  const triples = { x64: 'x86_64-linux-gnu', arm64: 'aarch64-linux-gnu', ia32: 'i386-linux-gnu',
    arm: 'arm-linux-gnueabihf', ppc64: 'powerpc64le-linux-gnu', s390x: 's390x-linux-gnu',
    riscv64: 'riscv64-linux-gnu', loong64: 'loongarch64-linux-gnu' };
  return triples[process.arch] || `${process.arch}-linux-gnu`;
}

// Where a build in the source tree puts the library: capi/node -> <repo>/build/lib/libisc3.so.
function sourceTreeLibrary(packageDir = __dirname) {
  return path.resolve(packageDir, '..', '..', 'build', 'lib', LIBRARY_FILE);
}

// Where `cmake --install` puts it under each prefix (default: the prefix of this node, e.g. /usr for
// /usr/bin/node, and /usr/local).
function installPrefixLibraries(prefixes = [path.dirname(path.dirname(process.execPath)), '/usr/local']) {
  const out = [];
  for (const prefix of [...new Set(prefixes.map(String))]) {
    for (const libdir of ['lib', path.join('lib', multiarch()), 'lib64']) out.push(path.join(prefix, libdir, LIBRARY_FILE));
  }
  return out;
}

function isFile(p) {
  try {
    return fs.statSync(p).isFile();
  } catch (e) {
    return false;
  }
}

// The library `loadLibrary` would load, as { path, where }, without loading it; `where` is "ISC3_LIBRARY",
// "source tree", "install prefix" or "system" (then `path` is a name for the dynamic linker, which
// `systemLookup(name)` must accept: by default every name is left to the linker, tried at load time).
// Options (for tests): env (default process.env), packageDir, prefixes, systemLookup.
function findLibrary(options = {}) {
  const env = options.env || process.env;
  if (env[LIBRARY_ENV]) return { path: env[LIBRARY_ENV], where: LIBRARY_ENV };
  const tree = sourceTreeLibrary(options.packageDir);
  if (isFile(tree)) return { path: tree, where: 'source tree' };
  const installed = installPrefixLibraries(options.prefixes);
  for (const p of installed) if (isFile(p)) return { path: p, where: 'install prefix' };
  const lookup = options.systemLookup || systemLookup;
  for (const name of SYSTEM_NAMES) if (lookup(name)) return { path: name, where: 'system' };
  throw new LibraryNotFoundError(
    'cannot find libisc3.so; looked in\n' +
    `  1. $${LIBRARY_ENV}: not set\n` +
    `  2. the source tree: ${tree} (not there)\n` +
    `  3. the install prefixes: ${installed.join(', ')} (none there),\n` +
    `     and the dynamic linker's search path (${SYSTEM_NAMES.join(', ')}: not found)\n` +
    'Build the library (cmake --build build), install it (cmake --install build [--prefix P]), or set ' +
    `${LIBRARY_ENV}=/path/to/libisc3.so`);
}

function requireKoffi() {
  try {
    return require('koffi');
  } catch (e) {
    throw new Error(`isc3 needs koffi: run \`npm install\` in capi/node (or \`npm install koffi\`): ${e.message}`);
  }
}

// Whether the dynamic linker finds `name` (LD_LIBRARY_PATH, the ld.so cache). The library stays loaded
// (unloading a C++ library is not worth the risk; loadLibrary then gets the same one).
function systemLookup(name) {
  try {
    requireKoffi().load(name);
    return true;
  } catch (e) {
    return false;
  }
}

// ------------------------------------------------------------------ the C declarations

let types = null;

function declareTypes(koffi) {
  if (types) return types;
  const EnvId = koffi.struct('isc3_env_id', { index: 'uint32_t', generation: 'uint32_t' });
  const VecId = koffi.struct('isc3_vec_id', { index: 'uint32_t', generation: 'uint32_t' });
  const ModelId = koffi.struct('isc3_model_id', { index: 'uint32_t', generation: 'uint32_t' });
  const Def = koffi.struct('isc3_env_def', {
    struct_size: 'uint32_t', abi_version: 'int32_t', config_toml: 'const char *', config_path: 'const char *',
    psnr_db: 'double', episode_slots: 'int64_t', update_policy: 'const char *', gain_policy: 'const char *',
  });
  const Space = koffi.struct('isc3_space_spec', {
    struct_size: 'uint32_t', name: koffi.array('char', 32), dtype: 'int32_t', discrete: 'int32_t', n: 'int64_t',
    ndim: 'int32_t', shape: koffi.array('int64_t', 4, 'Array'), low: koffi.array('double', 8, 'Array'),
    high: koffi.array('double', 8, 'Array'),
  });
  const Info = koffi.struct('isc3_step_info', {
    struct_size: 'uint32_t', a: 'int32_t', slot: 'int64_t', delivered: 'int32_t', warmup: 'int32_t',
    terminated: 'int32_t', truncated: 'int32_t', fault: 'int32_t', reserved: 'int32_t',
    reward_update: 'double', reward_gain: 'double', e_mm: 'double', gain_K: 'double', dc: 'double',
    sigma2_mm2: 'double', psnr_db: 'double', x_hat_b: koffi.array('double', 3, 'Array'),
    x_tilde: koffi.array('double', 3, 'Array'), x_bar: koffi.array('double', 3, 'Array'),
  });
  const Version = koffi.struct('isc3_version_info', {
    struct_size: 'uint32_t', major: 'int32_t', minor: 'int32_t', patch: 'int32_t', abi: 'int32_t',
  });
  types = { EnvId, VecId, ModelId, Def, Space, Info, Version };
  return types;
}

const SIGNATURES = [
  'isc3_version_info isc3_version(void)',
  'const char *isc3_last_error(void)',
  'int isc3_env_create(const isc3_env_def *def, _Out_ isc3_env_id *out)',
  'int isc3_env_destroy(isc3_env_id env)',
  'int isc3_env_is_valid(isc3_env_id env)',
  'int isc3_env_spec(isc3_env_id env, int agent, _Inout_ isc3_space_spec *observation, _Inout_ isc3_space_spec *action)',
  'int isc3_env_reset(isc3_env_id env, uint64_t seed, _Out_ float *update_obs)',
  'int isc3_env_step_update(isc3_env_id env, int32_t a, _Out_ float *gain_obs)',
  'int isc3_env_step_gain(isc3_env_id env, float k, _Inout_ isc3_step_info *info, _Out_ float *update_obs)',
  'int isc3_env_step(isc3_env_id env, int32_t a, float k, _Inout_ isc3_step_info *info, _Out_ float *update_obs, ' +
    '_Out_ float *gain_obs)',
  'int isc3_env_render(isc3_env_id env, _Out_ uint8_t *rgb, int32_t width, int32_t height)',
  'int isc3_env_episode_slots(isc3_env_id env, _Out_ int64_t *out)',
  'int isc3_env_slot_hz(isc3_env_id env, _Out_ double *out)',
  'int isc3_env_next_gain_obs(isc3_env_id env, _Out_ float *out)',
  'int isc3_vec_create(const isc3_env_def *def, int32_t n, int32_t threads, _Out_ isc3_vec_id *out)',
  'int isc3_vec_destroy(isc3_vec_id vec)',
  'int isc3_vec_size(isc3_vec_id vec, _Out_ int32_t *n)',
  'int isc3_vec_reset(isc3_vec_id vec, uint64_t seed, _Out_ float *update_obs)',
  'int isc3_vec_step_update(isc3_vec_id vec, const int32_t *a, _Out_ float *gain_obs)',
  // info: n rows in a Buffer the library writes (decoded with koffi.decode).
  'int isc3_vec_step_gain(isc3_vec_id vec, const float *k, isc3_step_info *info, _Out_ float *update_obs)',
  'int isc3_vec_step(isc3_vec_id vec, const int32_t *a, const float *k, isc3_step_info *info, ' +
    '_Out_ float *update_obs, _Out_ float *gain_obs)',
  'int isc3_model_create(const isc3_env_def *def, _Out_ isc3_model_id *out)',
  'int isc3_model_destroy(isc3_model_id model)',
  'int isc3_model_is_valid(isc3_model_id model)',
  'int isc3_env_create_from_model(isc3_model_id model, _Out_ isc3_env_id *out)',
  'int isc3_vec_create_from_model(isc3_model_id model, int32_t n, int32_t threads, _Out_ isc3_vec_id *out)',
];

let loaded = null;

// Loads libisc3 (once; `libraryPath` loads that one instead) and checks its ABI version. Returns
// { lib, fn, types, path, where }: fn.<C name> are the declared functions.
function loadLibrary(libraryPath) {
  if (loaded && libraryPath === undefined) return loaded;
  const koffi = requireKoffi();
  const found = libraryPath !== undefined ? { path: String(libraryPath), where: 'path' } : findLibrary();
  let lib;
  try {
    lib = koffi.load(found.path);
  } catch (e) {
    const hint = found.where === LIBRARY_ENV ? ` (from $${LIBRARY_ENV})` : ` (found in the ${found.where})`;
    throw new Error(`cannot load libisc3 ${found.path}${hint}: ${e.message}`);
  }
  const t = declareTypes(koffi);
  const fn = {};
  for (const sig of SIGNATURES) {
    const name = /(isc3_\w+)\(/.exec(sig)[1];
    fn[name] = lib.func(sig);
  }
  const v = fn.isc3_version();
  if (v.abi !== ABI_VERSION || v.struct_size !== koffi.sizeof(t.Version)) {
    throw new Isc3Error(Status.ABI_MISMATCH, `${found.path}: libisc3 ABI ${v.abi}, this binding expects ${ABI_VERSION}`);
  }
  loaded = { koffi, lib, fn, types: t, path: found.path, where: found.where };
  return loaded;
}

// The library's { major, minor, patch, abi }.
function version() {
  const v = loadLibrary().fn.isc3_version();
  return { major: v.major, minor: v.minor, patch: v.patch, abi: v.abi };
}

// The path (or, found by the dynamic linker, the name) of the loaded library.
function libraryPath() {
  return loadLibrary().path;
}

function check(api, status) {
  if (status !== 0) throw new Isc3Error(status, api.fn.isc3_last_error() || '(no message)');
}

// ------------------------------------------------------------------ argument checks

function checkInt(x, what, lo, hi) {
  if (typeof x === 'boolean') x = x ? 1 : 0;
  if (typeof x === 'bigint') {
    if (x < BigInt(lo) || x > BigInt(hi)) throw new Isc3Error(Status.INVALID_ARGUMENT, `${what} = ${x} is out of range [${lo}, ${hi}]`);
    return Number(x);
  }
  if (typeof x !== 'number' || !Number.isInteger(x)) {
    throw new TypeError(`${what} must be an integer, got ${typeof x} ${String(x)}`);
  }
  if (x < lo || x > hi) throw new Isc3Error(Status.INVALID_ARGUMENT, `${what} = ${x} is out of range [${lo}, ${hi}]`);
  return x;
}

// A seed: a non-negative safe integer or a BigInt in [0, 2^64 - 1].
function checkSeed(seed) {
  if (typeof seed === 'bigint') {
    if (seed < 0n || seed > 0xffffffffffffffffn) {
      throw new Isc3Error(Status.INVALID_ARGUMENT, `seed = ${seed} is out of range [0, 2^64 - 1]`);
    }
    return seed;
  }
  if (typeof seed !== 'number' || !Number.isSafeInteger(seed)) {
    throw new TypeError(`seed must be a safe integer or a BigInt, got ${typeof seed} ${String(seed)}`);
  }
  if (seed < 0) throw new Isc3Error(Status.INVALID_ARGUMENT, `seed = ${seed} is out of range [0, 2^64 - 1]`);
  return seed;
}

// An update action: 0, 1 or a boolean (the library refuses other integers, naming them).
function updateAction(a, what = 'update action') {
  return checkInt(a, what, -(2 ** 31), 2 ** 31 - 1);
}

// A gain action: a number, or an array / typed array holding one (the library refuses NaN and infinity).
function gainAction(k, what = 'gain action') {
  if ((Array.isArray(k) || ArrayBuffer.isView(k)) && !(k instanceof DataView)) {
    if (k.length !== 1) throw new TypeError(`${what} must be a number or an array of length 1, got length ${k.length}`);
    k = k[0];
  }
  if (typeof k !== 'number') throw new TypeError(`${what} must be a number or an array of length 1 holding one, got ${typeof k}`);
  return k;
}

function textOrNull(x, what) {
  if (x === undefined || x === null) return null;
  if (typeof x !== 'string') throw new TypeError(`${what} must be a string, got ${typeof x}`);
  return x;
}

// The options that make the definition (isc3_env_def), and all the options.
const DEF_OPTIONS = ['configToml', 'configPath', 'psnrDb', 'episodeSlots', 'updatePolicy', 'gainPolicy'];
const OPTIONS = [...DEF_OPTIONS, 'threads', 'model'];

// The options as an object whose every key is known.
function optionsObject(options) {
  const o = options || {};
  if (typeof o !== 'object') throw new TypeError(`options must be an object, got ${typeof o}`);
  const unknown = Object.keys(o).filter((key) => !OPTIONS.includes(key));
  if (unknown.length) throw new TypeError(`unknown options ${unknown.join(', ')} (known: ${OPTIONS.join(', ')})`);
  return o;
}

// The definition { struct_size, abi_version, ... } as the header's inline isc3_default_env_def fills it,
// with the options' overrides.
function envDef(api, options) {
  const o = optionsObject(options);
  const def = {
    struct_size: api.koffi.sizeof(api.types.Def), abi_version: ABI_VERSION,
    config_toml: textOrNull(o.configToml, 'configToml'), config_path: textOrNull(o.configPath, 'configPath'),
    psnr_db: PSNR_FROM_CONFIG, episode_slots: 0, update_policy: null, gain_policy: null,
  };
  if (o.psnrDb !== undefined && o.psnrDb !== null) {
    if (typeof o.psnrDb !== 'number') throw new TypeError(`psnrDb must be a number, got ${typeof o.psnrDb}`);
    def.psnr_db = o.psnrDb;
  }
  if (o.episodeSlots !== undefined && o.episodeSlots !== null) def.episode_slots = checkInt(o.episodeSlots, 'episodeSlots', 1, 1e8);
  // Checked by the library (an unknown name is Status.CONFIG, naming the allowed ones).
  def.update_policy = textOrNull(o.updatePolicy, 'updatePolicy');
  def.gain_policy = textOrNull(o.gainPolicy, 'gainPolicy');
  return def;
}

function infoObject(i) {
  return {
    a: i.a, slot: Number(i.slot), delivered: !!i.delivered, warmup: !!i.warmup, terminated: !!i.terminated,
    truncated: !!i.truncated, fault: !!i.fault, rewardUpdate: i.reward_update, rewardGain: i.reward_gain,
    eMm: i.e_mm, gainK: i.gain_K, dc: i.dc, sigma2Mm2: i.sigma2_mm2, psnrDb: i.psnr_db,
    xHatB: Array.from(i.x_hat_b), xTilde: Array.from(i.x_tilde), xBar: Array.from(i.x_bar),
  };
}

function spaceObject(s) {
  const d = Number(s.shape[0]);
  const space = { name: s.name, dtype: s.dtype === 0 ? 'float32' : 'int32', discrete: !!s.discrete,
    shape: Array.from(s.shape.slice(0, s.ndim), Number) };
  if (s.discrete) space.n = Number(s.n);
  space.low = s.low.slice(0, d);
  space.high = s.high.slice(0, d);
  return space;
}

// Destroys the C object of an Env or VectorEnv that was garbage-collected without close().
const finalizer = new FinalizationRegistry(({ destroy, id }) => {
  try {
    destroy(id);
  } catch (e) {
    // never throw from a finaliser
  }
});

// ------------------------------------------------------------------ Model

// What every environment of one definition shares (the C ABI's isc3_model_*): the config, the trajectories
// and the learned modules' weights, each file read once, here. Immutable. `new Env({ model })` and
// `new VectorEnv(n, { model })` make envs from it without reading a file again; they play bit for bit like
// envs made from the same options. Options: those of Env. close() may come at any time: the envs already made
// keep what they share alive (the library counts them); a new env from a closed model throws Isc3Error
// STALE_HANDLE.
class Model {
  constructor(options = {}) {
    const api = loadLibrary();
    const o = optionsObject(options);
    if (o.threads !== undefined) throw new TypeError('threads is an option of VectorEnv, not Model');
    if (o.model !== undefined) throw new TypeError('model is an option of Env and VectorEnv, not Model');
    const id = {};
    check(api, api.fn.isc3_model_create(envDef(api, o), id));
    this._api = api;
    this._id = { index: id.index, generation: id.generation };
    this._closed = false;
    finalizer.register(this, { destroy: api.fn.isc3_model_destroy, id: this._id }, this);
  }

  get closed() {
    return this._closed;
  }

  // Destroys the model (again: nothing); its envs keep working.
  close() {
    if (this._closed) return;
    this._closed = true;
    finalizer.unregister(this);
    check(this._api, this._api.fn.isc3_model_destroy(this._id));
  }
}

// The handle of options.model for the *_create_from_model calls, or null without a model. A model brings its
// own definition: definition options beside it are refused, naming them.
function modelHandle(options) {
  const o = optionsObject(options);
  if (o.model === undefined || o.model === null) return null;
  if (!(o.model instanceof Model)) throw new TypeError(`model must be an isc3 Model, got ${typeof o.model}`);
  const given = DEF_OPTIONS.filter((key) => o[key] !== undefined && o[key] !== null);
  if (given.length) {
    throw new TypeError(`give model or ${given.join(', ')}, not both (the envs of a model use its definition)`);
  }
  return o.model._id;
}

// ------------------------------------------------------------------ Env

// One environment. Options: configToml (TOML text) or configPath (a file), psnrDb, episodeSlots,
// updatePolicy ("external", "always", "every_s", "model"), gainPolicy ("external", "fixed", "model"); or
// model, a Model to make the env from.
class Env {
  constructor(options = {}) {
    const api = loadLibrary();
    if (options && options.threads !== undefined) throw new TypeError('threads is an option of VectorEnv, not Env');
    const model = modelHandle(options);
    const id = {};
    if (model) check(api, api.fn.isc3_env_create_from_model(model, id));
    else check(api, api.fn.isc3_env_create(envDef(api, options), id));
    this._api = api;
    this._id = { index: id.index, generation: id.generation };
    this._closed = false;
    try {
      this._init(api);
    } catch (e) {
      this.close();
      throw e;
    }
    finalizer.register(this, { destroy: api.fn.isc3_env_destroy, id: this._id }, this);
  }

  _init(api) {
    this._info = { struct_size: api.koffi.sizeof(api.types.Info) };
    this._uo = new Float32Array(UPDATE_OBS_DIM);
    this._go = new Float32Array(GAIN_OBS_DIM);
    this.spaces = {};
    for (let agent = 0; agent < AGENTS.length; agent++) {
      const size = api.koffi.sizeof(api.types.Space);
      const o = { struct_size: size }, a = { struct_size: size };
      check(api, api.fn.isc3_env_spec(this._id, agent, o, a));
      this.spaces[AGENTS[agent]] = { observation: spaceObject(o), action: spaceObject(a) };
    }
    const hz = [null];
    check(api, api.fn.isc3_env_slot_hz(this._id, hz));
    this.slotHz = hz[0];  // slots per second: one step is 1 / slotHz s (the render frame rate)
  }

  // Slots of the current episode ([episode] length_slots, or the episodeSlots override).
  get episodeSlots() {
    const out = [null];
    check(this._api, this._api.fn.isc3_env_episode_slots(this._id, out));
    return Number(out[0]);
  }

  get closed() {
    return this._closed;
  }

  // A new episode from `seed`; returns the update agent's observation (Float32Array(3): m_i, tau_i, sigma^2).
  reset(seed = 0) {
    check(this._api, this._api.fn.isc3_env_reset(this._id, checkSeed(seed), this._uo));
    return Float32Array.from(this._uo);
  }

  // Phase 1: the update action a (0 or 1); returns the gain agent's observation of this slot
  // (Float32Array(5): dx (3, mm), delivered, sigma^2).
  stepUpdate(a) {
    check(this._api, this._api.fn.isc3_env_step_update(this._id, updateAction(a), this._go));
    return Float32Array.from(this._go);
  }

  // Phase 2: the gain action k in [-1, 1]; moves the robot one slot. Returns { updateObs, info }.
  stepGain(k) {
    check(this._api, this._api.fn.isc3_env_step_gain(this._id, gainAction(k), this._info, this._uo));
    return { updateObs: Float32Array.from(this._uo), info: infoObject(this._info) };
  }

  // Both phases (k applied without seeing this slot's gain observation); atomic: a refused step changes
  // nothing. Returns { updateObs, gainObs, info }.
  step(a, k) {
    check(this._api, this._api.fn.isc3_env_step(this._id, updateAction(a), gainAction(k), this._info, this._uo, this._go));
    return { updateObs: Float32Array.from(this._uo), gainObs: Float32Array.from(this._go), info: infoObject(this._info) };
  }

  // The gain agent's observation before the next slot's packet (for parallel-agent views).
  nextGainObs() {
    const out = new Float32Array(GAIN_OBS_DIM);
    check(this._api, this._api.fn.isc3_env_next_gain_obs(this._id, out));
    return out;
  }

  // An off-screen frame of the current state: { width, height, data } with data a Uint8Array of
  // width * height * 3 bytes, RGB, rows top-down. width, height in [16, 8192]; needs a reset.
  render(width = 640, height = 480) {
    width = checkInt(width, 'render width', 16, 8192);
    height = checkInt(height, 'render height', 16, 8192);
    const data = new Uint8Array(width * height * 3);
    check(this._api, this._api.fn.isc3_env_render(this._id, data, width, height));
    return { width, height, data };
  }

  // Destroys the environment (again: nothing). Calls after close throw Isc3Error STALE_HANDLE.
  close() {
    if (this._closed) return;
    this._closed = true;
    finalizer.unregister(this);
    check(this._api, this._api.fn.isc3_env_destroy(this._id));
  }
}

// ------------------------------------------------------------------ VectorEnv

// n environments stepped on `threads` worker threads of the library (default: min(n, CPU count)). Env i is
// seeded seed + i; when it ends its row already holds its next episode's first observation (auto-reset,
// seed + i + n * episode count) and its info the final slot. Observations are row-major Float32Arrays
// (n x 3, n x 5); actions are arrays or typed arrays of n. Options: those of Env (model included) and threads.
class VectorEnv {
  constructor(n, options = {}) {
    const api = loadLibrary();
    n = checkInt(n, 'n', 1, 65536);
    const cpus = require('os').cpus().length || 1;
    const threads = checkInt(options && options.threads !== undefined ? options.threads : Math.max(1, Math.min(n, cpus)),
      'threads', 1, 256);
    const model = modelHandle(options);
    const id = {};
    if (model) check(api, api.fn.isc3_vec_create_from_model(model, n, threads, id));
    else check(api, api.fn.isc3_vec_create(envDef(api, Object.assign({}, options, { threads: undefined })), n, threads, id));
    this._api = api;
    this._id = { index: id.index, generation: id.generation };
    this._closed = false;
    finalizer.register(this, { destroy: api.fn.isc3_vec_destroy, id: this._id }, this);
    const size = [null];
    check(api, api.fn.isc3_vec_size(this._id, size));
    this.numEnvs = size[0];
    this._infoSize = api.koffi.sizeof(api.types.Info);
    this._info = Buffer.alloc(this._infoSize * this.numEnvs);
    this._info.writeUInt32LE(this._infoSize, 0);
    this._uo = new Float32Array(this.numEnvs * UPDATE_OBS_DIM);
    this._go = new Float32Array(this.numEnvs * GAIN_OBS_DIM);
    this._a = new Int32Array(this.numEnvs);
    this._k = new Float32Array(this.numEnvs);
  }

  get closed() {
    return this._closed;
  }

  _actions(values, out, convert, what) {
    if (!(Array.isArray(values) || (ArrayBuffer.isView(values) && !(values instanceof DataView)))) {
      throw new TypeError(`${what}: actions must be an array or a typed array of ${this.numEnvs}, got ${typeof values}`);
    }
    if (values.length !== this.numEnvs) {
      throw new Isc3Error(Status.INVALID_ARGUMENT, `${what}: ${values.length} actions for ${this.numEnvs} environments`);
    }
    for (let i = 0; i < values.length; i++) out[i] = convert(values[i], `${what}: action ${i}`);
  }

  _results() {
    const n = this.numEnvs, T = this._api.types.Info, koffi = this._api.koffi;
    const infos = new Array(n);
    const rewardUpdate = new Float64Array(n), rewardGain = new Float64Array(n);
    const terminated = new Array(n), truncated = new Array(n);
    for (let i = 0; i < n; i++) {
      const info = infoObject(koffi.decode(this._info, i * this._infoSize, T));
      infos[i] = info;
      rewardUpdate[i] = info.rewardUpdate;
      rewardGain[i] = info.rewardGain;
      terminated[i] = info.terminated;
      truncated[i] = info.truncated;
    }
    return { updateObs: Float32Array.from(this._uo), rewardUpdate, rewardGain, terminated, truncated, infos };
  }

  // Resets env i with seed + i; returns the update observations (Float32Array(n * 3)).
  reset(seed = 0) {
    check(this._api, this._api.fn.isc3_vec_reset(this._id, checkSeed(seed), this._uo));
    return Float32Array.from(this._uo);
  }

  // Phase 1 for every env: n update actions; returns this slot's gain observations (Float32Array(n * 5)).
  stepUpdate(a) {
    this._actions(a, this._a, updateAction, 'stepUpdate');
    check(this._api, this._api.fn.isc3_vec_step_update(this._id, this._a, this._go));
    return Float32Array.from(this._go);
  }

  // Phase 2: n gain actions; returns { updateObs, rewardUpdate, rewardGain, terminated, truncated, infos }.
  stepGain(k) {
    this._actions(k, this._k, gainAction, 'stepGain');
    check(this._api, this._api.fn.isc3_vec_step_gain(this._id, this._k, this._info, this._uo));
    return this._results();
  }

  // Both phases; returns what stepGain does and gainObs (this slot's gain observations).
  step(a, k) {
    this._actions(a, this._a, updateAction, 'step');
    this._actions(k, this._k, gainAction, 'step');
    check(this._api, this._api.fn.isc3_vec_step(this._id, this._a, this._k, this._info, this._uo, this._go));
    return Object.assign(this._results(), { gainObs: Float32Array.from(this._go) });
  }

  close() {
    if (this._closed) return;
    this._closed = true;
    finalizer.unregister(this);
    check(this._api, this._api.fn.isc3_vec_destroy(this._id));
  }
}

module.exports = {
  Env, VectorEnv, Model, Isc3Error, LibraryNotFoundError, Status, AGENTS, UPDATE_OBS_DIM, GAIN_OBS_DIM, ABI_VERSION,
  UPDATE_POLICIES, GAIN_POLICIES, LIBRARY_ENV, findLibrary, sourceTreeLibrary, installPrefixLibraries, loadLibrary,
  libraryPath, version,
};
