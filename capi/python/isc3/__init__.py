"""isc3: Python binding (ctypes) of the ISC3 teleoperation environment's C ABI.

Two views on one environment (see docs/python.md):

* ``ParallelEnv``: PettingZoo-Parallel style, agents ``"update"`` (Tx: send or not) and ``"gain"``
  (Rx: control gain), ``reset(seed, options) -> (obs, infos)``,
  ``step(actions) -> (obs, rewards, terminations, truncations, infos)``.
* ``SingleAgentEnv``: Gymnasium style for one agent, the other played by a built-in policy,
  ``reset(*, seed=None, options=None) -> (obs, info)``, ``step(a) -> (obs, r, terminated, truncated, info)``.
* ``VectorEnv``: n environments stepped on the library's thread pool, two-phase like the C ABI, with
  auto-reset; env i equals a single env seeded seed + i.

numpy is optional: observations are numpy float32 arrays when numpy imports, else lists.
The shared library is found through ``ISC3_LIBRARY``, then next to the source tree's build/lib.
"""
from __future__ import annotations

import ctypes as C
import math
import numbers
import os
import random
from pathlib import Path

try:  # optional
    import numpy as _np
except ImportError:  # pragma: no cover - exercised when numpy is absent
    _np = None

__all__ = ["Isc3Error", "InvalidArgument", "StaleHandle", "ConfigError", "IoError", "StateError", "ParallelEnv", "SingleAgentEnv", "VectorEnv", "Box", "Discrete", "version", "load_library"]

ABI_VERSION = 2
PSNR_FROM_CONFIG = -1e9
UPDATE_POLICIES = ("external", "always", "every_s", "model")
GAIN_POLICIES = ("external", "fixed", "model")
UPDATE_OBS_DIM, GAIN_OBS_DIM = 3, 5
AGENTS = ("update", "gain")

_STATUS = {
    0: "ok", 1: "invalid argument", 2: "stale handle", 3: "ABI mismatch", 4: "configuration",
    5: "I/O", 6: "state", 7: "internal",
}


class Isc3Error(RuntimeError):
    """A failed isc3 call: ``status`` is the C status code, the message says what and where."""

    def __init__(self, status: int, message: str):
        super().__init__(f"{message} [{_STATUS.get(status, status)}]")
        self.status = status


class InvalidArgument(Isc3Error, ValueError):
    """ISC3_ERR_INVALID_ARGUMENT: a value out of range, NaN, a wrong number of actions."""


class StaleHandle(Isc3Error):
    """ISC3_ERR_STALE_HANDLE: the environment was closed."""


class ConfigError(Isc3Error, ValueError):
    """ISC3_ERR_CONFIG: a bad configuration (key, value, range)."""


class IoError(Isc3Error, OSError):
    """ISC3_ERR_IO: a file missing, unreadable or corrupt."""


class StateError(Isc3Error):
    """ISC3_ERR_STATE: a call not valid now (step before reset, after the end)."""


_ERRORS = {1: InvalidArgument, 2: StaleHandle, 4: ConfigError, 5: IoError, 6: StateError}


def _error(status: int, message: str) -> Isc3Error:
    return _ERRORS.get(status, Isc3Error)(status, message)


class _Id(C.Structure):
    _fields_ = [("index", C.c_uint32), ("generation", C.c_uint32)]


class _Def(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("abi_version", C.c_int32), ("config_toml", C.c_char_p),
                ("config_path", C.c_char_p), ("psnr_db", C.c_double), ("episode_slots", C.c_int64),
                ("update_policy", C.c_char_p), ("gain_policy", C.c_char_p)]


class _Space(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("name", C.c_char * 32), ("dtype", C.c_int32),
                ("discrete", C.c_int32), ("n", C.c_int64), ("ndim", C.c_int32), ("shape", C.c_int64 * 4),
                ("low", C.c_double * 8), ("high", C.c_double * 8)]


class _Info(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("a", C.c_int32), ("slot", C.c_int64), ("delivered", C.c_int32),
                ("warmup", C.c_int32), ("terminated", C.c_int32), ("truncated", C.c_int32), ("fault", C.c_int32),
                ("reserved", C.c_int32),
                ("reward_update", C.c_double), ("reward_gain", C.c_double), ("e_mm", C.c_double),
                ("gain_K", C.c_double), ("dc", C.c_double), ("sigma2_mm2", C.c_double), ("psnr_db", C.c_double),
                ("x_hat_b", C.c_double * 3), ("x_tilde", C.c_double * 3), ("x_bar", C.c_double * 3)]


class _Version(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("major", C.c_int32), ("minor", C.c_int32), ("patch", C.c_int32),
                ("abi", C.c_int32)]


_lib = None


def load_library(path: str | None = None):
    """Loads libisc3 (once). Order: ``path``, ``$ISC3_LIBRARY``, the source tree's build/lib."""
    global _lib
    if _lib is not None and path is None:
        return _lib
    candidates = [path, os.environ.get("ISC3_LIBRARY"),
                  str(Path(__file__).resolve().parents[3] / "build" / "lib" / "libisc3.so")]
    errors = []
    for cand in candidates:
        if not cand:
            continue
        try:
            lib = C.CDLL(cand)
            break
        except OSError as e:
            errors.append(f"{cand}: {e}")
    else:
        raise OSError("cannot load libisc3: " + "; ".join(errors or ["set ISC3_LIBRARY"]))
    st = C.c_int
    sig = {
        "isc3_version": ([], _Version),
        "isc3_last_error": ([], C.c_char_p),
        "isc3_env_create": ([C.POINTER(_Def), C.POINTER(_Id)], st),
        "isc3_env_destroy": ([_Id], st),
        "isc3_env_is_valid": ([_Id], C.c_int),
        "isc3_env_spec": ([_Id, C.c_int, C.POINTER(_Space), C.POINTER(_Space)], st),
        "isc3_env_reset": ([_Id, C.c_uint64, C.POINTER(C.c_float)], st),
        "isc3_env_step_update": ([_Id, C.c_int32, C.POINTER(C.c_float)], st),
        "isc3_env_step_gain": ([_Id, C.c_float, C.POINTER(_Info), C.POINTER(C.c_float)], st),
        "isc3_env_episode_slots": ([_Id, C.POINTER(C.c_int64)], st),
        "isc3_env_slot_hz": ([_Id, C.POINTER(C.c_double)], st),
        "isc3_env_next_gain_obs": ([_Id, C.POINTER(C.c_float)], st),
        "isc3_env_step": ([_Id, C.c_int32, C.c_float, C.POINTER(_Info), C.POINTER(C.c_float), C.POINTER(C.c_float)],
                          st),
        "isc3_env_render": ([_Id, C.POINTER(C.c_uint8), C.c_int32, C.c_int32], st),
        "isc3_vec_create": ([C.POINTER(_Def), C.c_int32, C.c_int32, C.POINTER(_Id)], st),
        "isc3_vec_destroy": ([_Id], st),
        "isc3_vec_size": ([_Id, C.POINTER(C.c_int32)], st),
        "isc3_vec_reset": ([_Id, C.c_uint64, C.POINTER(C.c_float)], st),
        "isc3_vec_step_update": ([_Id, C.POINTER(C.c_int32), C.POINTER(C.c_float)], st),
        "isc3_vec_step_gain": ([_Id, C.POINTER(C.c_float), C.POINTER(_Info), C.POINTER(C.c_float)], st),
        "isc3_vec_step": ([_Id, C.POINTER(C.c_int32), C.POINTER(C.c_float), C.POINTER(_Info), C.POINTER(C.c_float),
                           C.POINTER(C.c_float)], st),
    }
    for name, (args, res) in sig.items():
        fn = getattr(lib, name)
        fn.argtypes, fn.restype = args, res
    v = lib.isc3_version()
    if v.abi != ABI_VERSION or v.struct_size != C.sizeof(_Version):
        raise Isc3Error(3, f"libisc3 ABI {v.abi}, this binding expects {ABI_VERSION}")
    _lib = lib
    return lib


def version() -> tuple:
    v = load_library().isc3_version()
    return (v.major, v.minor, v.patch)


def _check(status: int) -> None:
    if status != 0:
        raise _error(status, _lib.isc3_last_error().decode("utf-8", "replace"))


def _int(x, what, lo, hi):
    """x as a Python int in [lo, hi]: TypeError for a non-integer type, ValueError out of range."""
    if isinstance(x, bool) or not isinstance(x, numbers.Integral):
        if _np is not None and isinstance(x, _np.ndarray) and x.shape == () and x.dtype.kind in "iu":
            x = x.item()
        else:
            raise TypeError(f"{what} must be an int, got {type(x).__name__} {x!r}")
    x = int(x)
    if not lo <= x <= hi:
        raise InvalidArgument(1, f"{what} = {x} is out of range [{lo}, {hi}]")
    return x


def _seed(seed):
    return _int(seed, "seed", 0, 2**64 - 1)


class _SeedSequence:
    """Gymnasium's reset semantics: reset(seed=s) seeds a generator once and plays seed s; reset()
    plays the next seed drawn from it (a generator seeded from the OS when never seeded)."""

    def __init__(self):
        self._rng = None

    def next(self, seed):
        if seed is not None:
            seed = _seed(seed)
            self._rng = random.Random(seed)
            return seed
        if self._rng is None:
            self._rng = random.Random()
        return self._rng.getrandbits(64)


def _array(buf, n):
    vals = [float(buf[i]) for i in range(n)]
    return _np.asarray(vals, dtype=_np.float32) if _np is not None else vals


class Box:
    """A continuous space (Gymnasium-like): low, high, shape, dtype name."""

    def __init__(self, low, high, shape, dtype="float32"):
        self.low, self.high, self.shape, self.dtype = tuple(low), tuple(high), tuple(shape), dtype

    def contains(self, x) -> bool:
        vals = list(x) if not isinstance(x, (int, float)) else [x]
        if len(vals) != self.shape[0]:
            return False
        return all(math.isfinite(float(v)) and lo <= float(v) <= hi for v, lo, hi in zip(vals, self.low, self.high))

    def sample(self, rng):
        """A random element, drawn with ``rng`` (a ``random.Random``)."""
        out = [rng.uniform(max(lo, -1e3), min(hi, 1e3)) for lo, hi in zip(self.low, self.high)]
        return _np.asarray(out, dtype=_np.float32) if _np is not None else out

    def __repr__(self):
        return f"Box(shape={self.shape}, dtype={self.dtype})"


class Discrete:
    """A discrete space {0, ..., n-1}."""

    def __init__(self, n):
        self.n, self.shape, self.dtype = int(n), (), "int64"

    def contains(self, x) -> bool:
        try:
            return float(x) == int(x) and 0 <= int(x) < self.n
        except (TypeError, ValueError):
            return False

    def sample(self, rng):
        return rng.randrange(self.n)

    def __repr__(self):
        return f"Discrete({self.n})"


def _space(s: _Space):
    if s.discrete:
        return Discrete(s.n)
    d = s.shape[0]
    return Box([s.low[i] for i in range(d)], [s.high[i] for i in range(d)], (d,))


def _text(x, what):
    if not isinstance(x, (str, os.PathLike)):
        raise TypeError(f"{what} must be a str, got {type(x).__name__}")
    return os.fspath(x).encode()


def _env_def(config_toml, config_path, psnr_db, episode_slots, update_policy=None, gain_policy=None):
    """An isc3_env_def (filled here, like the header's inline isc3_default_env_def, so that the library
    checks this binding's layout) and the byte strings it points to (keep them alive)."""
    load_library()
    d = _Def()
    d.struct_size, d.abi_version, d.psnr_db = C.sizeof(_Def), ABI_VERSION, PSNR_FROM_CONFIG
    keep = []
    if config_toml is not None:
        keep.append(_text(config_toml, "config_toml"))
        d.config_toml = keep[-1]
    if config_path is not None:
        keep.append(_text(config_path, "config_path"))
        d.config_path = keep[-1]
    if psnr_db is not None:
        if isinstance(psnr_db, bool) or not isinstance(psnr_db, numbers.Real):
            raise TypeError(f"psnr_db must be a number, got {type(psnr_db).__name__}")
        d.psnr_db = float(psnr_db)
    if episode_slots is not None:
        d.episode_slots = _int(episode_slots, "episode_slots", 1, 100_000_000)
    for field, value, names in (("update_policy", update_policy, UPDATE_POLICIES),
                                ("gain_policy", gain_policy, GAIN_POLICIES)):
        if value is None:
            continue
        if value not in names:
            raise ValueError(f"{field} must be one of {', '.join(names)}; got {value!r}")
        keep.append(value.encode())
        setattr(d, field, keep[-1])
    return d, keep


def _info_dict(i):
    return {"slot": i.slot, "a": i.a, "delivered": bool(i.delivered), "warmup": bool(i.warmup),
            "e_mm": i.e_mm, "K": i.gain_K, "dc": i.dc, "sigma2_mm2": i.sigma2_mm2, "psnr_db": i.psnr_db,
            "fault": bool(i.fault), "x_hat_b": tuple(i.x_hat_b), "x_tilde": tuple(i.x_tilde),
            "x_bar": tuple(i.x_bar)}


class _Owner:
    """Owns one C object (``self.id``); ``close()`` destroys it once, and so does the finaliser. The
    id stays: a call after close (from any thread) is refused by the library as a stale handle."""

    id = None
    _closed = False

    def _destroy(self):
        raise NotImplementedError

    def close(self):
        if self._closed or self.id is None or _lib is None:
            return
        self._closed = True
        self._destroy()

    def __del__(self):
        try:
            self.close()
        except Exception:  # never raise from a finaliser
            pass


class _Handle(_Owner):
    """Owns one C environment."""

    def __init__(self, config_toml=None, config_path=None, psnr_db=None, episode_slots=None, update_policy=None,
                 gain_policy=None):
        lib = load_library()
        d, self._keep = _env_def(config_toml, config_path, psnr_db, episode_slots, update_policy, gain_policy)
        eid = _Id()
        _check(lib.isc3_env_create(C.byref(d), C.byref(eid)))
        self.id = eid  # owned only once created
        self.uo = (C.c_float * UPDATE_OBS_DIM)()
        self.go = (C.c_float * GAIN_OBS_DIM)()
        self.info = _Info()
        self.info.struct_size = C.sizeof(_Info)
        self.spaces = {}
        for i, agent in enumerate(AGENTS):
            o, a = _Space(), _Space()
            o.struct_size = a.struct_size = C.sizeof(_Space)
            _check(lib.isc3_env_spec(self.id, i, C.byref(o), C.byref(a)))
            self.spaces[agent] = (_space(o), _space(a))
        hz = C.c_double()
        _check(lib.isc3_env_slot_hz(self.id, C.byref(hz)))
        self.slot_hz = hz.value

    def _destroy(self):
        _check(_lib.isc3_env_destroy(self.id))

    def reset(self, seed):
        _check(_lib.isc3_env_reset(self.id, C.c_uint64(_seed(seed)), self.uo))
        return _array(self.uo, UPDATE_OBS_DIM)

    def step(self, a, k):
        """Both phases, atomically (a refused call changes nothing): (gain_obs, update_obs, info)."""
        _check(_lib.isc3_env_step(self.id, a, k, C.byref(self.info), self.uo, self.go))
        return _array(self.go, GAIN_OBS_DIM), _array(self.uo, UPDATE_OBS_DIM), self.info

    def next_gain_obs(self):
        """The gain agent's view of the Rx before the next slot's packet (computed by the library)."""
        buf = (C.c_float * GAIN_OBS_DIM)()
        _check(_lib.isc3_env_next_gain_obs(self.id, buf))
        return _array(buf, GAIN_OBS_DIM)

    def step_update(self, a):
        _check(_lib.isc3_env_step_update(self.id, a, self.go))
        return _array(self.go, GAIN_OBS_DIM)

    def step_gain(self, k):
        _check(_lib.isc3_env_step_gain(self.id, k, C.byref(self.info), self.uo))
        return _array(self.uo, UPDATE_OBS_DIM), self.info

    def render(self, width, height):
        width, height = _int(width, "render width", 16, 8192), _int(height, "render height", 16, 8192)
        buf = (C.c_uint8 * (width * height * 3))()
        _check(_lib.isc3_env_render(self.id, buf, int(width), int(height)))
        if _np is not None:
            return _np.frombuffer(bytes(buf), dtype=_np.uint8).reshape(height, width, 3)
        return bytes(buf)

    def info_dict(self):
        return _info_dict(self.info)


def _to_int_action(a):
    """An update action: 0 or 1 (bool, int or a numpy integer/scalar array)."""
    if _np is not None and isinstance(a, _np.ndarray):
        if a.size != 1:
            raise ValueError(f"update action must be a scalar, got shape {a.shape}")
        a = a.reshape(()).item()
    if isinstance(a, bool):
        return int(a)
    if isinstance(a, numbers.Real) and not isinstance(a, numbers.Integral):
        if not float(a).is_integer():
            raise ValueError(f"update action = {a!r} is not 0 or 1")
        a = int(a)
    if not isinstance(a, numbers.Integral):
        raise TypeError(f"update action must be 0 or 1, got {type(a).__name__} {a!r}")
    if int(a) not in (0, 1):
        raise InvalidArgument(1, f"update action a = {int(a)} is not 0 or 1")
    return int(a)


def _to_float_action(k):
    """A gain action: a finite number or a length-1 sequence of one."""
    if isinstance(k, (str, bytes)):
        raise TypeError(f"gain action must be a number or a length-1 array, got {type(k).__name__}")
    if _np is not None and isinstance(k, _np.ndarray):
        if k.size != 1:
            raise ValueError(f"gain action must have shape (1,), got {k.shape}")
        k = k.reshape(()).item()
    elif hasattr(k, "__len__"):
        if len(k) != 1:
            raise ValueError(f"gain action must have shape (1,), got length {len(k)}")
        k = k[0]
    if isinstance(k, bool) or not isinstance(k, numbers.Real):
        raise TypeError(f"gain action must be a number, got {type(k).__name__} {k!r}")
    k = float(k)
    if not math.isfinite(k):
        raise InvalidArgument(1, f"gain action k = {k} is NaN or infinite")
    return k


def _check_render_mode(render_mode, render_size):
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
    try:
        w, h = render_size
    except (TypeError, ValueError):
        raise TypeError(f"render_size must be (width, height), got {render_size!r}") from None
    return render_mode, (_int(w, "render width", 16, 8192), _int(h, "render height", 16, 8192))


class ParallelEnv:
    """PettingZoo-Parallel-style view: both agents act every step.

    The gain agent's observation returned by ``step``/``reset`` is the Rx state *before* the next slot's
    packet: [x̃ - x̄ (3, mm), whether a packet arrived in the last slot, σ²]; its action applies in the
    next slot after the update decision. (The exact same-slot observation needs the two-phase
    calls, which ``SingleAgentEnv`` and the C API offer.)
    """

    metadata = {"name": "isc3_teleop_v0", "render_modes": ["rgb_array"], "render_fps": 120}
    possible_agents = list(AGENTS)

    def __init__(self, config_toml=None, *, config_path=None, psnr_db=None, episode_slots=None,
                 render_mode=None, render_size=(640, 480)):
        self.render_mode, self.render_size = _check_render_mode(render_mode, render_size)
        self._h = _Handle(config_toml, config_path, psnr_db, episode_slots)
        self.metadata = dict(type(self).metadata, render_fps=self._h.slot_hz)  # one step is one slot
        self._seeds = _SeedSequence()
        self.agents = []
        self._gain_obs = None

    @property
    def unwrapped(self):
        """The env itself (PettingZoo's wrappers and checkers ask for it)."""
        return self

    def observation_space(self, agent):
        return self._h.spaces[_agent(agent)][0]

    def action_space(self, agent):
        return self._h.spaces[_agent(agent)][1]

    def reset(self, seed=None, options=None):
        uo = self._h.reset(self._seeds.next(seed))
        self.agents = list(AGENTS)
        self._gain_obs = self._h.next_gain_obs()  # before the first slot: [0, 0, 0, 0, σ²]
        obs = {"update": uo, "gain": self._gain_obs}
        return obs, {a: {} for a in self.agents}

    def step(self, actions):
        if not self.agents:
            raise StateError(6, "step after the episode ended or before reset(): call reset()")
        if not isinstance(actions, dict):
            raise TypeError(f"actions must be a dict {{agent: action}}, got {type(actions).__name__}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise InvalidArgument(1, f"actions missing for agents {missing}")
        unknown = [a for a in actions if a not in AGENTS]
        if unknown:
            raise InvalidArgument(1, f"actions for unknown agents {unknown} (agents: {list(AGENTS)})")
        a, k = _to_int_action(actions["update"]), _to_float_action(actions["gain"])
        _, uo, info = self._h.step(a, k)  # atomic: a refused step changes nothing
        # The gain agent next sees this slot's Rx state relative to the moved hand.
        self._gain_obs = self._h.next_gain_obs()
        term, trunc = bool(info.terminated), bool(info.truncated)
        d = self._h.info_dict()
        obs = {"update": uo, "gain": self._gain_obs}
        rewards = {"update": float(info.reward_update), "gain": float(info.reward_gain)}
        terms = {a: term for a in AGENTS}
        truncs = {a: trunc for a in AGENTS}
        infos = {a: dict(d) for a in AGENTS}
        if term or trunc:
            self.agents = []
        return obs, rewards, terms, truncs, infos

    def render(self):
        """An (H, W, 3) uint8 array (bytes without numpy) of the current state: the arm and the last
        2 s of the pen's and hand's paths since rendering began. Needs a reset()."""
        if self.render_mode != "rgb_array":
            return None
        return self._h.render(*self.render_size)

    def close(self):
        self._h.close()


def _agent(agent):
    if agent not in AGENTS:
        raise ValueError(f"agent must be one of {list(AGENTS)}, got {agent!r}")
    return agent


class SingleAgentEnv:
    """Gymnasium-style view of one agent; the other agent is a built-in policy (``other_policy``, default
    "always" for the update agent and "fixed" for the gain agent; passed to the library through the
    definition, so any config text or file works). The gain agent here observes the exact same-slot
    observation (two-phase stepping)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 120}

    def __init__(self, agent="gain", config_toml=None, *, config_path=None, psnr_db=None, episode_slots=None,
                 other_policy=None, render_mode=None, render_size=(640, 480)):
        self.render_mode, self.render_size = _check_render_mode(render_mode, render_size)
        self.agent = _agent(agent)
        if other_policy is None:
            other_policy = "fixed" if agent == "update" else "always"
        builtin = GAIN_POLICIES if agent == "update" else UPDATE_POLICIES
        builtin = tuple(p for p in builtin if p not in ("external", "model"))
        if other_policy not in builtin:
            raise ValueError(f"other_policy for the {agent} agent must be one of {', '.join(builtin)}; "
                             f"got {other_policy!r}")
        policies = {"gain_policy": other_policy, "update_policy": "external"} if agent == "update" else \
            {"update_policy": other_policy, "gain_policy": "external"}
        self._h = _Handle(config_toml, config_path, psnr_db, episode_slots, **policies)
        self.metadata = dict(type(self).metadata, render_fps=self._h.slot_hz)
        self.observation_space, self.action_space = self._h.spaces[agent]
        self._seeds = _SeedSequence()
        self._needs_reset = True
        self._last_gain = None

    @property
    def unwrapped(self):
        """The env itself (Gymnasium's wrappers and checkers ask for it)."""
        return self

    def reset(self, *, seed=None, options=None):
        uo = self._h.reset(self._seeds.next(seed))
        self._needs_reset = False
        if self.agent == "update":
            return uo, {}
        self._last_gain = self._h.step_update(1)  # the built-in update policy decides; a is ignored
        return self._last_gain, {}

    def step(self, action):
        if self._needs_reset:
            raise StateError(6, "step before reset() or after the episode ended")
        if self.agent == "update":
            uo, info = self._h.step(_to_int_action(action), 0.0)[1:]  # built-in gain policy decides
            obs = uo
            reward = float(info.reward_update)
        else:
            uo, info = self._h.step_gain(_to_float_action(action))
            reward = float(info.reward_gain)
            obs = self._last_gain
        term, trunc = bool(info.terminated), bool(info.truncated)
        d = self._h.info_dict()
        if term or trunc:
            self._needs_reset = True
        elif self.agent == "gain":
            obs = self._last_gain = self._h.step_update(1)
        return obs, reward, term, trunc, d

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self._h.render(*self.render_size)

    def close(self):
        self._h.close()


class VectorEnv(_Owner):
    """n environments stepped together on the library's thread pool (``threads`` None = one per core, at
    most n).

    Two-phase like the C ABI: ``step_update(a)`` takes n update actions and returns the n gain
    observations of this slot (``(n, 5)``); ``step_gain(k)`` takes n gain actions, moves every robot one
    slot and returns ``(update_obs (n, 3), reward_update (n,), reward_gain (n,), terminated (n,),
    truncated (n,), infos)``; ``step(a, k)`` does both (k applied without seeing this slot's gain
    observation). Auto-reset: when env i ends, its flags say so, its info is the final slot and its
    observation row is already the first of its next episode. ``reset(seed)``: env i is seeded seed + i
    and equals a single env reset with seed + i. Arrays are numpy (float32, bool) when numpy imports,
    else lists of rows; ``infos`` is a list of n dicts.
    """

    def __init__(self, n, *, threads=None, config_toml=None, config_path=None, psnr_db=None, episode_slots=None):
        lib = load_library()
        n = _int(n, "n", 1, 65536)
        if threads is None:
            threads = max(1, min(n, os.cpu_count() or 1))
        threads = _int(threads, "threads", 1, 256)
        d, self._keep = _env_def(config_toml, config_path, psnr_db, episode_slots)
        vid = _Id()
        _check(lib.isc3_vec_create(C.byref(d), int(n), int(threads), C.byref(vid)))
        self.id = vid  # owned only once created
        size = C.c_int32()
        _check(lib.isc3_vec_size(self.id, C.byref(size)))
        self.num_envs = n = size.value
        self._uo = (C.c_float * (n * UPDATE_OBS_DIM))()
        self._go = (C.c_float * (n * GAIN_OBS_DIM))()
        self._a = (C.c_int32 * n)()
        self._k = (C.c_float * n)()
        self._info = (_Info * n)()
        self._info[0].struct_size = C.sizeof(_Info)

    def _rows(self, buf, dim):
        if _np is not None:
            return _np.ctypeslib.as_array(buf).reshape(self.num_envs, dim).copy()
        return [[float(buf[i * dim + j]) for j in range(dim)] for i in range(self.num_envs)]

    def _actions(self, values, buf, convert, what):
        values = list(values.ravel()) if _np is not None and isinstance(values, _np.ndarray) else list(values)
        if len(values) != self.num_envs:
            raise InvalidArgument(1, f"{what}: {len(values)} actions for {self.num_envs} environments")
        for i, v in enumerate(values):
            buf[i] = convert(v)

    def _results(self):
        n = self.num_envs
        col = lambda f: [f(self._info[i]) for i in range(n)]
        ru, rg = col(lambda x: x.reward_update), col(lambda x: x.reward_gain)
        te, tr = col(lambda x: bool(x.terminated)), col(lambda x: bool(x.truncated))
        if _np is not None:
            ru, rg = _np.asarray(ru), _np.asarray(rg)
            te, tr = _np.asarray(te, dtype=bool), _np.asarray(tr, dtype=bool)
        return self._rows(self._uo, UPDATE_OBS_DIM), ru, rg, te, tr, [_info_dict(self._info[i]) for i in range(n)]

    def reset(self, seed=0):
        _check(_lib.isc3_vec_reset(self.id, C.c_uint64(_seed(seed)), self._uo))
        return self._rows(self._uo, UPDATE_OBS_DIM)

    def step_update(self, a):
        self._actions(a, self._a, _to_int_action, "step_update")
        _check(_lib.isc3_vec_step_update(self.id, self._a, self._go))
        return self._rows(self._go, GAIN_OBS_DIM)

    def step_gain(self, k):
        self._actions(k, self._k, _to_float_action, "step_gain")
        _check(_lib.isc3_vec_step_gain(self.id, self._k, self._info, self._uo))
        return self._results()

    def step(self, a, k):
        """Both phases; returns (update_obs, gain_obs of this slot, reward_update, reward_gain,
        terminated, truncated, infos)."""
        self._actions(a, self._a, _to_int_action, "step")
        self._actions(k, self._k, _to_float_action, "step")
        _check(_lib.isc3_vec_step(self.id, self._a, self._k, self._info, self._uo, self._go))
        uo, ru, rg, te, tr, infos = self._results()
        return uo, self._rows(self._go, GAIN_OBS_DIM), ru, rg, te, tr, infos

    def _destroy(self):
        _check(_lib.isc3_vec_destroy(self.id))
