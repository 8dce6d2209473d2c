// TypeScript declarations of isc3 for Node.js (index.js). Units: mm, mm^2, slots, dB, 1/s (docs/capi.md).

/** The C status codes (isc3_status). */
export declare const Status: Readonly<{
  OK: 0;
  INVALID_ARGUMENT: 1;
  STALE_HANDLE: 2;
  ABI_MISMATCH: 3;
  CONFIG: 4;
  IO: 5;
  STATE: 6;
  INTERNAL: 7;
}>;
export type StatusCode = 0 | 1 | 2 | 3 | 4 | 5 | 6 | 7;

/** A failed isc3 call: the C status and the library's message (naming the call, argument or config key). */
export declare class Isc3Error extends Error {
  constructor(status: StatusCode, message: string);
  readonly name: 'Isc3Error';
  /** The C status code (see Status). */
  readonly status: StatusCode;
  /** "invalid argument", "stale handle", "ABI mismatch", "configuration", "I/O", "state" or "internal". */
  readonly statusName: string;
  /** The library's message, without the status suffix of `message`. */
  readonly detail: string;
}

/** libisc3.so is in none of the places findLibrary looks; the message lists them. */
export declare class LibraryNotFoundError extends Error {
  readonly name: 'LibraryNotFoundError';
}

export declare const AGENTS: readonly ['update', 'gain'];
export type Agent = 'update' | 'gain';
export declare const UPDATE_OBS_DIM: 3;
export declare const GAIN_OBS_DIM: 5;
export declare const ABI_VERSION: 3;
export declare const UPDATE_POLICIES: readonly ['external', 'always', 'every_s', 'model'];
export declare const GAIN_POLICIES: readonly ['external', 'fixed', 'model'];
export declare const LIBRARY_ENV: 'ISC3_LIBRARY';

export type UpdatePolicy = 'external' | 'always' | 'every_s' | 'model';
export type GainPolicy = 'external' | 'fixed' | 'model';
/** A seed: a non-negative safe integer or a bigint in [0, 2^64 - 1]. */
export type Seed = number | bigint;
/** An update action: 0 or 1 (1 = send); true / false too. */
export type UpdateAction = 0 | 1 | boolean | number;
/** A gain action k in [-1, 1] (clipped; K = K_max (1 + k) / 2): a number or an array of one. */
export type GainAction = number | ArrayLike<number>;

/** The definition of an environment: the options of Model, and of Env and VectorEnv without a model. */
export interface ModelOptions {
  /** TOML text (`isc3 config --defaults`); not with configPath. */
  configToml?: string | null;
  /** A TOML file (at most 1 MiB). */
  configPath?: string | null;
  /** A fixed PSNR (dB, in [-20, 120]) for every episode, overriding [env] psnr_mode. */
  psnrDb?: number | null;
  /** Slots per episode, overriding [episode] length_slots. */
  episodeSlots?: number | null;
  updatePolicy?: UpdatePolicy | null;
  gainPolicy?: GainPolicy | null;
}

export interface EnvOptions extends ModelOptions {
  /** A Model to make the env from, instead of the definition's options (giving both is a TypeError). */
  model?: Model | null;
}

export interface VectorEnvOptions extends EnvOptions {
  /** Worker threads in [1, 256]; default min(n, CPU count). */
  threads?: number;
}

export interface Space {
  /** e.g. "update.observation". */
  name: string;
  dtype: 'float32' | 'int32';
  discrete: boolean;
  /** Number of values 0 .. n-1 (discrete spaces only). */
  n?: number;
  shape: number[];
  /** Per-element bounds in the element's unit; -Infinity / Infinity where unbounded. */
  low: number[];
  high: number[];
}

export interface AgentSpaces {
  observation: Space;
  action: Space;
}

/** What happened in one slot (isc3_step_info). Positions in Panda-space mm. */
export interface StepInfo {
  /** Applied update decision (forced to 1 in warm-up). */
  a: number;
  /** Index in the episode, from 0. */
  slot: number;
  delivered: boolean;
  warmup: boolean;
  terminated: boolean;
  truncated: boolean;
  /** The physics produced NaN/Inf; the episode was cut (truncated). */
  fault: boolean;
  /** r_i of the update agent (mm^2, docs/env.md). */
  rewardUpdate: number;
  /** -Huber(e_mm) of the gain agent (mm^2). */
  rewardGain: number;
  /** Control error ||hand - sensed target|| (mm). */
  eMm: number;
  /** Applied gain K (1/s). */
  gainK: number;
  /** Duty cycle of the episode so far, in [0, 1]. */
  dc: number;
  /** Noise variance per axis (mm^2). */
  sigma2Mm2: number;
  psnrDb: number;
  /** Sensed target (mm). */
  xHatB: [number, number, number];
  /** Rx reconstruction (mm). */
  xTilde: [number, number, number];
  /** Hand after the slot (mm). */
  xBar: [number, number, number];
}

export interface Frame {
  width: number;
  height: number;
  /** width * height * 3 bytes, RGB, rows top-down. */
  data: Uint8Array;
}

/**
 * One definition read once (config, trajectories, learned weights) and shared, immutable, by every env made
 * from it: `new Env({ model })`, `new VectorEnv(n, { model })`; they play bit for bit like envs made from
 * the same options. close() may come at any time: the envs already made keep working (the library counts
 * them); a new env from a closed model throws Isc3Error with Status.STALE_HANDLE.
 */
export declare class Model {
  constructor(options?: ModelOptions);
  readonly closed: boolean;
  /** Destroys the model (again: nothing); its envs keep working. */
  close(): void;
}

/** One environment: two-phase slots (stepUpdate then stepGain) or step for both. */
export declare class Env {
  constructor(options?: EnvOptions);
  /** Observation and action spaces of each agent. */
  readonly spaces: Record<Agent, AgentSpaces>;
  /** Slots per second ([time] slot_hz): one step is 1 / slotHz s. */
  readonly slotHz: number;
  /** Slots of the current episode. */
  readonly episodeSlots: number;
  readonly closed: boolean;
  /** A new episode; the update agent's observation [m_i, tau_i (slots), sigma^2 (mm^2)]. */
  reset(seed?: Seed): Float32Array;
  /** Phase 1: the update action; the gain agent's observation [dx (3, mm), delivered, sigma^2 (mm^2)]. */
  stepUpdate(a: UpdateAction): Float32Array;
  /** Phase 2: the gain action; the robot moves one slot. */
  stepGain(k: GainAction): { updateObs: Float32Array; info: StepInfo };
  /** Both phases, atomically (a refused step changes nothing). */
  step(a: UpdateAction, k: GainAction): { updateObs: Float32Array; gainObs: Float32Array; info: StepInfo };
  /** The gain agent's observation before the next slot's packet. */
  nextGainObs(): Float32Array;
  /** An off-screen RGB frame (OSMesa) of the current state; width, height in [16, 8192]; needs a reset. */
  render(width?: number, height?: number): Frame;
  /** Destroys the environment; later calls throw Isc3Error with Status.STALE_HANDLE. */
  close(): void;
}

export interface VectorStep {
  /** n x 3, row-major; an env that ended already holds its next episode's first observation. */
  updateObs: Float32Array;
  rewardUpdate: Float64Array;
  rewardGain: Float64Array;
  terminated: boolean[];
  truncated: boolean[];
  /** The slot of each env (its final slot when it ended). */
  infos: StepInfo[];
}

/** n environments on the library's thread pool; env i is seeded seed + i, auto-reset. */
export declare class VectorEnv {
  constructor(n: number, options?: VectorEnvOptions);
  readonly numEnvs: number;
  readonly closed: boolean;
  /** n x 3 update observations, row-major. */
  reset(seed?: Seed): Float32Array;
  /** n update actions; this slot's n x 5 gain observations. */
  stepUpdate(a: ArrayLike<UpdateAction>): Float32Array;
  stepGain(k: ArrayLike<number>): VectorStep;
  step(a: ArrayLike<UpdateAction>, k: ArrayLike<number>): VectorStep & { gainObs: Float32Array };
  close(): void;
}

export interface FindOptions {
  env?: Record<string, string | undefined>;
  packageDir?: string;
  prefixes?: string[];
  systemLookup?: (name: string) => boolean;
}

/** Where the library would be loaded from, without loading it. */
export declare function findLibrary(options?: FindOptions): {
  path: string;
  where: 'ISC3_LIBRARY' | 'source tree' | 'install prefix' | 'system';
};
/** <packageDir>/../../build/lib/libisc3.so. */
export declare function sourceTreeLibrary(packageDir?: string): string;
/** lib/, lib/<multiarch>/ and lib64/ under each prefix (default: node's prefix and /usr/local). */
export declare function installPrefixLibraries(prefixes?: string[]): string[];
/** Loads the library (once; a path loads that one instead) and checks its ABI version. */
export declare function loadLibrary(path?: string): {
  path: string;
  where: string;
  fn: Record<string, (...args: any[]) => any>;
};
export declare function libraryPath(): string;
export declare function version(): { major: number; minor: number; patch: number; abi: number };
