"""What the Python binding tests share: ISC3_PYDEPS (folders joined by ':', e.g. gymnasium or pettingzoo run
from source) on sys.path, the small configuration they run, and a call with its warnings checked."""
import os
import sys
import warnings

for _p in os.environ.get("ISC3_PYDEPS", "").split(os.pathsep):
    if _p and _p not in sys.path:
        sys.path.append(_p)

SMALL = '[episode]\nlength_slots = 150\nwarmup_slots = 10\n[env]\npsnr_mode = "fixed"\n'


def warned(fn, *args, allowed=(), **kwargs):
    """fn(*args, **kwargs) with every warning recorded; fails on one whose text contains none of `allowed`."""
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        out = fn(*args, **kwargs)
    other = [str(w.message) for w in seen if not any(e in str(w.message) for e in allowed)]
    if other:
        raise AssertionError(f"unexpected warnings: {other}")
    return out
