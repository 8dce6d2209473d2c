"""The isc3 Python package as users get it: where it finds libisc3 (ISC3_LIBRARY, the source tree, the
install prefixes, the system) and what it says when none has it; `pip install --no-build-isolation
capi/python` then `import isc3` from another folder; the action checks (a dict or a (1, 1) array as a
gain action). Run with Debian's python3; ISC3_LIBRARY names the built library (ctest sets it)."""
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import unittest
from pathlib import Path

import isc3
from python_support import SMALL

SOURCE = Path(__file__).resolve().parents[2] / "capi" / "python"  # the package's source (capi/python)


def real_library():
    lib = os.environ.get("ISC3_LIBRARY")
    if not lib:
        raise unittest.SkipTest("ISC3_LIBRARY is not set (ctest sets it to the built libisc3.so)")
    return lib


def run_python(code, env, cwd):
    """Runs code in a fresh /usr/bin/python3 (sys.executable) and returns its stripped stdout."""
    res = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env, cwd=cwd, capture_output=True,
                         text=True, timeout=240)
    if res.returncode != 0:
        raise AssertionError(f"python exited {res.returncode}\nstdout: {res.stdout}\nstderr: {res.stderr}")
    return res.stdout.strip()


def clean_env(**extra):
    env = {k: v for k, v in os.environ.items() if k not in ("ISC3_LIBRARY", "PYTHONPATH")}
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env.update(extra)
    return env


class DiscoveryOrder(unittest.TestCase):
    """isc3.find_library with stand-in folders: nothing is loaded, only the order is checked."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.root = Path(self.tmp.name)
        # A source tree: <root>/tree/capi/python/isc3 (the package) and <root>/tree/build/lib/libisc3.so.
        self.package = self.root / "tree" / "capi" / "python" / "isc3"
        self.package.mkdir(parents=True)
        self.tree_lib = self.root / "tree" / "build" / "lib" / "libisc3.so"
        self.prefix = self.root / "prefix"
        self.none = lambda name: None  # the system lookup finds nothing

    def tearDown(self):
        self.tmp.cleanup()

    def touch(self, path):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"")
        return path

    def find(self, environ=None, system=None):
        return isc3.find_library(environ=environ or {}, package_dir=self.package, prefixes=[self.prefix],
                                 system_lookup=system or self.none)

    def test_source_tree_path_is_relative_to_the_package(self):
        self.assertEqual(isc3.source_tree_library(self.package), self.tree_lib)
        self.assertEqual(isc3.source_tree_library(), SOURCE.parents[1] / "build" / "lib" / "libisc3.so")

    def test_the_order(self):
        multiarch = isc3.install_prefix_libraries([self.prefix])[1]
        self.assertEqual(multiarch.parent.parent, self.prefix / "lib")  # lib/<multiarch>/libisc3.so
        # Nothing anywhere, then the system's, then the prefix's (lib/<multiarch>, then lib), the tree's, ISC3_LIBRARY.
        with self.assertRaises(isc3.LibraryNotFound):
            self.find()
        self.assertEqual(self.find(system=lambda name: "libisc3.so.0"), ("libisc3.so.0", "system"))
        self.touch(multiarch)
        self.assertEqual(self.find(system=lambda name: "libisc3.so.0"), (str(multiarch), "install prefix"))
        self.touch(self.prefix / "lib" / "libisc3.so")
        self.assertEqual(self.find(), (str(self.prefix / "lib" / "libisc3.so"), "install prefix"))
        self.touch(self.tree_lib)
        self.assertEqual(self.find(), (str(self.tree_lib), "source tree"))
        self.assertEqual(self.find({"ISC3_LIBRARY": "/elsewhere/libisc3.so"}), ("/elsewhere/libisc3.so", "ISC3_LIBRARY"))
        self.assertEqual(self.find({"ISC3_LIBRARY": ""}), (str(self.tree_lib), "source tree"))  # empty: unset

    def test_default_prefixes_are_sys_prefix_and_usr_local(self):
        got = [str(p) for p in isc3.install_prefix_libraries()]
        for prefix in (sys.prefix, "/usr/local"):
            self.assertIn(os.path.join(prefix, "lib", "libisc3.so"), got)
        self.assertTrue(any("-linux-gnu" in p for p in got), got)

    def test_the_error_names_every_place_it_looked(self):
        with self.assertRaises(isc3.LibraryNotFound) as cm:
            self.find()
        msg = str(cm.exception)
        self.assertIsInstance(cm.exception, OSError)
        self.assertIn("ISC3_LIBRARY: not set", msg)
        self.assertIn(f"the source tree: {self.tree_lib}", msg)
        for p in isc3.install_prefix_libraries([self.prefix]):
            self.assertIn(str(p), msg)
        self.assertIn("find_library('isc3')", msg)
        self.assertIn("cmake --install", msg)


class LoadingThroughEachPlace(unittest.TestCase):
    """The real library, loaded in a fresh interpreter through each place in turn."""

    def setUp(self):
        self.lib = real_library()
        self.tmp = tempfile.TemporaryDirectory()
        self.root = Path(self.tmp.name)

    def tearDown(self):
        self.tmp.cleanup()

    def copy_package(self, where):
        """A copy of the package at where/isc3 (its source tree's library would be where/../../build/lib)."""
        shutil.copytree(SOURCE / "isc3", where / "isc3", ignore=shutil.ignore_patterns("__pycache__"))
        return where

    def test_isc3_library(self):
        out = run_python("import isc3; print(isc3.library_path()); print(isc3.version())",
                         clean_env(ISC3_LIBRARY=self.lib, PYTHONPATH=str(SOURCE)), cwd=self.root)
        self.assertEqual(out.splitlines(), [self.lib, "(0, 1, 0)"])

    def test_a_bad_isc3_library_is_an_error_not_a_fallback(self):
        res = subprocess.run([sys.executable, "-c", "import isc3; isc3.load_library()"], capture_output=True, text=True,
                             env=clean_env(ISC3_LIBRARY=str(self.root / "missing.so"), PYTHONPATH=str(SOURCE)),
                             cwd=self.root, timeout=60)
        self.assertNotEqual(res.returncode, 0)
        self.assertIn("missing.so (from $ISC3_LIBRARY)", res.stderr)

    def test_source_tree(self):
        tree = self.root / "tree"
        self.copy_package(tree / "capi" / "python")
        (tree / "build" / "lib").mkdir(parents=True)
        os.symlink(self.lib, tree / "build" / "lib" / "libisc3.so")
        out = run_python("import isc3; print(isc3.library_path())",
                         clean_env(PYTHONPATH=str(tree / "capi" / "python")), cwd=self.root)
        self.assertEqual(out, str(tree / "build" / "lib" / "libisc3.so"))

    def test_install_prefix(self):
        site = self.copy_package(self.root / "x" / "site")  # <root>/build/lib/libisc3.so would be its tree's: none
        prefix = self.root / "prefix"
        (prefix / "lib").mkdir(parents=True)
        os.symlink(self.lib, prefix / "lib" / "libisc3.so")
        out = run_python(f"""
            import sys
            sys.prefix = {str(prefix)!r}  # as in a venv at that prefix
            import isc3
            print(isc3.library_path())
            """, clean_env(PYTHONPATH=str(site)), cwd=self.root)
        self.assertEqual(out, str(prefix / "lib" / "libisc3.so"))

    def test_not_found_names_the_three_places(self):
        site = self.copy_package(self.root / "x" / "site")
        res = subprocess.run([sys.executable, "-c", f"""
import sys
sys.prefix = {str(self.root / 'empty')!r}
import ctypes.util, isc3
if ctypes.util.find_library("isc3"):
    print("SKIP libisc3 is on the system's library path"); sys.exit(0)
isc3.ParallelEnv()
"""], capture_output=True, text=True, env=clean_env(PYTHONPATH=str(site)), cwd=self.root, timeout=120)
        if res.stdout.startswith("SKIP"):
            self.skipTest(res.stdout.strip())
        self.assertNotEqual(res.returncode, 0)
        self.assertIn("isc3._ffi.LibraryNotFound: cannot find libisc3.so", res.stderr)
        for place in ("$ISC3_LIBRARY: not set", f"the source tree: {self.root / 'build' / 'lib' / 'libisc3.so'}",
                      f"the install prefixes: {self.root / 'empty' / 'lib' / 'libisc3.so'}", "/usr/local/lib/libisc3.so",
                      "find_library('isc3'): not found"):
            self.assertIn(place, res.stderr)


class PipInstall(unittest.TestCase):
    """`pip install --no-build-isolation` of a copy of capi/python (offline), then `import isc3` elsewhere."""

    def test_pip_install_and_import_from_any_folder(self):
        if subprocess.run([sys.executable, "-m", "pip", "--version"], capture_output=True).returncode != 0:
            self.skipTest("pip is not installed for this python (Debian: python3-pip)")
        with tempfile.TemporaryDirectory() as d:
            d = Path(d)
            src = d / "src"
            shutil.copytree(SOURCE, src, ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
            res = subprocess.run([sys.executable, "-m", "pip", "install", "--no-build-isolation", "--no-index",
                                  "--no-deps", "--disable-pip-version-check", "--target", str(d / "site"), str(src)],
                                 capture_output=True, text=True, cwd=d, timeout=240, env=clean_env())
            self.assertEqual(res.returncode, 0, res.stdout + res.stderr)
            env = clean_env(PYTHONPATH=str(d / "site"))
            if os.environ.get("ISC3_LIBRARY"):
                env["ISC3_LIBRARY"] = os.environ["ISC3_LIBRARY"]
            out = run_python("""
                import importlib.metadata as md, isc3
                print(isc3.__file__)
                print(md.version("isc3"))
                eps = md.entry_points()
                eps = eps.select(group="gymnasium.envs") if hasattr(eps, "select") else eps.get("gymnasium.envs", [])
                print([(e.name, e.value) for e in eps if e.name == "isc3"])
                """, env, cwd=d)
            lines = out.splitlines()
            self.assertEqual(lines[0], str(d / "site" / "isc3" / "__init__.py"))
            self.assertEqual(lines[1], isc3.__version__)
            self.assertEqual(lines[2], "[('isc3', 'isc3._gym_register:register_envs')]")
            if "ISC3_LIBRARY" in env:
                out = run_python(f"""
                    import isc3
                    env = isc3.ParallelEnv({SMALL!r})
                    obs, _ = env.reset(seed=1)
                    print(len(obs["update"]), len(obs["gain"]))
                    """, env, cwd=d)
                self.assertEqual(out, "3 5")


class ActionChecks(unittest.TestCase):
    """A gain action is a number or of shape (1,); anything else is refused naming that shape, and the
    refused step changes nothing."""

    def setUp(self):
        real_library()
        self.env = isc3.ParallelEnv(SMALL)
        self.env.reset(seed=3)

    def tearDown(self):
        self.env.close()

    def test_a_dict_as_the_gain_action(self):
        with self.assertRaises(TypeError) as cm:
            self.env.step({"update": 1, "gain": {"k": 0.0}})
        self.assertIn("shape (1,)", str(cm.exception))
        self.assertIn("dict", str(cm.exception))
        self.assertNotIsInstance(cm.exception, KeyError)
        for bad in ("0.5", b"0", None, {0.5}):
            with self.assertRaises(TypeError):
                self.env.step({"update": 1, "gain": bad})

    def test_shapes_other_than_1_are_refused(self):
        import numpy as np
        for bad in (np.zeros((1, 1), np.float32), np.zeros((1, 1, 1)), np.zeros(2), [[0.0]], ([0.0],), [np.zeros(1)]):
            with self.assertRaises(ValueError) as cm:
                self.env.step({"update": 1, "gain": bad})
            self.assertIn("shape (1,)", str(cm.exception))
        with self.assertRaises(ValueError) as cm:
            self.env.step({"update": 1, "gain": np.zeros((1, 1))})
        self.assertIn("(1, 1)", str(cm.exception))
        with self.assertRaises(ValueError):
            self.env.step({"update": np.ones((1, 1), np.int64), "gain": 0.0})
        # Accepted: a number, numpy scalars, shape () and (1,), lists and tuples of one.
        for good in (0.1, 1, np.float32(0.1), np.float64(-0.3), np.array(0.2), np.array([0.2], np.float32), [0.2],
                     (0.2,), [np.float32(0.2)]):
            self.env.step({"update": 1, "gain": good})

    def test_a_refused_step_changes_nothing(self):
        import numpy as np
        other = isc3.ParallelEnv(SMALL)
        other.reset(seed=3)
        for t in range(20):
            with self.assertRaises((TypeError, ValueError)):
                self.env.step({"update": 1, "gain": np.zeros((1, 1)) if t % 2 else {"k": 0.0}})
            a = self.env.step({"update": t % 2, "gain": [0.1]})
            b = other.step({"update": t % 2, "gain": [0.1]})
            self.assertEqual([list(map(float, a[0][k])) for k in isc3.AGENTS],
                             [list(map(float, b[0][k])) for k in isc3.AGENTS])
        other.close()

    def test_vector_actions(self):
        import numpy as np
        vec = isc3.VectorEnv(2, config_toml=SMALL)
        vec.reset(1)
        vec.step_update(np.array([1, 0]))
        with self.assertRaises(TypeError):
            vec.step_gain({"k": 0.0})
        with self.assertRaises(TypeError):
            vec.step_gain([{"k": 0.0}, 0.0])
        with self.assertRaises(ValueError):
            vec.step_gain(np.zeros((1, 2)))
        with self.assertRaises(ValueError):
            vec.step_gain([[[0.0]], [0.0]])
        vec.step_gain(np.zeros((2, 1), np.float32))  # a batch of Box(1) actions
        vec.step_update([1, 1])
        vec.step_gain(np.zeros(2))
        vec.close()


if __name__ == "__main__":
    unittest.main(verbosity=2)
