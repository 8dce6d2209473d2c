"""isc3: Python binding (ctypes) of the ISC3 teleoperation environment's C ABI.

Views on one environment (see docs/python.md):

* ``ParallelEnv``: PettingZoo-Parallel style, agents ``"update"`` (Tx: send or not) and ``"gain"``
  (Rx: control gain), ``reset(seed, options) -> (obs, infos)``,
  ``step(actions) -> (obs, rewards, terminations, truncations, infos)``.
* ``SingleAgentEnv``: Gymnasium style for one agent, the other played by a built-in policy,
  ``reset(*, seed=None, options=None) -> (obs, info)``, ``step(a) -> (obs, r, terminated, truncated, info)``.
* ``VectorEnv``: n environments stepped on the library's thread pool, two-phase like the C ABI, with
  auto-reset; env i equals a single env seeded seed + i.
* ``Model``: one definition read once (config, trajectories, learned weights) and shared by the envs made
  from it, ``ParallelEnv(model=m)`` and ``VectorEnv(n, model=m)``.
* ``isc3.gym`` (needs gymnasium): ``gymnasium.Env`` subclasses, registered as ``isc3/TeleopGain-v0`` and
  ``isc3/TeleopUpdate-v0``; ``isc3.pettingzoo`` (needs pettingzoo): ``parallel_env()``, a
  ``pettingzoo.ParallelEnv``. Neither is imported by ``import isc3``.

numpy is optional: observations are numpy float32 arrays when numpy imports, else lists.
The shared library is found through ``$ISC3_LIBRARY``, then the source tree's build/lib, then the install
prefixes (lib/ and lib/<multiarch>/ under sys.prefix and /usr/local), then the system's library path
(``isc3.find_library`` tells which without loading it).

Modules: ``_ffi`` (library, structs, errors), ``_values`` (argument checks), ``spaces``, ``env``, ``vector``.
"""
from __future__ import annotations

from ._ffi import (ABI_VERSION, AGENTS, GAIN_OBS_DIM, GAIN_POLICIES, LIBRARY_ENV, PSNR_FROM_CONFIG,
                   UPDATE_OBS_DIM, UPDATE_POLICIES, ConfigError, InvalidArgument, IoError, Isc3Error,
                   LibraryNotFound, StaleHandle, StateError, _Def, _Id, _Info, _Space, _Version, find_library,
                   install_prefix_libraries, library_path, load_library, source_tree_library, version)
from ._values import _np
from .env import Model, ParallelEnv, SingleAgentEnv
from .spaces import Box, Discrete
from .vector import VectorEnv

__version__ = "0.1.0"

__all__ = ["Isc3Error", "InvalidArgument", "StaleHandle", "ConfigError", "IoError", "StateError", "LibraryNotFound",
           "Model", "ParallelEnv", "SingleAgentEnv", "VectorEnv", "Box", "Discrete", "version", "load_library",
           "find_library", "library_path"]
