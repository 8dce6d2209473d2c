"""The binding's own spaces (no dependency): ``Box`` and ``Discrete``, Gymnasium-like, built from the
library's ``isc3_env_spec``. ``isc3.gym.to_gymnasium_space`` turns them into Gymnasium spaces."""
from __future__ import annotations

import math

from ._values import _np

__all__ = ["Box", "Discrete"]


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


def _space(s):
    """A Box or Discrete from an isc3_space_spec."""
    if s.discrete:
        return Discrete(s.n)
    d = s.shape[0]
    return Box([s.low[i] for i in range(d)], [s.high[i] for i in range(d)], (d,))
