#!/usr/bin/env python3
"""A standard learner on the gain agent (docs/python.md "A standard learner"): Stable-Baselines3's TD3 on
`isc3/TeleopGain-v0` at one PSNR, the update agent sending every slot, on the raw observations and rewards,
with SB3's VecNormalize, and with isc3.gym's fixed scaling (ScaleObservation + ScaleReward); against every
constant gain k in [-1, 1] (Case 1's K = 15 1/s is k = 0). Every policy is scored by its raw episode return
(the sum of -Huber(e) in mm^2 over the episode) on the same evaluation seeds.

  PYTHONPATH=<stable_baselines3, gymnasium>:capi/python /usr/bin/python3 scripts/sb3_gain.py \
      --psnr 30 --steps 20000 --seed 1 --out out/sb3/gain_30db.csv

Needs torch (Debian's python3-torch), pandas (python3-pandas), numpy, gymnasium and stable_baselines3 on
the path; the library is found as isc3 finds it (ISC3_LIBRARY, the source tree, the install prefix).
Prints a progress line per variant and writes a CSV (variant, k or steps, mean return, its 95 % interval)
and a markdown table beside it.
"""
import argparse
import csv
import os
import sys
import time

import numpy as np

EVAL_SEEDS = range(1000, 1010)


def make_env(psnr, scaled=False):
    import gymnasium
    import isc3.gym
    env = gymnasium.make("isc3/TeleopGain-v0", psnr_db=psnr, segment_end="truncated")
    if scaled:
        env = isc3.gym.ScaleReward(isc3.gym.ScaleObservation(env))
    return env


def episode_return(env, act, seed, obs_map=None):
    """The raw return of one evaluation episode (ScaleReward keeps the raw reward in info)."""
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        o = obs if obs_map is None else obs_map(obs)
        obs, r, term, trunc, info = env.step(act(o))
        total += info.get("reward_raw", r)
        done = term or trunc
    return total


def mean_ci(xs):
    xs = np.asarray(xs, dtype=float)
    half = 2.262 * xs.std(ddof=1) / np.sqrt(len(xs)) if len(xs) > 1 else 0.0  # t(9) for 10 seeds
    return float(xs.mean()), float(half)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--psnr", type=float, default=30.0)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--variants", default="raw,vecnormalize,isc3-scaling",
                    help="which TD3 runs: raw, vecnormalize, isc3-scaling (comma-separated)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    import torch
    from stable_baselines3 import TD3
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize
    torch.set_num_threads(1)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    rows = []

    # Every constant gain.
    env = make_env(a.psnr)
    for k in np.round(np.linspace(-1, 1, 21), 2):
        m, h = mean_ci([episode_return(env, lambda o: np.array([k], dtype=np.float32), s) for s in EVAL_SEEDS])
        rows.append(("constant", f"k={k:g}", m, h))
    best = max((r for r in rows if r[0] == "constant"), key=lambda r: r[2])
    print(f"sb3_gain: constant gains done; best {best[1]} ({best[2]:.4g}), Case 1 (k=0) "
          f"{next(r for r in rows if r[1] == 'k=0')[2]:.4g}", flush=True)

    # TD3 on three views of the env.
    for variant in a.variants.split(","):
        if variant not in ("raw", "vecnormalize", "isc3-scaling"):
            sys.exit(f"sb3_gain: --variants: {variant!r} is not raw, vecnormalize or isc3-scaling")
        t0 = time.time()
        vec = DummyVecEnv([lambda: make_env(a.psnr, scaled=variant == "isc3-scaling")])
        if variant == "vecnormalize":
            vec = VecNormalize(vec, norm_obs=True, norm_reward=True, gamma=0.99)
        vec.seed(a.seed)
        model = TD3("MlpPolicy", vec, seed=a.seed, verbose=0)
        model.learn(total_timesteps=a.steps)
        obs_map = None
        if variant == "vecnormalize":
            vec.training = False
            obs_map = lambda o, v=vec: v.normalize_obs(o)  # noqa: E731
        ev = make_env(a.psnr, scaled=variant == "isc3-scaling")
        act = lambda o, mdl=model: mdl.predict(o, deterministic=True)[0]  # noqa: E731
        m, h = mean_ci([episode_return(ev, act, s, obs_map) for s in EVAL_SEEDS])
        rows.append((f"td3-{variant}", f"steps={a.steps}", m, h))
        print(f"sb3_gain: td3 {variant}: return {m:.4g} ± {h:.3g} ({time.time() - t0:.0f} s, "
              f"{a.steps / (time.time() - t0):.0f} steps/s)", flush=True)

    tmp = a.out + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variant", "setting", "return_mean", "return_ci95"])
        w.writerows([(v, s, f"{m:.6g}", f"{h:.6g}") for v, s, m, h in rows])
    os.replace(tmp, a.out)
    md = [f"Raw episode return (sum of -Huber(e), mm^2) at {a.psnr:g} dB, 10 evaluation seeds, mean ± 95 %:", "",
          "| policy | return |", "|---|---|"]
    md += [f"| constant {best[1]} (the best constant gain) | {best[2]:.4g} ± {best[3]:.3g} |"]
    case1 = next(r for r in rows if r[1] == "k=0")
    md += [f"| constant k=0 (Case 1, K = 15 1/s) | {case1[2]:.4g} ± {case1[3]:.3g} |"]
    md += [f"| TD3, {v[4:]}, {s.split('=')[1]} steps | {m:.4g} ± {h:.3g} |" for v, s, m, h in rows if v.startswith("td3")]
    with open(a.out[:-4] + ".md" if a.out.endswith(".csv") else a.out + ".md", "w") as f:
        f.write("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    sys.exit(main())
