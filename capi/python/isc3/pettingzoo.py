"""PettingZoo environment of isc3 (needs pettingzoo; ``import isc3`` does not import this module).

``parallel_env(**kw)`` is a ``pettingzoo.ParallelEnv`` with agents ``"update"`` (Tx, Discrete(2)) and
``"gain"`` (Rx, Box(1) k in [-1, 1]) over ``isc3.ParallelEnv``: both act in every step, so the gain agent
sees the Rx state before the next slot's packet (``isc3_env_next_gain_obs``, docs/python.md).
``env(**kw)`` is the same as an AEC env (PettingZoo's ``parallel_to_aec``). Keyword arguments:
``config_toml``, ``config_path``, ``psnr_db``, ``episode_slots``, ``model`` (an ``isc3.Model`` instead of
the four before), ``render_mode``, ``render_size``.
"""
from __future__ import annotations

try:
    from pettingzoo import ParallelEnv as _PettingZooParallelEnv
    from pettingzoo.utils.conversions import parallel_to_aec
except ImportError as e:  # pragma: no cover - exercised when pettingzoo is absent
    raise ImportError(f"isc3.pettingzoo needs pettingzoo (pip install pettingzoo): {e}") from e

from .env import ParallelEnv, _agent
from .gym import to_gymnasium_space

__all__ = ["TeleopParallelEnv", "parallel_env", "env"]


class TeleopParallelEnv(_PettingZooParallelEnv):
    """Both agents of one isc3 environment; ``observation_space(agent)`` / ``action_space(agent)`` are
    ``gymnasium.spaces`` (the same object on every call). Seeds: ``reset(seed=s)`` plays the library's
    episode of seed s, ``reset()`` the next seed of a generator seeded by the last s."""

    metadata = {"name": "isc3_teleop_v0", "render_modes": ["rgb_array"], "render_fps": 120,
                "is_parallelizable": True}

    def __init__(self, config_toml=None, *, config_path=None, psnr_db=None, episode_slots=None, model=None,
                 render_mode=None, render_size=(640, 480)):
        self._env = ParallelEnv(config_toml, config_path=config_path, psnr_db=psnr_db, episode_slots=episode_slots,
                                model=model, render_mode=render_mode, render_size=render_size)
        self.render_mode = render_mode
        self.metadata = dict(type(self).metadata, render_fps=self._env.metadata["render_fps"])
        self.possible_agents = list(self._env.possible_agents)
        self.agents = []
        self.observation_spaces = {a: to_gymnasium_space(self._env.observation_space(a)) for a in self.possible_agents}
        self.action_spaces = {a: to_gymnasium_space(self._env.action_space(a)) for a in self.possible_agents}

    def observation_space(self, agent):
        return self.observation_spaces[_agent(agent)]

    def action_space(self, agent):
        return self.action_spaces[_agent(agent)]

    def reset(self, seed=None, options=None):
        obs, infos = self._env.reset(seed=seed, options=options)
        self.agents = list(self._env.agents)
        return obs, infos

    def step(self, actions):
        out = self._env.step(actions)
        self.agents = list(self._env.agents)
        return out

    def render(self):
        """An (H, W, 3) uint8 frame with ``render_mode="rgb_array"``, else None."""
        return self._env.render()

    def close(self):
        self._env.close()


def parallel_env(**kwargs):
    """A ``TeleopParallelEnv`` (PettingZoo's module convention: ``parallel_env`` and ``env``)."""
    return TeleopParallelEnv(**kwargs)


def env(**kwargs):
    """The AEC view of ``parallel_env(**kwargs)`` (agents act in turn: update, then gain)."""
    return parallel_to_aec(parallel_env(**kwargs))
