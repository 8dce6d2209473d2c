"""isc3.gym with the real Gymnasium: gymnasium.make of both ids, Gymnasium's own check_env on the raw env,
a wrapper stack, AsyncVectorEnv, the agents' scaling wrappers. Skips (exit 0) when gymnasium does not
import; ISC3_PYDEPS (folders joined by ':') is added to sys.path first, for a gymnasium run from source.
Run with Debian's python3; ISC3_LIBRARY names the built library (ctest sets it)."""
import os
import subprocess
import sys
import unittest

from python_support import SMALL, warned  # also puts ISC3_PYDEPS on sys.path

try:
    import gymnasium
    import numpy as np
    from gymnasium.utils.env_checker import check_env
    HAVE_GYMNASIUM, WHY = True, ""
except ImportError as e:
    HAVE_GYMNASIUM, WHY = False, f"gymnasium does not import ({e}); pip install gymnasium, or set ISC3_PYDEPS"

import isc3

# check_env's only warnings on these envs: m_i and dx are unbounded (no finite bound is true for them).
EXPECTED_WARNINGS = ("minimum value is -infinity", "maximum value is infinity")


def checked(fn, *args, **kwargs):
    """fn(*args, **kwargs); fails on a warning not in EXPECTED_WARNINGS."""
    return warned(fn, *args, allowed=EXPECTED_WARNINGS, **kwargs)


@unittest.skipUnless(HAVE_GYMNASIUM, WHY)
class Registration(unittest.TestCase):
    def test_make_both_ids(self):
        import isc3.gym
        for env_id, cls, obs_dim, action in (("isc3/TeleopGain-v0", isc3.gym.TeleopGainEnv, 5, gymnasium.spaces.Box),
                                             ("isc3/TeleopUpdate-v0", isc3.gym.TeleopUpdateEnv, 3,
                                              gymnasium.spaces.Discrete)):
            env = gymnasium.make(env_id, config_toml=SMALL)
            self.assertIsInstance(env.unwrapped, cls)
            self.assertIsInstance(env.unwrapped, gymnasium.Env)
            self.assertEqual(env.spec.id, env_id)
            self.assertEqual(env.observation_space.shape, (obs_dim,))
            self.assertEqual(env.observation_space.dtype, np.float32)
            self.assertIsInstance(env.action_space, action)
            obs, info = env.reset(seed=1)
            self.assertIn(obs, env.observation_space)
            n, done = 0, False
            while not done:
                obs, r, term, trunc, info = env.step(env.action_space.sample())
                self.assertIn(obs, env.observation_space)
                self.assertIsInstance(r, float)
                done, n = term or trunc, n + 1
            self.assertEqual(n, 150)
            env.close()
        isc3.gym.register_envs()  # again: nothing changes, no warning
        self.assertIn("isc3/TeleopGain-v0", gymnasium.registry)

    def test_the_built_in_other_agent(self):
        import isc3.gym  # noqa: F401
        gain = gymnasium.make("isc3/TeleopGain-v0", config_toml=SMALL)
        gain.reset(seed=2)
        done = False
        while not done:
            _, _, t, tr, info = gain.step(np.array([0.5], np.float32))
            done = t or tr
        self.assertEqual(info["dc"], 1.0)  # the update agent always sends
        self.assertAlmostEqual(info["K"], 22.5)  # K_max (1 + k) / 2 with K_max = 30
        upd = gymnasium.make("isc3/TeleopUpdate-v0", config_toml=SMALL)
        upd.reset(seed=2)
        done = False
        while not done:
            _, _, t, tr, info = upd.step(0)
            done = t or tr
        self.assertAlmostEqual(info["dc"], 10 / 150)  # the warm-up only
        self.assertAlmostEqual(info["K"], 15.0)  # the fixed gain

    def test_module_prefixed_id_without_importing_isc3_gym(self):
        # Gymnasium >= 1.0 loads no plugins: "isc3.gym:<id>" imports the module that registers the ids.
        code = ("import gymnasium, sys\n"
                "env = gymnasium.make('isc3.gym:isc3/TeleopGain-v0', config_toml=%r)\n"
                "obs, _ = env.reset(seed=1)\n"
                "print(type(env.unwrapped).__name__, obs.shape, 'isc3.gym' in sys.modules)\n" % SMALL)
        path = [os.path.dirname(os.path.dirname(isc3.__file__))] + os.environ.get("ISC3_PYDEPS", "").split(os.pathsep)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in path + [os.environ.get("PYTHONPATH", "")] if p))
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
        self.assertEqual(out.returncode, 0, out.stderr)
        self.assertEqual(out.stdout.strip(), "TeleopGainEnv (5,) True")

    def test_seed_s_plays_the_librarys_episode_s(self):
        import isc3.gym  # noqa: F401
        env = gymnasium.make("isc3/TeleopGain-v0", config_toml=SMALL)
        single = isc3.SingleAgentEnv("gain", SMALL)
        for seed in (0, 7, 2**64 - 1):
            a, _ = env.reset(seed=seed)
            b, _ = single.reset(seed=seed)
            self.assertEqual(a.tolist(), b.tolist())
            for _ in range(5):
                self.assertEqual(env.step(np.array([0.1], np.float32))[0].tolist(), single.step([0.1])[0].tolist())
        # reset() without a seed draws from np_random: reproducible after a seeded reset, different episodes.
        env.reset(seed=3)
        first = [env.reset()[0].tolist() for _ in range(2)]
        env.reset(seed=3)
        self.assertEqual([env.reset()[0].tolist() for _ in range(2)], first)
        env.close()
        single.close()


@unittest.skipUnless(HAVE_GYMNASIUM, WHY)
class GymnasiumChecker(unittest.TestCase):
    """gymnasium.utils.env_checker.check_env, the raw env (env.unwrapped of gymnasium.make), both ids and
    a rendering one (check_env then renders every declared render mode through the spec)."""

    def test_check_env_gain(self):
        import isc3.gym  # noqa: F401
        env = gymnasium.make("isc3/TeleopGain-v0", config_toml=SMALL, render_size=(64, 48))
        checked(check_env, env.unwrapped)
        env.close()

    def test_check_env_update(self):
        import isc3.gym  # noqa: F401
        env = gymnasium.make("isc3/TeleopUpdate-v0", config_toml=SMALL, render_size=(64, 48))
        checked(check_env, env.unwrapped)
        env.close()

    def test_check_env_rendering(self):
        import isc3.gym  # noqa: F401
        env = gymnasium.make("isc3/TeleopGain-v0", render_mode="rgb_array", render_size=(64, 48), config_toml=SMALL)
        self.assertEqual(env.metadata["render_fps"], 120.0)
        checked(check_env, env.unwrapped)
        env.reset(seed=1)
        frame = env.render()
        self.assertEqual((frame.shape, frame.dtype), ((48, 64, 3), np.uint8))
        self.assertGreater(int(frame.max()) - int(frame.min()), 50)  # not blank
        env.close()

    def test_default_config(self):
        import isc3.gym  # noqa: F401
        env = gymnasium.make("isc3/TeleopGain-v0", render_size=(64, 48))  # 1200-slot episodes, PSNR 10-50 dB
        checked(check_env, env.unwrapped)
        env.close()


@unittest.skipUnless(HAVE_GYMNASIUM, WHY)
class Wrappers(unittest.TestCase):
    def test_a_wrapper_stack(self):
        import isc3.gym  # noqa: F401
        from gymnasium.wrappers import NormalizeObservation, NormalizeReward, TimeLimit
        env = gymnasium.make("isc3/TeleopGain-v0", config_toml=SMALL)
        env = TimeLimit(NormalizeReward(NormalizeObservation(env), gamma=0.99), max_episode_steps=50)
        obs, _ = env.reset(seed=1)
        steps, done = 0, False
        while not done:
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            self.assertTrue(np.all(np.isfinite(obs)) and np.isfinite(r))
            steps, done = steps + 1, term or trunc
        self.assertEqual((steps, term, trunc), (50, False, True))
        env.close()

    def test_the_agents_scaling(self):
        import isc3.gym
        raw = gymnasium.make("isc3/TeleopGain-v0", config_toml=SMALL)
        env = isc3.gym.ScaleReward(isc3.gym.ScaleObservation(gymnasium.make("isc3/TeleopGain-v0", config_toml=SMALL)))
        o_raw, _ = raw.reset(seed=4)
        o, _ = env.reset(seed=4)
        self.assertIn(o, env.observation_space)
        sigma2 = float(o_raw[4])  # 480 mm² at 30 dB
        self.assertAlmostEqual(float(o[4]), (np.log10(sigma2) - 2.68) / 2, places=5)
        dl = 5.0 + 0.2 * np.sqrt(3 * sigma2)
        for _ in range(40):
            k = env.action_space.sample()
            o_raw, r_raw, *_ = raw.step(k)
            o, r, _, _, info = env.step(k)
            self.assertIn(o, env.observation_space)
            np.testing.assert_allclose(o[:3], np.clip(o_raw[:3] / 20.0, -10, 10), rtol=1e-6)
            self.assertEqual(info["reward_raw"], r_raw)
            self.assertAlmostEqual(r, r_raw / (10 * dl * dl), places=9)
        raw = gymnasium.make("isc3/TeleopUpdate-v0", config_toml=SMALL)
        upd = isc3.gym.ScaleObservation(gymnasium.make("isc3/TeleopUpdate-v0", config_toml=SMALL))
        o_raw, o = raw.reset(seed=4)[0], upd.reset(seed=4)[0]
        self.assertEqual(o.shape, (3,))
        for _ in range(30):  # 10 warm-up sends, then 20 skips: tau grows
            o_raw, o = raw.step(0)[0], upd.step(0)[0]
            self.assertIn(o, upd.observation_space)
            self.assertAlmostEqual(float(o[0]), float(np.clip(o_raw[0], -10, 10)), places=6)
            self.assertAlmostEqual(float(o[1]), min(float(o_raw[1]) / 80, 10), places=6)  # tau over T = 80 slots
            self.assertAlmostEqual(float(o[2]), (np.log10(float(o_raw[2])) - 2.68) / 2, places=5)
        self.assertGreater(float(o_raw[1]), 10)

    def test_segment_end_as_truncation(self):
        import isc3.gym  # noqa: F401
        env = gymnasium.make("isc3/TeleopGain-v0", config_toml=SMALL, segment_end="truncated")
        env.reset(seed=1)
        for n in range(150):
            _, _, term, trunc, _ = env.step(np.zeros(1, np.float32))
            self.assertFalse(term)
        self.assertTrue(trunc)
        with self.assertRaises(ValueError):
            gymnasium.make("isc3/TeleopGain-v0", segment_end="sometimes")

    def test_async_vector_env(self):
        import isc3.gym  # noqa: F401
        from gymnasium.vector import AsyncVectorEnv
        fns = [lambda: gymnasium.make("isc3/TeleopGain-v0", config_toml=SMALL) for _ in range(3)]
        vec = AsyncVectorEnv(fns)
        obs, _ = vec.reset(seed=10)
        self.assertEqual(obs.shape, (3, 5))
        singles = [isc3.SingleAgentEnv("gain", SMALL) for _ in range(3)]
        for i, s in enumerate(singles):  # env i is seeded 10 + i
            self.assertEqual(obs[i].tolist(), s.reset(seed=10 + i)[0].tolist())
        ends = 0
        for t in range(160):  # past the end of the 150-slot episodes: auto-reset
            obs, r, term, trunc, _ = vec.step(np.full((3, 1), 0.2, np.float32))
            self.assertEqual((obs.shape, r.shape), ((3, 5), (3,)))
            ends += int(term.sum() + trunc.sum())
        self.assertEqual(ends, 3)
        vec.close()
        for s in singles:
            s.close()

    def test_make_vec_async(self):
        import isc3.gym  # noqa: F401
        vec = gymnasium.make_vec("isc3/TeleopUpdate-v0", num_envs=2, vectorization_mode="async",
                                 config_toml=SMALL)
        obs, _ = vec.reset(seed=1)
        self.assertEqual(obs.shape, (2, 3))
        obs, r, term, trunc, _ = vec.step(np.array([1, 0]))
        self.assertEqual(r.shape, (2,))
        vec.close()


if __name__ == "__main__":
    if not HAVE_GYMNASIUM:
        print(f"test_python_gym: skipped: {WHY}")
    unittest.main(verbosity=2)
