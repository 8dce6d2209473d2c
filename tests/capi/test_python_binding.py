"""Python binding tests: the contracts Gymnasium's check_env and PettingZoo's parallel_api_test check,
written out (neither can be installed here), plus determinism and errors. Run with Debian's python3."""
import math
import os
import random
import struct
import tempfile
import threading
import unittest

import isc3
from python_support import SMALL


def as_list(x):
    return [float(v) for v in x]


class ParallelApi(unittest.TestCase):
    def setUp(self):
        self.env = isc3.ParallelEnv(SMALL)

    def tearDown(self):
        self.env.close()

    def test_agents_and_spaces(self):
        env = self.env
        self.assertEqual(env.possible_agents, ["update", "gain"])
        for a in env.possible_agents:
            self.assertIs(env.observation_space(a), env.observation_space(a))  # same object every call
            self.assertIs(env.action_space(a), env.action_space(a))
        self.assertIsInstance(env.action_space("update"), isc3.Discrete)
        self.assertEqual(env.action_space("update").n, 2)
        self.assertEqual(env.observation_space("update").shape, (3,))
        self.assertEqual(env.observation_space("gain").shape, (5,))
        self.assertEqual(env.action_space("gain").low, (-1.0,))

    def test_reset_and_step_contract(self):
        env = self.env
        obs, infos = env.reset(seed=3)
        self.assertEqual(set(obs), set(env.agents))
        self.assertEqual(set(infos), set(env.agents))
        for a in env.agents:
            self.assertTrue(env.observation_space(a).contains(obs[a]), (a, obs[a]))
        rng = random.Random(0)
        steps = 0
        while env.agents:
            actions = {a: env.action_space(a).sample(rng) for a in env.agents}
            obs, rew, term, trunc, infos = env.step(actions)
            steps += 1
            for d in (obs, rew, term, trunc, infos):
                self.assertEqual(set(d), set(isc3.AGENTS))
            for a in isc3.AGENTS:
                self.assertIsInstance(rew[a], float)
                self.assertTrue(math.isfinite(rew[a]))
                self.assertIsInstance(term[a], bool)
                self.assertIsInstance(trunc[a], bool)
                self.assertIsInstance(infos[a], dict)
                self.assertTrue(env.observation_space(a).contains(obs[a]), (a, obs[a]))
        self.assertEqual(steps, 150)
        self.assertTrue(term["update"] and term["gain"])
        with self.assertRaises(isc3.StateError):
            env.step({"update": 1, "gain": 0.0})

    def test_gain_observation_is_the_rx_state_after_the_motion(self):
        # Computed by the library (isc3_env_next_gain_obs): [x~ - x_bar, delivered, sigma^2] as float32.
        env = self.env
        obs, _ = env.reset(seed=4)
        self.assertEqual(as_list(obs["gain"])[:4], [0.0, 0.0, 0.0, 0.0])
        self.assertEqual(float(obs["gain"][4]), float(obs["update"][2]))
        f32 = lambda v: struct.unpack("f", struct.pack("f", v))[0]
        for t in range(30):
            obs, _, _, _, infos = env.step({"update": t % 2, "gain": 0.1})
            i = infos["gain"]
            want = [f32(i["x_tilde"][j] - i["x_bar"][j]) for j in range(3)]
            self.assertEqual(as_list(obs["gain"])[:3], want)
            self.assertEqual(float(obs["gain"][3]), 1.0 if i["delivered"] else 0.0)

    def test_same_seed_same_rollout(self):
        def rollout(seed):
            env = isc3.ParallelEnv(SMALL)
            obs, _ = env.reset(seed=seed)
            out = [as_list(obs["update"])]
            rng = random.Random(1)
            while env.agents:
                obs, rew, _, _, _ = env.step({"update": rng.randrange(2), "gain": [rng.uniform(-1, 1)]})
                out.append(as_list(obs["update"]) + as_list(obs["gain"]) + [rew["update"], rew["gain"]])
            env.close()
            return out
        self.assertEqual(rollout(5), rollout(5))
        self.assertNotEqual(rollout(5), rollout(6))

    def test_bad_actions(self):
        env = self.env
        env.reset(seed=1)
        with self.assertRaises(isc3.Isc3Error) as cm:
            env.step({"update": 1})
        self.assertIn("missing", str(cm.exception))
        for _ in range(10):
            env.step({"update": 1, "gain": 0.0})  # past warm-up
        with self.assertRaises(isc3.Isc3Error) as cm:
            env.step({"update": 3, "gain": 0.0})
        self.assertEqual(cm.exception.status, 1)
        self.assertIn("a = 3", str(cm.exception))


class Render(unittest.TestCase):
    def test_rgb_array(self):
        env = isc3.ParallelEnv(SMALL, render_mode="rgb_array", render_size=(80, 60))
        env.reset(seed=2)
        for _ in range(20):
            env.step({"update": 1, "gain": [0.0]})
        img = env.render()
        img2 = env.render()
        if isc3._np is not None:
            self.assertEqual(img.shape, (60, 80, 3))
            self.assertEqual(img.dtype.name, "uint8")
            self.assertGreater(int(img.max()) - int(img.min()), 50)  # not blank
            self.assertTrue((img == img2).all())
        else:
            self.assertEqual(len(img), 80 * 60 * 3)
        self.assertIsNone(isc3.ParallelEnv(SMALL).render())
        env.close()


class GymnasiumApi(unittest.TestCase):
    def check_env(self, env):
        obs, info = env.reset(seed=11)
        self.assertIsInstance(info, dict)
        self.assertTrue(env.observation_space.contains(obs), obs)
        obs2, _ = env.reset(seed=11)
        self.assertEqual(as_list(obs), as_list(obs2))
        rng = random.Random(2)
        n, done = 0, False
        while not done:
            res = env.step(env.action_space.sample(rng))
            self.assertEqual(len(res), 5)
            obs, r, terminated, truncated, info = res
            self.assertIsInstance(r, float)
            self.assertIsInstance(terminated, bool)
            self.assertIsInstance(truncated, bool)
            self.assertIsInstance(info, dict)
            self.assertTrue(env.observation_space.contains(obs), obs)
            done = terminated or truncated
            n += 1
        self.assertEqual(n, 150)
        with self.assertRaises(isc3.Isc3Error):
            env.step(env.action_space.sample(rng))

    def test_gain_agent(self):
        env = isc3.SingleAgentEnv("gain", SMALL)
        self.check_env(env)
        # The built-in update agent ("always") sends every slot: DC = 1.
        env.reset(seed=1)
        done = False
        while not done:
            _, _, t, tr, info = env.step([0.0])
            done = t or tr
        self.assertEqual(info["dc"], 1.0)
        self.assertAlmostEqual(info["K"], 15.0)
        env.close()

    def test_update_agent(self):
        env = isc3.SingleAgentEnv("update", SMALL)
        self.check_env(env)
        env.reset(seed=1)
        done, sent = False, 0
        while not done:
            _, _, t, tr, info = env.step(0)
            done = t or tr
        self.assertAlmostEqual(info["dc"], 10 / 150)  # only the warm-up was sent
        self.assertAlmostEqual(info["K"], 15.0)  # built-in fixed gain
        env.close()

    def test_config_errors_are_clear(self):
        with self.assertRaises(isc3.Isc3Error) as cm:
            isc3.ParallelEnv("[channel]\nloss_p = 3\n")
        self.assertEqual(cm.exception.status, 4)
        self.assertIn("channel.loss_p", str(cm.exception))
        with self.assertRaises(ValueError):
            isc3.SingleAgentEnv("nobody")


def rollout(env, seed, steps=30, bad_every=0, case=None):
    """Observations and rewards of `steps` slots after reset(seed) (seed None: the next episode); with
    bad_every, a step with a NaN gain before every bad_every-th slot, which `case` asserts is refused."""
    obs, _ = env.reset(seed=seed)
    out = [as_list(obs["update"])]
    rng = random.Random(1)
    for t in range(steps):
        a, k = rng.randrange(2), rng.uniform(-1, 1)
        if bad_every and t % bad_every == 0:
            with case.assertRaises(ValueError):
                env.step({"update": a, "gain": [float("nan")]})
        obs, rew, _, _, _ = env.step({"update": a, "gain": [k]})
        out.append(as_list(obs["update"]) + as_list(obs["gain"]) + [rew["update"], rew["gain"]])
    return out


class PythonSemantics(unittest.TestCase):
    """What Python and Gymnasium users expect of the binding."""

    def setUp(self):
        self.env = isc3.ParallelEnv(SMALL)

    def tearDown(self):
        self.env.close()

    def test_reset_without_seed_draws_new_episodes_from_a_seeded_generator(self):
        first = rollout(self.env, 5)
        nxt = [rollout(self.env, None) for _ in range(2)]
        self.assertNotEqual(nxt[0], nxt[1])
        self.assertNotEqual(nxt[0], first)
        other = isc3.ParallelEnv(SMALL)
        self.assertEqual(rollout(other, 5), first)
        self.assertEqual([rollout(other, None) for _ in range(2)], nxt)  # seeded once: reproducible
        other.close()
        g = isc3.SingleAgentEnv("gain", SMALL)
        g.reset(seed=3)
        o1 = as_list(g.step([0.0])[0])
        g.reset()
        o2 = as_list(g.step([0.0])[0])
        self.assertNotEqual(o1, o2)
        g.close()

    def test_integers_and_types_are_checked(self):
        env = self.env
        for bad in (2**64, -1):
            with self.assertRaises(ValueError):
                env.reset(seed=bad)
        for bad in ("1", 1.5, None.__class__):
            with self.assertRaises(TypeError):
                env.reset(seed=bad)
        env.reset(seed=2**64 - 1)
        with self.assertRaises(ValueError) as cm:
            env.step({"update": 2**32 + 1, "gain": 0.0})  # not 1 through a 32-bit truncation
        self.assertIn("a = 4294967297", str(cm.exception))
        with self.assertRaises(TypeError):
            env.step({"update": "1", "gain": 0.0})
        with self.assertRaises(TypeError):
            env.step({"update": 1, "gain": "fast"})
        with self.assertRaises(TypeError):
            env.step([1, 0.0])
        with self.assertRaises(ValueError):
            env.step({"update": 1, "gain": [0.0, 1.0]})
        with self.assertRaises(ValueError):
            env.step({"update": 1, "gain": 0.0, "nobody": 1})
        with self.assertRaises(ValueError):
            env.observation_space("nobody")
        with self.assertRaises(ValueError):
            isc3.VectorEnv(0, config_toml=SMALL)
        with self.assertRaises(TypeError):
            isc3.ParallelEnv(3)
        with self.assertRaises(ValueError):
            isc3.ParallelEnv(SMALL, episode_slots=0)

    def test_a_refused_step_changes_nothing(self):
        want = rollout(self.env, 8)
        got = rollout(isc3.ParallelEnv(SMALL), 8, bad_every=4, case=self)  # a NaN gain every 4th slot, refused
        self.assertEqual(got, want)

    def test_render_right_after_reset_and_metadata(self):
        for env in (isc3.ParallelEnv(SMALL, render_mode="rgb_array", render_size=(64, 48)),
                    isc3.SingleAgentEnv("gain", SMALL, render_mode="rgb_array", render_size=(64, 48))):
            self.assertEqual(env.metadata["render_modes"], ["rgb_array"])
            self.assertEqual(env.metadata["render_fps"], 120.0)
            if isinstance(env, isc3.ParallelEnv):
                env.reset(seed=1)
            else:
                env.reset(seed=1)
            img = env.render()
            if isc3._np is not None:
                self.assertEqual(img.shape, (48, 64, 3))
                self.assertGreater(int(img.max()) - int(img.min()), 50)
            env.close()
        with self.assertRaises(ValueError):
            isc3.ParallelEnv(SMALL, render_mode="human")

    def test_config_path_dotted_keys_and_policies(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "c.toml")
            with open(path, "w") as f:
                f.write(SMALL)
            for agent in ("gain", "update"):
                env = isc3.SingleAgentEnv(agent, config_path=path)
                env.reset(seed=1)
                n, done = 0, False
                while not done:
                    _, _, t, tr, _ = env.step(env.action_space.sample(random.Random(n)))
                    n, done = n + 1, t or tr
                self.assertEqual(n, 150)
                env.close()
            with self.assertRaises(isc3.IoError) as cm:
                isc3.SingleAgentEnv("gain", config_path=d)  # a directory
            self.assertEqual(cm.exception.status, 5)
            self.assertIn("not a regular file", str(cm.exception))
        with self.assertRaises(isc3.IoError):
            isc3.ParallelEnv(config_path="/nonexistent/c.toml")
        dotted = 'episode.length_slots = 50\nepisode.warmup_slots = 5\nenv.psnr_mode = "fixed"\n'
        env = isc3.SingleAgentEnv("update", dotted, other_policy="fixed")
        env.reset(seed=2)
        n, done = 0, False
        while not done:
            _, _, t, tr, _ = env.step(1)
            n, done = n + 1, t or tr
        self.assertEqual(n, 50)
        env.close()
        with self.assertRaises(ValueError):
            isc3.SingleAgentEnv("gain", SMALL, other_policy='always"\n[x]\ny = "1')
        with self.assertRaises(ValueError):
            isc3.SingleAgentEnv("update", SMALL, other_policy="always")  # a gain policy is needed

    def test_bounds_suit_float32_boxes(self):
        big = struct.unpack("f", struct.pack("f", 3.4028234663852886e38))[0]
        for agent in isc3.AGENTS:
            for space in (self.env.observation_space(agent), self.env.action_space(agent)):
                for v in getattr(space, "low", ()) + getattr(space, "high", ()):
                    self.assertTrue(math.isinf(v) or abs(v) <= big, (agent, v))
        self.assertEqual(self.env.observation_space("update").high[1], 150.0)  # tau <= episode length

    def test_close_while_another_thread_steps(self):
        rounds, stale = 200, 0
        for r in range(rounds):
            env = isc3.ParallelEnv(SMALL)
            env.reset(seed=r)
            seen = []

            def stepper():
                try:
                    for _ in range(1000):
                        if not env.agents:
                            env.reset(seed=1)
                        env.step({"update": 1, "gain": 0.0})
                except isc3.StaleHandle:
                    seen.append("stale")
                except Exception as e:  # noqa: BLE001 - anything else fails the test
                    seen.append(repr(e))

            t = threading.Thread(target=stepper)
            t.start()
            env.close()
            t.join()
            self.assertIn(seen, ([], ["stale"]))
            stale += len(seen)
        self.assertGreater(stale, 0)


class VectorApi(unittest.TestCase):
    """isc3.VectorEnv: env i equals a single env seeded seed + i, auto-reset with seed + i + n * episode,
    the fused step equals the two phases, bad input is an Isc3Error."""

    N, SEED, SLOTS = 3, 11, 320  # 320 slots cross two episode ends of 150 slots

    def actions(self, t):
        rng = random.Random(1000 + t)
        return [rng.random() < 0.4 for _ in range(self.N)], [rng.uniform(-1, 1) for _ in range(self.N)]

    def test_env_i_equals_a_single_env_and_auto_resets(self):
        vec = isc3.VectorEnv(self.N, threads=2, config_toml=SMALL)
        self.assertEqual(vec.num_envs, self.N)
        singles = [isc3.ParallelEnv(SMALL) for _ in range(self.N)]
        episodes = [0] * self.N
        uo = vec.reset(self.SEED)
        for i, env in enumerate(singles):
            obs, _ = env.reset(seed=self.SEED + i)
            self.assertEqual(as_list(uo[i]), as_list(obs["update"]))
        ends = 0
        for t in range(self.SLOTS):
            a, k = self.actions(t)
            vec.step_update(a)
            uo, ru, rg, term, trunc, infos = vec.step_gain(k)
            self.assertEqual(len(infos), self.N)
            for i, env in enumerate(singles):
                obs, rewards, terms, truncs, info = env.step({"update": int(a[i]), "gain": [k[i]]})
                self.assertEqual(float(ru[i]), rewards["update"], (t, i))
                self.assertEqual(float(rg[i]), rewards["gain"], (t, i))
                self.assertEqual(infos[i]["x_bar"], info["update"]["x_bar"], (t, i))
                self.assertEqual(bool(term[i]), terms["update"])
                if terms["update"] or truncs["update"]:
                    ends += 1
                    episodes[i] += 1
                    obs, _ = env.reset(seed=self.SEED + i + self.N * episodes[i])
                self.assertEqual(as_list(uo[i]), as_list(obs["update"]), (t, i))
        self.assertEqual(ends, 2 * self.N)
        vec.close()
        for env in singles:
            env.close()

    def test_fused_step_equals_two_phases(self):
        two, fused = isc3.VectorEnv(self.N, config_toml=SMALL), isc3.VectorEnv(self.N, config_toml=SMALL)
        two.reset(self.SEED)
        fused.reset(self.SEED)
        for t in range(40):
            a, k = self.actions(t)
            go = two.step_update(a)
            uo, ru, rg, term, trunc, _ = two.step_gain(k)
            uo2, go2, ru2, rg2, term2, trunc2, _ = fused.step(a, k)
            self.assertEqual([as_list(r) for r in go], [as_list(r) for r in go2])
            self.assertEqual([as_list(r) for r in uo], [as_list(r) for r in uo2])
            self.assertEqual(as_list(ru), as_list(ru2))
            self.assertEqual(as_list(rg), as_list(rg2))
        two.close()
        fused.close()

    def test_bad_input_is_an_error_and_the_env_survives(self):
        vec = isc3.VectorEnv(2, config_toml=SMALL)
        with self.assertRaises(isc3.Isc3Error) as cm:
            vec.step_update([1, 1])  # before reset
        self.assertEqual(cm.exception.status, 6)
        vec.reset(1)
        with self.assertRaises(isc3.Isc3Error) as cm:
            vec.step_update([1])
        self.assertEqual(cm.exception.status, 1)
        self.assertIn("1 actions for 2 environments", str(cm.exception))
        with self.assertRaises(isc3.Isc3Error) as cm:
            vec.step_update([1, 2])
        self.assertEqual(cm.exception.status, 1)
        vec.step_update([1, 0])
        with self.assertRaises(isc3.Isc3Error) as cm:
            vec.step_gain([0.0, float("nan")])
        self.assertEqual(cm.exception.status, 1)
        uo, *_ = vec.step_gain([0.0, 0.5])  # still usable after the refused calls
        self.assertTrue(all(math.isfinite(v) for row in uo for v in row))
        vec.close()
        with self.assertRaises(isc3.Isc3Error) as cm:
            isc3.VectorEnv(0, config_toml=SMALL)
        self.assertEqual(cm.exception.status, 1)


if __name__ == "__main__":
    unittest.main(verbosity=2)
