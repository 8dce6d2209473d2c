"""``VectorEnv``: n environments stepped together on the library's thread pool (C ABI ``isc3_vec_*``)."""
from __future__ import annotations

import ctypes as C
import os
from collections.abc import Sequence

from . import _ffi
from ._ffi import GAIN_OBS_DIM, UPDATE_OBS_DIM, InvalidArgument, _Id, _Info, check, load_library
from ._values import _int, _np, _seed, _to_float_action, _to_int_action
from .env import _env_def, _info_dict, _model_id, _Owner

__all__ = ["VectorEnv"]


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
    else lists of rows; ``infos`` is a list of n dicts. Actions are a list or tuple of n, or an array of
    shape (n,) (gain actions also (n, 1)). ``model``: an ``isc3.Model`` to make the n envs from (instead of
    the definition's arguments).
    """

    def __init__(self, n, *, threads=None, config_toml=None, config_path=None, psnr_db=None, episode_slots=None,
                 model=None):
        lib = load_library()
        n = _int(n, "n", 1, 65536)
        if threads is None:
            threads = max(1, min(n, os.cpu_count() or 1))
        threads = _int(threads, "threads", 1, 256)
        vid = _Id()
        if model is None:
            d, self._keep = _env_def(config_toml, config_path, psnr_db, episode_slots)
            check(lib.isc3_vec_create(C.byref(d), int(n), int(threads), C.byref(vid)))
        else:
            mid = _model_id(model, config_toml=config_toml, config_path=config_path, psnr_db=psnr_db,
                            episode_slots=episode_slots)
            check(lib.isc3_vec_create_from_model(mid, int(n), int(threads), C.byref(vid)))
        self.id = vid  # owned only once created
        size = C.c_int32()
        check(lib.isc3_vec_size(self.id, C.byref(size)))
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

    def _actions(self, values, buf, convert, what, column_ok=False):
        n = self.num_envs
        if _np is not None and isinstance(values, _np.ndarray):
            shapes = ((n,), (n, 1)) if column_ok else ((n,),)
            if values.shape not in shapes:
                want = " or ".join(str(s) for s in shapes)
                raise InvalidArgument(1, f"{what}: actions of shape {values.shape} for {n} environments "
                                         f"(expected {want})")
            values = list(values.reshape(n))
        elif isinstance(values, Sequence) and not isinstance(values, (str, bytes)):
            values = list(values)
        else:
            raise TypeError(f"{what}: actions must be a list, tuple or array of {n}, got {type(values).__name__}")
        if len(values) != n:
            raise InvalidArgument(1, f"{what}: {len(values)} actions for {n} environments")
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
        check(_ffi._lib.isc3_vec_reset(self.id, C.c_uint64(_seed(seed)), self._uo))
        return self._rows(self._uo, UPDATE_OBS_DIM)

    def step_update(self, a):
        self._actions(a, self._a, _to_int_action, "step_update")
        check(_ffi._lib.isc3_vec_step_update(self.id, self._a, self._go))
        return self._rows(self._go, GAIN_OBS_DIM)

    def step_gain(self, k):
        self._actions(k, self._k, _to_float_action, "step_gain", column_ok=True)
        check(_ffi._lib.isc3_vec_step_gain(self.id, self._k, self._info, self._uo))
        return self._results()

    def step(self, a, k):
        """Both phases; returns (update_obs, gain_obs of this slot, reward_update, reward_gain,
        terminated, truncated, infos)."""
        self._actions(a, self._a, _to_int_action, "step")
        self._actions(k, self._k, _to_float_action, "step", column_ok=True)
        check(_ffi._lib.isc3_vec_step(self.id, self._a, self._k, self._info, self._uo, self._go))
        uo, ru, rg, te, tr, infos = self._results()
        return uo, self._rows(self._go, GAIN_OBS_DIM), ru, rg, te, tr, infos

    def _destroy(self):
        check(_ffi._lib.isc3_vec_destroy(self.id))
