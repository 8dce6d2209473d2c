"""isc3.pettingzoo with the real PettingZoo: parallel_api_test and parallel_seed_test on parallel_env(),
api_test on the AEC view. Skips (exit 0) when pettingzoo does not import; ISC3_PYDEPS (folders joined by
':') is added to sys.path first, for a pettingzoo run from source. Run with Debian's python3; ISC3_LIBRARY
names the built library (ctest sets it)."""
import unittest

from python_support import SMALL, warned  # also puts ISC3_PYDEPS on sys.path

try:
    import gymnasium
    import numpy as np
    import pettingzoo  # noqa: F401
    from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test
    HAVE_PETTINGZOO, WHY = True, ""
except ImportError as e:
    HAVE_PETTINGZOO, WHY = False, f"pettingzoo does not import ({e}); pip install pettingzoo, or set ISC3_PYDEPS"

import isc3



def no_warnings(fn, *args, **kwargs):
    """fn(*args, **kwargs); fails on any warning."""
    return warned(fn, *args, **kwargs)


@unittest.skipUnless(HAVE_PETTINGZOO, WHY)
class PettingZooApi(unittest.TestCase):
    def test_parallel_api_test(self):
        import isc3.pettingzoo
        env = isc3.pettingzoo.parallel_env()  # the default config: 1200-slot episodes
        self.assertIsInstance(env, pettingzoo.ParallelEnv)
        no_warnings(parallel_api_test, env, num_cycles=1300)  # the whole episode, twice
        env.close()
        env = isc3.pettingzoo.parallel_env(config_toml=SMALL)
        no_warnings(parallel_api_test, env, num_cycles=200)
        env.close()

    def test_parallel_seed_test(self):
        import isc3.pettingzoo
        no_warnings(parallel_seed_test, lambda: isc3.pettingzoo.parallel_env(config_toml=SMALL))

    def test_aec_api_test(self):
        import isc3.pettingzoo
        api_test(isc3.pettingzoo.env(config_toml=SMALL), num_cycles=400)  # warns: the agents' observations differ

    def test_spaces_and_agents(self):
        import isc3.pettingzoo
        env = isc3.pettingzoo.parallel_env(config_toml=SMALL)
        self.assertEqual(env.possible_agents, ["update", "gain"])
        self.assertEqual(env.agents, [])
        self.assertIsInstance(env.action_space("update"), gymnasium.spaces.Discrete)
        self.assertEqual(env.action_space("gain").shape, (1,))
        self.assertEqual(env.observation_space("gain").shape, (5,))
        self.assertEqual(float(env.observation_space("update").high[1]), 150.0)
        with self.assertRaises(ValueError):
            env.observation_space("nobody")
        obs, infos = env.reset(seed=5)
        self.assertEqual(env.agents, ["update", "gain"])
        plain = isc3.ParallelEnv(SMALL)
        pobs, _ = plain.reset(seed=5)  # the same episode as the binding's own view
        for t in range(150):
            acts = {"update": t % 2, "gain": np.array([0.3], np.float32)}
            obs, rew, term, trunc, infos = env.step(acts)
            pobs, prew, _, _, _ = plain.step(acts)
            self.assertEqual(rew, prew)
            for a in env.possible_agents:
                self.assertIn(obs[a], env.observation_space(a))
                self.assertEqual(obs[a].tolist(), pobs[a].tolist())
        self.assertEqual(env.agents, [])
        self.assertTrue(all(term.values()))
        with self.assertRaises(TypeError):  # the slip: a dict where the gain action goes
            env.reset(seed=1)
            env.step({"update": 1, "gain": {"k": 0.0}})
        env.close()
        plain.close()

    def test_render(self):
        import isc3.pettingzoo
        env = isc3.pettingzoo.parallel_env(config_toml=SMALL, render_mode="rgb_array", render_size=(64, 48))
        self.assertEqual(env.metadata["render_fps"], 120.0)
        env.reset(seed=1)
        frame = env.render()
        self.assertEqual((frame.shape, frame.dtype), ((48, 64, 3), np.uint8))
        self.assertIsNone(isc3.pettingzoo.parallel_env(config_toml=SMALL).render())
        env.close()


if __name__ == "__main__":
    if not HAVE_PETTINGZOO:
        print(f"test_python_pettingzoo: skipped: {WHY}")
    unittest.main(verbosity=2)
