"""Checking and converting what users pass in: integers, seeds, actions, text; observations out."""
from __future__ import annotations

import math
import numbers
import os
import random
from collections.abc import Sequence

from ._ffi import InvalidArgument

try:  # optional
    import numpy as _np
except ImportError:  # pragma: no cover - exercised when numpy is absent
    _np = None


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


def _text(x, what):
    if not isinstance(x, (str, os.PathLike)):
        raise TypeError(f"{what} must be a str, got {type(x).__name__}")
    return os.fspath(x).encode()


def _to_int_action(a):
    """An update action: 0 or 1 (bool, int, a numpy integer, or an array of shape () or (1,))."""
    if _np is not None and isinstance(a, _np.ndarray):
        if a.shape not in ((), (1,)):
            raise ValueError(f"update action must be a scalar (shape () or (1,)), got shape {a.shape}")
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


_GAIN_SHAPE = "a number, or a list, tuple or array of shape (1,) holding one"


def _to_float_action(k):
    """A gain action k: a finite number, or a list/tuple/array of shape (1,) holding one. Anything else is
    refused naming the expected shape: a dict or a string (TypeError), an array of shape (1, 1) or a
    nested list (ValueError)."""
    if _np is not None and not isinstance(k, _np.ndarray) and hasattr(k, "__array__"):
        k = _np.asarray(k)  # e.g. a torch or jax tensor
    if _np is not None and isinstance(k, _np.ndarray):
        if k.shape not in ((), (1,)):
            raise ValueError(f"gain action must be {_GAIN_SHAPE}; got an array of shape {k.shape}")
        k = k.reshape(()).item()
    elif isinstance(k, Sequence) and not isinstance(k, (str, bytes)):
        if len(k) != 1:
            raise ValueError(f"gain action must be {_GAIN_SHAPE}; got a {type(k).__name__} of length {len(k)}")
        inner = k[0]
        if (isinstance(inner, Sequence) and not isinstance(inner, (str, bytes))) or \
                (_np is not None and isinstance(inner, _np.ndarray) and inner.shape != ()):
            raise ValueError(f"gain action must be {_GAIN_SHAPE}; got a nested {type(k).__name__} {k!r} "
                             "(shape (1, ...), not (1,))")
        k = inner.item() if _np is not None and isinstance(inner, _np.ndarray) else inner
    if isinstance(k, bool) or not isinstance(k, numbers.Real):
        raise TypeError(f"gain action must be {_GAIN_SHAPE}; got {type(k).__name__} {k!r}")
    k = float(k)
    if not math.isfinite(k):
        raise InvalidArgument(1, f"gain action k = {k} is NaN or infinite")
    return k
