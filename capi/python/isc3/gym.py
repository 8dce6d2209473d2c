"""Gymnasium environments of isc3 (needs gymnasium; ``import isc3`` does not import this module).

* ``TeleopGainEnv``, id ``isc3/TeleopGain-v0``: the gain agent (Rx) learns; the update agent is the
  built-in ``"always"`` policy (sends every slot; ``other_policy="every_s"`` sends every S-th). Observation
  Box(5) float32 ``[dx (3, mm), delivered, sigma^2 (mm^2)]`` of this slot (two-phase stepping), action
  Box(1) float32 k in [-1, 1] (K = K_max (1 + k) / 2), reward ``-Huber(e_mm)`` (mm^2).
* ``TeleopUpdateEnv``, id ``isc3/TeleopUpdate-v0``: the update agent (Tx) learns; the gain is the built-in
  ``"fixed"`` one ([control] fixed_gain or the gain schedule). Observation Box(3) float32
  ``[m_i, tau_i (slots), sigma^2 (mm^2)]``, action Discrete(2) (1 = send), reward r_i (mm^2).

Both are ``gymnasium.Env`` subclasses over ``isc3.SingleAgentEnv`` with ``gymnasium.spaces``; keyword
arguments of ``gymnasium.make`` reach the constructor (``config_toml``, ``config_path``, ``psnr_db``,
``episode_slots``, ``other_policy``, ``render_mode``, ``render_size``, ``segment_end``). Seeds:
``reset(seed=s)`` plays the library's episode of seed s (the same as ``isc3.SingleAgentEnv``) and seeds
``np_random``; ``reset()`` plays a seed drawn from ``np_random``. Importing this module registers the ids
(docs/python.md scales every observation and reward and says how to normalise them).
"""
from __future__ import annotations

try:
    import gymnasium
    import numpy as np
    from gymnasium import spaces as _gspaces
except ImportError as e:  # pragma: no cover - exercised when gymnasium is absent
    raise ImportError(f"isc3.gym needs gymnasium (pip install gymnasium): {e}") from e

from ._gym_register import ENV_IDS, register_envs
from .env import SingleAgentEnv
from .spaces import Box, Discrete

__all__ = ["TeleopGainEnv", "TeleopUpdateEnv", "ScaleObservation", "ScaleReward", "to_gymnasium_space",
           "register_envs", "ENV_IDS"]


def to_gymnasium_space(space):
    """The gymnasium.spaces equivalent of an isc3 ``Box`` (float32) or ``Discrete``."""
    if isinstance(space, Discrete):
        return _gspaces.Discrete(space.n)
    if isinstance(space, Box):
        return _gspaces.Box(np.asarray(space.low, dtype=np.float32), np.asarray(space.high, dtype=np.float32),
                            shape=space.shape, dtype=np.float32)
    raise TypeError(f"not an isc3 space: {space!r}")


class _TeleopEnv(gymnasium.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 120}
    agent = None

    def __init__(self, render_mode=None, *, config_toml=None, config_path=None, psnr_db=None, episode_slots=None,
                 other_policy=None, render_size=(640, 480), segment_end="terminated"):
        """``segment_end``: what the end of the operator's trajectory segment (``[episode] length_slots``)
        reports: ``"terminated"`` (the library's flag, the default) or ``"truncated"`` (a time limit, so
        that learners bootstrap through it, as the project's own trainers do: docs/rl.md)."""
        if segment_end not in ("terminated", "truncated"):
            raise ValueError(f"segment_end must be 'terminated' or 'truncated', got {segment_end!r}")
        self._env = SingleAgentEnv(self.agent, config_toml, config_path=config_path, psnr_db=psnr_db,
                                   episode_slots=episode_slots, other_policy=other_policy, render_mode=render_mode,
                                   render_size=render_size)
        self._segment_end_truncates = segment_end == "truncated"
        self.render_mode = render_mode
        self.metadata = dict(type(self).metadata, render_fps=self._env.metadata["render_fps"])
        self.observation_space = to_gymnasium_space(self._env.observation_space)
        self.action_space = to_gymnasium_space(self._env.action_space)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(0, 2**64, dtype=np.uint64))
        return self._env.reset(seed=seed, options=options)

    def step(self, action):
        obs, reward, terminated, truncated, info = self._env.step(action)
        if self._segment_end_truncates and terminated:
            terminated, truncated = False, True
        return obs, reward, terminated, truncated, info

    def render(self):
        """An (H, W, 3) uint8 frame with ``render_mode="rgb_array"`` (``render_size`` = (W, H)), else None."""
        return self._env.render()

    def close(self):
        self._env.close()
        super().close()


class TeleopGainEnv(_TeleopEnv):
    """The gain agent's view (``isc3/TeleopGain-v0``); the update agent is built in (``"always"``)."""

    agent = "gain"


class TeleopUpdateEnv(_TeleopEnv):
    """The update agent's view (``isc3/TeleopUpdate-v0``); the gain is built in (``"fixed"``)."""

    agent = "update"


# ------------------------------------------------------------------ the agents' own normalisation

def _sigma2_feature(sigma2_mm2):
    """(log10 σ² − 2.68) / 2: about −1 at 50 dB, 0 at 30 dB, +1 at 10 dB (σ² floored at 1e-6 mm²)."""
    return (np.log10(np.maximum(sigma2_mm2, 1e-6)) - 2.68) / 2.0


class ScaleObservation(gymnasium.ObservationWrapper):
    """The observation scaling of the project's own agents (docs/rl.md, agents/replay_buffer.hpp), a fixed
    map instead of running statistics: update ``[clip(m_i, ±10), min(tau_i / tau_slots, 10), σ² feature]``,
    gain ``[clip(dx / dx_mm, ±10) (3), delivered, σ² feature]``, σ² feature = (log10 σ² − 2.68) / 2.
    ``tau_slots`` is [episode] warmup_slots and ``dx_mm`` [reward] delta_u_mm (defaults 80 and 20)."""

    def __init__(self, env, tau_slots=80.0, dx_mm=20.0):
        super().__init__(env)
        if not (tau_slots > 0 and dx_mm > 0):
            raise ValueError(f"tau_slots and dx_mm must be positive, got {tau_slots}, {dx_mm}")
        self.tau_slots, self.dx_mm = float(tau_slots), float(dx_mm)
        dim = env.observation_space.shape[0]
        if dim not in (3, 5):
            raise ValueError(f"ScaleObservation wraps an isc3 env (observation of 3 or 5), got shape {(dim,)}")
        s_hi = float(_sigma2_feature(float(env.observation_space.high[-1])))
        s_lo = float(_sigma2_feature(0.0))
        lo, hi = ([-10.0, 0.0, s_lo], [10.0, 10.0, s_hi]) if dim == 3 else \
            ([-10.0] * 3 + [0.0, s_lo], [10.0] * 3 + [1.0, s_hi])
        self.observation_space = _gspaces.Box(np.asarray(lo, np.float32), np.asarray(hi, np.float32), dtype=np.float32)

    def observation(self, obs):
        o = np.asarray(obs, dtype=np.float64)
        if o.shape[0] == 3:
            out = [np.clip(o[0], -10, 10), min(o[1] / self.tau_slots, 10.0), _sigma2_feature(o[2])]
        else:
            out = list(np.clip(o[:3] / self.dx_mm, -10, 10)) + [o[3], _sigma2_feature(o[4])]
        return np.clip(np.asarray(out, dtype=np.float32), self.observation_space.low, self.observation_space.high)


class ScaleReward(gymnasium.Wrapper):
    """The reward scaling of the project's own learners ([agents] reward_norm = "sigma", docs/rl.md "Reward
    normalisation"): each reward over 10 δ_l(σ)², δ_l(σ) = delta_l_mm + delta_l_per_sigma · √(3 σ²), the
    episode's Huber threshold ([reward] delta_l_mm and delta_l_per_sigma, defaults 5 mm and 0.2), σ² from
    the step's info. The rewards of every PSNR band then have one size (a PSNR is fixed per episode, so
    the best policy is unchanged). ``info["reward_raw"]`` keeps the unscaled reward (mm²)."""

    def __init__(self, env, delta_l_mm=5.0, delta_l_per_sigma=0.2):
        super().__init__(env)
        if not delta_l_mm > 0 or delta_l_per_sigma < 0:
            raise ValueError(f"need delta_l_mm > 0 and delta_l_per_sigma >= 0, got {delta_l_mm}, {delta_l_per_sigma}")
        self.delta_l_mm, self.delta_l_per_sigma = float(delta_l_mm), float(delta_l_per_sigma)

    def scale(self, sigma2_mm2):
        """1 / (10 δ_l(σ)²) for the episode's σ² (mm²)."""
        dl = self.delta_l_mm + self.delta_l_per_sigma * float(np.sqrt(3.0 * sigma2_mm2))
        return 1.0 / (10.0 * dl * dl)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info, reward_raw=reward)
        return obs, float(reward * self.scale(info["sigma2_mm2"])), terminated, truncated, info


register_envs()
