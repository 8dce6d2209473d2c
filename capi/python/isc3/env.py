"""One environment, two views: ``ParallelEnv`` (both agents act every step, PettingZoo-Parallel style)
and ``SingleAgentEnv`` (one agent, the other a built-in policy, Gymnasium style). Both own a ``_Handle``,
the C environment. ``Model`` is what many environments of one definition share, read once.
``isc3.gym`` and ``isc3.pettingzoo`` wrap these views into the real base classes."""
from __future__ import annotations

import ctypes as C
import numbers

from . import _ffi
from ._ffi import (AGENTS, GAIN_OBS_DIM, GAIN_POLICIES, PSNR_FROM_CONFIG, UPDATE_OBS_DIM, UPDATE_POLICIES,
                   InvalidArgument, StateError, _Def, _Id, _Info, _Space, check, load_library)
from ._values import _array, _int, _np, _SeedSequence, _seed, _text, _to_float_action, _to_int_action
from .spaces import _space

__all__ = ["Model", "ParallelEnv", "SingleAgentEnv"]


def _env_def(config_toml, config_path, psnr_db, episode_slots, update_policy=None, gain_policy=None):
    """An isc3_env_def (filled here, like the header's inline isc3_default_env_def, so that the library
    checks this binding's layout) and the byte strings it points to (keep them alive)."""
    load_library()
    d = _Def()
    d.struct_size, d.abi_version, d.psnr_db = C.sizeof(_Def), _ffi.ABI_VERSION, PSNR_FROM_CONFIG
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
        if self._closed or self.id is None or _ffi._lib is None:
            return
        self._closed = True
        self._destroy()

    def __del__(self):
        try:
            self.close()
        except Exception:  # never raise from a finaliser
            pass


class Model(_Owner):
    """What every environment of one definition shares (C ABI ``isc3_model_*``): the config, the trajectories
    and the learned modules' weights, each file read once, here. Immutable, so envs may be made from it on any
    threads. ``ParallelEnv(model=m)`` and ``VectorEnv(n, model=m)`` make envs from it without reading a file
    again; they play bit for bit like envs made from the same arguments. The arguments are those of
    ``ParallelEnv`` plus the agents' policies (``update_policy``, ``gain_policy``: a built-in name or "model").
    ``close()`` may come at any time: the envs already made keep what they share alive (the library counts
    them); a new env from a closed model raises ``StaleHandle``."""

    def __init__(self, config_toml=None, *, config_path=None, psnr_db=None, episode_slots=None, update_policy=None,
                 gain_policy=None):
        lib = load_library()
        d, _ = _env_def(config_toml, config_path, psnr_db, episode_slots, update_policy, gain_policy)
        mid = _Id()
        check(lib.isc3_model_create(C.byref(d), C.byref(mid)))  # the library copies what d points to
        self.id = mid  # owned only once created

    @property
    def closed(self):
        return self._closed

    def _destroy(self):
        check(_ffi._lib.isc3_model_destroy(self.id))


def _model_id(model, **definition):
    """The handle of ``model`` for the *_create_from_model calls. A model comes with its own definition:
    giving definition arguments too is refused, naming them."""
    if not isinstance(model, Model):
        raise TypeError(f"model must be an isc3.Model, got {type(model).__name__}")
    given = [name for name, value in definition.items() if value is not None]
    if given:
        raise TypeError(f"give model or {', '.join(given)}, not both (the envs of a model use its definition)")
    return model.id


class _Handle(_Owner):
    """Owns one C environment, made from the definition's arguments or from ``model``."""

    def __init__(self, config_toml=None, config_path=None, psnr_db=None, episode_slots=None, update_policy=None,
                 gain_policy=None, model=None):
        lib = load_library()
        eid = _Id()
        if model is None:
            d, self._keep = _env_def(config_toml, config_path, psnr_db, episode_slots, update_policy, gain_policy)
            check(lib.isc3_env_create(C.byref(d), C.byref(eid)))
        else:
            mid = _model_id(model, config_toml=config_toml, config_path=config_path, psnr_db=psnr_db,
                            episode_slots=episode_slots)
            check(lib.isc3_env_create_from_model(mid, C.byref(eid)))
        self.id = eid  # owned only once created
        self.uo = (C.c_float * UPDATE_OBS_DIM)()
        self.go = (C.c_float * GAIN_OBS_DIM)()
        self.info = _Info()
        self.info.struct_size = C.sizeof(_Info)
        self.spaces = {}
        for i, agent in enumerate(AGENTS):
            o, a = _Space(), _Space()
            o.struct_size = a.struct_size = C.sizeof(_Space)
            check(lib.isc3_env_spec(self.id, i, C.byref(o), C.byref(a)))
            self.spaces[agent] = (_space(o), _space(a))
        hz = C.c_double()
        check(lib.isc3_env_slot_hz(self.id, C.byref(hz)))
        self.slot_hz = hz.value

    def _destroy(self):
        check(_ffi._lib.isc3_env_destroy(self.id))

    def reset(self, seed):
        check(_ffi._lib.isc3_env_reset(self.id, C.c_uint64(_seed(seed)), self.uo))
        return _array(self.uo, UPDATE_OBS_DIM)

    def step(self, a, k):
        """Both phases, atomically (a refused call changes nothing): (gain_obs, update_obs, info)."""
        check(_ffi._lib.isc3_env_step(self.id, a, k, C.byref(self.info), self.uo, self.go))
        return _array(self.go, GAIN_OBS_DIM), _array(self.uo, UPDATE_OBS_DIM), self.info

    def next_gain_obs(self):
        """The gain agent's view of the Rx before the next slot's packet (computed by the library)."""
        buf = (C.c_float * GAIN_OBS_DIM)()
        check(_ffi._lib.isc3_env_next_gain_obs(self.id, buf))
        return _array(buf, GAIN_OBS_DIM)

    def step_update(self, a):
        check(_ffi._lib.isc3_env_step_update(self.id, a, self.go))
        return _array(self.go, GAIN_OBS_DIM)

    def step_gain(self, k):
        check(_ffi._lib.isc3_env_step_gain(self.id, k, C.byref(self.info), self.uo))
        return _array(self.uo, UPDATE_OBS_DIM), self.info

    def render(self, width, height):
        width, height = _int(width, "render width", 16, 8192), _int(height, "render height", 16, 8192)
        buf = (C.c_uint8 * (width * height * 3))()
        check(_ffi._lib.isc3_env_render(self.id, buf, int(width), int(height)))
        if _np is not None:
            return _np.frombuffer(bytes(buf), dtype=_np.uint8).reshape(height, width, 3)
        return bytes(buf)

    def info_dict(self):
        return _info_dict(self.info)


def _check_render_mode(render_mode, render_size):
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
    try:
        w, h = render_size
    except (TypeError, ValueError):
        raise TypeError(f"render_size must be (width, height), got {render_size!r}") from None
    return render_mode, (_int(w, "render width", 16, 8192), _int(h, "render height", 16, 8192))


def _agent(agent):
    if agent not in AGENTS:
        raise ValueError(f"agent must be one of {list(AGENTS)}, got {agent!r}")
    return agent


class ParallelEnv:
    """PettingZoo-Parallel-style view: both agents act every step.

    The gain agent's observation returned by ``step``/``reset`` is the Rx state *before* the next slot's
    packet: [x̃ - x̄ (3, mm), whether a packet arrived in the last slot, σ²]; its action applies in the
    next slot after the update decision. (The exact same-slot observation needs the two-phase
    calls, which ``SingleAgentEnv`` and the C API offer.)

    ``model``: an ``isc3.Model`` to make the env from (instead of the definition's arguments), sharing
    its loaded files with every other env of that model.
    """

    metadata = {"name": "isc3_teleop_v0", "render_modes": ["rgb_array"], "render_fps": 120}
    possible_agents = list(AGENTS)

    def __init__(self, config_toml=None, *, config_path=None, psnr_db=None, episode_slots=None, model=None,
                 render_mode=None, render_size=(640, 480)):
        self.render_mode, self.render_size = _check_render_mode(render_mode, render_size)
        self._h = _Handle(config_toml, config_path, psnr_db, episode_slots, model=model)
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
