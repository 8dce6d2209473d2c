"""Finding and loading libisc3, the ctypes layout of the C ABI's structs, status codes and errors.

The layout mirrors capi/include/isc3/isc3.h (ABI version ``ABI_VERSION``); the library checks the
sizes this module passes (``struct_size``) and ``load_library`` checks the library's ABI version.
"""
from __future__ import annotations

import ctypes as C
import ctypes.util
import os
import platform
import sys
import sysconfig
from pathlib import Path

ABI_VERSION = 3
PSNR_FROM_CONFIG = -1e9
UPDATE_POLICIES = ("external", "always", "every_s", "model")
GAIN_POLICIES = ("external", "fixed", "model")
UPDATE_OBS_DIM, GAIN_OBS_DIM = 3, 5
AGENTS = ("update", "gain")

LIBRARY_ENV = "ISC3_LIBRARY"
LIBRARY_FILE = "libisc3.so"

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
    """ISC3_ERR_STALE_HANDLE: the environment (or the model an env is made from) was closed."""


class ConfigError(Isc3Error, ValueError):
    """ISC3_ERR_CONFIG: a bad configuration (key, value, range)."""


class IoError(Isc3Error, OSError):
    """ISC3_ERR_IO: a file missing, unreadable or corrupt."""


class StateError(Isc3Error):
    """ISC3_ERR_STATE: a call not valid now (step before reset, after the end)."""


class LibraryNotFound(OSError):
    """libisc3.so is in none of the places ``load_library`` looks (the message lists them)."""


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


_st = C.c_int
_SIGNATURES = {
    "isc3_version": ([], _Version),
    "isc3_last_error": ([], C.c_char_p),
    "isc3_env_create": ([C.POINTER(_Def), C.POINTER(_Id)], _st),
    "isc3_env_destroy": ([_Id], _st),
    "isc3_env_is_valid": ([_Id], C.c_int),
    "isc3_env_spec": ([_Id, C.c_int, C.POINTER(_Space), C.POINTER(_Space)], _st),
    "isc3_env_reset": ([_Id, C.c_uint64, C.POINTER(C.c_float)], _st),
    "isc3_env_step_update": ([_Id, C.c_int32, C.POINTER(C.c_float)], _st),
    "isc3_env_step_gain": ([_Id, C.c_float, C.POINTER(_Info), C.POINTER(C.c_float)], _st),
    "isc3_env_episode_slots": ([_Id, C.POINTER(C.c_int64)], _st),
    "isc3_env_slot_hz": ([_Id, C.POINTER(C.c_double)], _st),
    "isc3_env_next_gain_obs": ([_Id, C.POINTER(C.c_float)], _st),
    "isc3_env_step": ([_Id, C.c_int32, C.c_float, C.POINTER(_Info), C.POINTER(C.c_float), C.POINTER(C.c_float)],
                      _st),
    "isc3_env_render": ([_Id, C.POINTER(C.c_uint8), C.c_int32, C.c_int32], _st),
    "isc3_vec_create": ([C.POINTER(_Def), C.c_int32, C.c_int32, C.POINTER(_Id)], _st),
    "isc3_vec_destroy": ([_Id], _st),
    "isc3_vec_size": ([_Id, C.POINTER(C.c_int32)], _st),
    "isc3_vec_reset": ([_Id, C.c_uint64, C.POINTER(C.c_float)], _st),
    "isc3_vec_step_update": ([_Id, C.POINTER(C.c_int32), C.POINTER(C.c_float)], _st),
    "isc3_vec_step_gain": ([_Id, C.POINTER(C.c_float), C.POINTER(_Info), C.POINTER(C.c_float)], _st),
    "isc3_vec_step": ([_Id, C.POINTER(C.c_int32), C.POINTER(C.c_float), C.POINTER(_Info), C.POINTER(C.c_float),
                       C.POINTER(C.c_float)], _st),
    "isc3_model_create": ([C.POINTER(_Def), C.POINTER(_Id)], _st),
    "isc3_model_destroy": ([_Id], _st),
    "isc3_model_is_valid": ([_Id], C.c_int),
    "isc3_env_create_from_model": ([_Id, C.POINTER(_Id)], _st),
    "isc3_vec_create_from_model": ([_Id, C.c_int32, C.c_int32, C.POINTER(_Id)], _st),
}

# ------------------------------------------------------------------ finding the library

_lib = None
_lib_path = None


def source_tree_library(package_dir=None) -> Path:
    """Where a build in the source tree puts the library: capi/python/isc3 -> <repo>/build/lib/libisc3.so."""
    package_dir = Path(package_dir) if package_dir is not None else Path(__file__).resolve().parent
    return package_dir.parent.parent.parent / "build" / "lib" / LIBRARY_FILE


def install_prefix_libraries(prefixes=None) -> list:
    """Where ``cmake --install`` puts the library (CMAKE_INSTALL_LIBDIR: lib, lib/<multiarch> for /usr, lib64
    elsewhere) under each prefix: by default this Python's ``sys.prefix`` (a venv's, or /usr) and /usr/local."""
    if prefixes is None:
        prefixes = [sys.prefix, "/usr/local"]
    multiarch = sysconfig.get_config_var("MULTIARCH") or f"{platform.machine()}-linux-gnu"
    out = []
    for prefix in dict.fromkeys(os.fspath(p) for p in prefixes):
        for libdir in ("lib", f"lib/{multiarch}", "lib64"):
            out.append(Path(prefix) / libdir / LIBRARY_FILE)
    return out


def find_library(environ=None, package_dir=None, prefixes=None, system_lookup=None):
    """The library ``load_library`` would load, as ``(path_or_name, where)``, without loading it.

    Order: ``$ISC3_LIBRARY`` (used as given, even when it does not exist: an explicit choice is never
    replaced by another library); the source tree's build/lib/libisc3.so; the install prefixes
    (``install_prefix_libraries``); the system's linker path (``ctypes.util.find_library("isc3")``).
    ``where`` is "ISC3_LIBRARY", "source tree", "install prefix" or "system". Raises ``LibraryNotFound``,
    whose message names every place it looked, when none has the library. The arguments exist for
    tests: ``environ`` (default os.environ), ``package_dir`` (this package's folder), ``prefixes``,
    ``system_lookup`` (default ctypes.util.find_library)."""
    environ = os.environ if environ is None else environ
    explicit = environ.get(LIBRARY_ENV)
    if explicit:
        return explicit, LIBRARY_ENV
    tree = source_tree_library(package_dir)
    if tree.is_file():
        return str(tree), "source tree"
    installed = install_prefix_libraries(prefixes)
    for cand in installed:
        if cand.is_file():
            return str(cand), "install prefix"
    system = (system_lookup or ctypes.util.find_library)("isc3")
    if system:
        return system, "system"
    raise LibraryNotFound(
        "cannot find libisc3.so; looked in\n"
        f"  1. ${LIBRARY_ENV}: not set\n"
        f"  2. the source tree: {tree} (not there)\n"
        f"  3. the install prefixes: {', '.join(str(p) for p in installed)} (none there),\n"
        "     and the system's library path (ctypes.util.find_library('isc3'): not found)\n"
        "Build the library (cmake --build build), install it (cmake --install build [--prefix P]), or set "
        f"{LIBRARY_ENV}=/path/to/libisc3.so")


def load_library(path: str | None = None):
    """Loads libisc3 (once; a ``path`` loads that one instead). Without ``path`` the library is found by
    ``find_library``: ``$ISC3_LIBRARY``, the source tree's build/lib, the install prefixes, the system's
    library path. A library that is found but fails to load (or has another ABI version) is an error
    naming it; no other library is tried in its place."""
    global _lib, _lib_path
    if _lib is not None and path is None:
        return _lib
    if path is not None:
        cand, where = os.fspath(path), "path"
    else:
        cand, where = find_library()
    try:
        lib = C.CDLL(cand)
    except OSError as e:
        hint = f" (from ${LIBRARY_ENV})" if where == LIBRARY_ENV else f" (found in the {where})"
        raise OSError(f"cannot load libisc3 {cand}{hint}: {e}") from None
    for name, (args, res) in _SIGNATURES.items():
        fn = getattr(lib, name)
        fn.argtypes, fn.restype = args, res
    v = lib.isc3_version()
    if v.abi != ABI_VERSION or v.struct_size != C.sizeof(_Version):
        raise Isc3Error(3, f"{cand}: libisc3 ABI {v.abi}, this binding expects {ABI_VERSION}")
    _lib, _lib_path = lib, cand
    return lib


def library_path():
    """The path (or, found on the system's library path, the name) of the loaded library; loads it first."""
    load_library()
    return _lib_path


def version() -> tuple:
    """The library's (major, minor, patch)."""
    v = load_library().isc3_version()
    return (v.major, v.minor, v.patch)


def lib():
    """The loaded library (loading it on first use)."""
    return _lib if _lib is not None else load_library()


def check(status: int) -> None:
    """Raises the Isc3Error subclass of a non-zero status with the library's message."""
    if status != 0:
        raise _error(status, _lib.isc3_last_error().decode("utf-8", "replace"))
