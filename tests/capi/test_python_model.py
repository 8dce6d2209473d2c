"""isc3.Model: one definition read once, shared by ParallelEnv(model=m) and VectorEnv(n, model=m). Their envs
play bit for bit like envs made from the same arguments (the plain config and the learned modules of
assets/models), outlive the model's close(), can be made on many threads at once; wrong arguments are
refused. Run with Debian's python3; ISC3_LIBRARY names the built library (ctest sets it)."""
import gc
import struct
import threading
import unittest
from pathlib import Path

import isc3
from python_support import SMALL

MODELS = Path(__file__).resolve().parents[2] / "assets" / "models"
# Every learned module: MINE SFE, streaming LSTM SFR, the D3QN update and TD3 gain agents of hr-madrl.
LEARNED = SMALL + "".join(f"{key} = '{MODELS / name}'\n" for key, name in (
    ("sfe_model", "sfe_mine.isc3nn"), ("sfr_model", "sfr_lstm.isc3nn"),
    ("update_model", "hr-madrl_update.isc3nn"), ("gain_model", "hr-madrl_gain.isc3nn"))) + \
    'update_policy = "model"\ngain_policy = "model"\n'


def bits(x):
    """Observations, rewards, flags and infos as bytes: equal bytes mean bit for bit equal values."""
    if isinstance(x, dict):
        return b"{" + b"".join(k.encode() + b":" + bits(v) for k, v in sorted(x.items())) + b"}"
    if isinstance(x, (list, tuple)):
        return b"[" + b"".join(bits(v) for v in x) + b"]"
    if hasattr(x, "tobytes"):  # a numpy array or scalar
        return x.tobytes()
    if isinstance(x, bool):
        return b"T" if x else b"F"
    if isinstance(x, int):
        return b"i%d," % x
    if isinstance(x, float):
        return struct.pack("<d", x)
    raise TypeError(f"bits: {type(x).__name__}")


def rollout(env, seed):
    """Everything one episode of seed returns, with fixed actions, as a list of bytes (one per step)."""
    obs, infos = env.reset(seed=seed)
    out, t = [bits((obs, infos))], 0
    while env.agents:
        out.append(bits(env.step({"update": t % 3 == 0, "gain": [0.4 * (t % 5 - 2)]})))
        t += 1
    return out


def vector_rollout(vec, seed, slots):
    out = [bits(vec.reset(seed))]
    for t in range(slots):
        a = [(t + i) % 2 for i in range(vec.num_envs)]
        k = [0.25 * (i % 3) for i in range(vec.num_envs)]
        out.append(bits(vec.step(a, k)))
    return out


class ModelEnvs(unittest.TestCase):
    def test_envs_of_a_model_play_like_envs_of_the_definition(self):
        for name, cfg in (("plain", SMALL), ("learned", LEARNED)):
            with self.subTest(name):
                m = isc3.Model(cfg)
                a, b = isc3.ParallelEnv(model=m), isc3.ParallelEnv(cfg)
                self.assertEqual(a.observation_space("update").high, b.observation_space("update").high)
                want = rollout(b, 3)
                self.assertEqual(len(want), 151)  # reset and 150 slots
                self.assertEqual(rollout(a, 3), want)
                self.assertEqual(rollout(a, 4), rollout(b, 4))  # a second episode: nothing carried over
                second = isc3.ParallelEnv(model=m)  # a new env of the model after another one ran
                self.assertEqual(rollout(second, 3), want)
                for env in (a, b, second):
                    env.close()
                m.close()

    def test_vector_env_of_a_model(self):
        for name, cfg in (("plain", SMALL), ("learned", LEARNED)):
            with self.subTest(name):
                m = isc3.Model(cfg)
                vm = isc3.VectorEnv(3, threads=2, model=m)
                vd = isc3.VectorEnv(3, threads=2, config_toml=cfg)
                self.assertEqual(vm.num_envs, 3)
                self.assertEqual(vector_rollout(vm, 11, 320), vector_rollout(vd, 11, 320))  # two auto-resets
                vm.close()
                vd.close()
                m.close()

    def test_envs_outlive_their_model(self):
        m = isc3.Model(LEARNED)
        env, vec = isc3.ParallelEnv(model=m), isc3.VectorEnv(2, model=m)
        env.reset(seed=5)
        for _ in range(30):
            env.step({"update": 1, "gain": [0.0]})
        m.close()
        m.close()  # again: nothing
        self.assertTrue(m.closed)
        while env.agents:  # the episode goes on after the model's close
            env.step({"update": 1, "gain": [0.0]})
        ref, vref = isc3.ParallelEnv(LEARNED), isc3.VectorEnv(2, config_toml=LEARNED)
        self.assertEqual(rollout(env, 6), rollout(ref, 6))
        self.assertEqual(vector_rollout(vec, 7, 200), vector_rollout(vref, 7, 200))
        with self.assertRaises(isc3.StaleHandle) as cm:
            isc3.ParallelEnv(model=m)
        self.assertIn("isc3_env_create_from_model: stale", str(cm.exception))
        with self.assertRaises(isc3.StaleHandle) as cm:
            isc3.VectorEnv(2, model=m)
        self.assertIn("isc3_vec_create_from_model: stale", str(cm.exception))
        # A model that is garbage-collected (its finaliser closes it) while its env lives.
        env2 = isc3.ParallelEnv(model=isc3.Model(LEARNED))
        gc.collect()
        self.assertEqual(rollout(env2, 6), rollout(ref, 6))
        for e in (env, vec, ref, vref, env2):
            e.close()

    def test_many_threads_make_envs_from_one_model(self):
        m, ref = isc3.Model(LEARNED), isc3.ParallelEnv(LEARNED)
        want = rollout(ref, 9)
        ref.close()
        results, errors = [], []

        def maker():
            try:
                for _ in range(4):
                    env = isc3.ParallelEnv(model=m)  # the library runs the calls outside the GIL
                    results.append(rollout(env, 9) == want)
                    env.close()
            except Exception as e:  # noqa: BLE001 - reported by the test
                errors.append(repr(e))

        threads = [threading.Thread(target=maker) for _ in range(8)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        m.close()
        self.assertEqual(errors, [])
        self.assertEqual(results, [True] * 32)


class ModelArguments(unittest.TestCase):
    def test_wrong_arguments_are_refused(self):
        m = isc3.Model(SMALL)
        with self.assertRaises(TypeError) as cm:
            isc3.ParallelEnv(model="not a model")
        self.assertIn("isc3.Model", str(cm.exception))
        with self.assertRaises(TypeError) as cm:
            isc3.ParallelEnv(SMALL, model=m)  # a model brings its own definition
        self.assertIn("give model or config_toml, not both", str(cm.exception))
        with self.assertRaises(TypeError) as cm:
            isc3.VectorEnv(2, model=m, psnr_db=30)
        self.assertIn("psnr_db", str(cm.exception))
        with self.assertRaises(isc3.InvalidArgument):
            isc3.VectorEnv(0, model=m)
        m.close()

    def test_bad_definitions_are_the_library_errors(self):
        with self.assertRaises(isc3.ConfigError) as cm:
            isc3.Model("[channel]\nloss_p = 3\n")
        self.assertIn("isc3_model_create: ", str(cm.exception))
        self.assertIn("channel.loss_p", str(cm.exception))
        with self.assertRaises(isc3.IoError) as cm:
            isc3.Model(config_path="/nonexistent/isc3.toml")
        self.assertIn("/nonexistent/isc3.toml", str(cm.exception))
        with self.assertRaises(ValueError):
            isc3.Model(SMALL, update_policy="nobody")
        m = isc3.Model(SMALL, psnr_db=40, episode_slots=30, update_policy="always", gain_policy="fixed")
        env = isc3.ParallelEnv(model=m)
        env.reset(seed=1)
        steps = 0
        while env.agents:
            _, _, _, _, infos = env.step({"update": 0, "gain": [-1.0]})  # both ignored: built-in policies
            steps += 1
        self.assertEqual(steps, 30)
        self.assertEqual(infos["gain"]["psnr_db"], 40)
        self.assertEqual(infos["gain"]["dc"], 1.0)
        env.close()
        m.close()


if __name__ == "__main__":
    unittest.main(verbosity=2)
