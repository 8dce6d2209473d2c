#!/usr/bin/python3
"""How well can any linear receiver know the operator's position when only a fraction of the samples
arrive?  A feasibility bound for the DC / S_e targets of docs/rl.md.

For each PSNR the script adds the channel's noise (docs/spec.md §3.4, sigma per axis from the PSNR) to the
held-out operator paths (Touch mm mapped to Panda mm with the docs/spec.md §2 default boxes) and estimates the
position with a constant-velocity Kalman filter per axis, robot-free (estimation error only):
  all       every sample arrives (what Case 1 receives);
  every S   every S-th sample after the warm-up (in 1200-slot episodes with the
            80 warm-up slots, S = 7 gives DC 0.2);
  trigger   an event-triggered Tx that mirrors the Rx's filter on the clean signal and also knows the
            filter's covariance (both are independent of the noise), and sends when the Rx's expected
            squared error exceeds a threshold: the best a Tx can do with what it knows;
  smoother  the Rauch-Tung-Striebel smoother on every 7th sample (uses future samples: not causal,
            an optimistic reference only).
The process noise q is chosen per row, on these same paths, from a grid (so the bound is optimistic).
The error is the mean of ||estimate - path|| in mm after the warm-up. A receiver that does better than
these rows needs a motion prior stronger than constant velocity.

  /usr/bin/python3 scripts/receiver_bound.py --trajectories out/evaldata/test [--psnr 20,30] [--out F.csv]
"""
import argparse
import csv
import glob
import os
import sys

import numpy as np

TOUCH_LO, TOUCH_HI = np.array([-105.0, -100.0, -220.0]), np.array([263.0, 150.0, 100.0])
PANDA_LO, PANDA_HI = np.array([-200.0, -200.0, 0.0]), np.array([200.0, 200.0, 400.0])
BOX_SQ = 480000.0  # ||x_b,u - x_b,l||^2 in mm^2 (docs/spec.md §3.4)
F = np.array([[1.0, 1.0], [0.0, 1.0]])


def load_episodes(path, slots):
    """The file's path in Panda mm, cut into consecutive episodes of `slots` slots."""
    d = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if d.shape[1] != 4:
        sys.exit(f"{path}: expected the columns t,x,y,z")
    x = PANDA_LO + (d[:, 1:4] - TOUCH_LO) / (TOUCH_HI - TOUCH_LO) * (PANDA_HI - PANDA_LO)
    return [x[k:k + slots] for k in range(0, len(x) - slots + 1, slots)]


def kalman(path, z, sigma, q, warmup, every=None, thr=None):
    """Causal CV Kalman filter, 3 axes at once (they share the covariance). Returns (mean error, DC)."""
    Q = q * np.array([[0.25, 0.5], [0.5, 1.0]])
    R = sigma * sigma
    xr = np.stack([z[0], np.zeros(3)], 1)     # the Rx's filter on the noisy samples
    xm = np.stack([path[0], np.zeros(3)], 1)  # the Tx's mirror of it on the clean path
    P = np.diag([R, 1.0])
    est = np.zeros_like(path)
    sent = 0
    for i in range(len(path)):
        if i > 0:
            xr, xm, P = xr @ F.T, xm @ F.T, F @ P @ F.T + Q
        if i < warmup:
            send = True
        elif every is not None:
            send = (i - warmup) % every == 0
        else:  # expected squared error of the Rx = squared bias (mirror) + noise part (covariance)
            send = np.sum((xm[:, 0] - path[i]) ** 2) + 3 * P[0, 0] > thr
        if send:
            sent += 1
            K = P[:, 0] / (P[0, 0] + R)
            xr = xr + np.outer(z[i] - xr[:, 0], K)
            xm = xm + np.outer(path[i] - xm[:, 0], K)
            P = P - np.outer(K, P[0, :])
        est[i] = xr[:, 0]
    return np.linalg.norm(est - path, axis=1)[warmup:].mean(), sent / len(path)


def smoother(path, z, sigma, q, warmup, every):
    Q = q * np.array([[0.25, 0.5], [0.5, 1.0]])
    R = sigma * sigma
    n = len(path)
    xs, xp = np.zeros((n, 3, 2)), np.zeros((n, 3, 2))
    Ps, Pp = np.zeros((n, 2, 2)), np.zeros((n, 2, 2))
    x = np.stack([z[0], np.zeros(3)], 1)
    P = np.diag([R, 1.0])
    for i in range(n):
        if i > 0:
            x, P = x @ F.T, F @ P @ F.T + Q
        xp[i], Pp[i] = x, P
        if i < warmup or (i - warmup) % every == 0:
            K = P[:, 0] / (P[0, 0] + R)
            x = x + np.outer(z[i] - x[:, 0], K)
            P = P - np.outer(K, P[0, :])
        xs[i], Ps[i] = x, P
    for i in range(n - 2, -1, -1):
        C = Ps[i] @ F.T @ np.linalg.inv(Pp[i + 1])
        xs[i] = xs[i] + (xs[i + 1] - xp[i + 1]) @ C.T
    return np.linalg.norm(xs[:, :, 0] - path, axis=1)[warmup:].mean()


def ordinal(n):
    """2 -> "2nd", 3 -> "3rd", 7 -> "7th", 12 -> "12th"."""
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trajectories", required=True, help="directory of t,x,y,z CSV files (Touch mm)")
    ap.add_argument("--psnr", default="20,30")
    ap.add_argument("--slots", type=int, default=1200, help="slots per episode, as isc3 eval (DC includes the warm-up)")
    ap.add_argument("--warmup", type=int, default=80)
    ap.add_argument("--seeds", type=int, default=4, help="noise draws per episode")
    ap.add_argument("--every", default="1,4,5,7", help="the every-S-th rows")
    ap.add_argument("--triggers", default="0.3,0.5", help="thresholds of the trigger rows, in units of 3 sigma^2")
    ap.add_argument("--smoother-every", type=int, default=7, help="the non-causal smoother's S (0: no smoother row)")
    ap.add_argument("--out", help="CSV of every row")
    a = ap.parse_args()
    files = sorted(glob.glob(os.path.join(a.trajectories, "*.csv")))
    if not files:
        sys.exit(f"{a.trajectories}: no .csv trajectories")
    paths = [e for f in files for e in load_episodes(f, a.slots)]
    if not paths:
        sys.exit(f"{a.trajectories}: no trajectory has {a.slots} slots")
    qs = [1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0]
    rows = []
    for psnr in [float(p) for p in a.psnr.split(",")]:
        sigma = np.sqrt(BOX_SQ / 10 ** (psnr / 10))
        rng = np.random.default_rng(int(psnr) * 1000 + 1)
        cases = [(p, p + rng.normal(0, sigma, p.shape)) for p in paths for _ in range(a.seeds)]

        def best(fn):
            """min over the q grid of the mean (error, DC) over the cases; fn(path, z, q) -> (error, DC)"""
            return min(tuple(np.mean([fn(p, z, q) for p, z in cases], axis=0)) + (q,) for q in qs)

        def add(name, err, dc, q):
            rows.append({"psnr_db": psnr, "receiver": name, "dc": round(dc, 3), "err_mm": round(err, 2), "q": q})
            print(f"{psnr:5.1f} dB  {name:34s} DC {dc:.3f}  error {err:6.2f} mm  (q = {q:g})", flush=True)

        for S in [int(v) for v in a.every.split(",")]:
            add("all samples (Kalman)" if S == 1 else f"every {ordinal(S)} (Kalman)",
                *best(lambda p, z, q: kalman(p, z, sigma, q, a.warmup, every=S)))
        for t in [float(v) for v in a.triggers.split(",") if v]:
            add(f"trigger thr={t} (Kalman)", *best(lambda p, z, q: kalman(p, z, sigma, q, a.warmup, thr=t * 3 * sigma**2)))
        S = a.smoother_every
        if S > 0:
            add(f"every {ordinal(S)}, smoother (not causal)",
                *best(lambda p, z, q: (smoother(p, z, sigma, q, a.warmup, S), kalman(p, z, sigma, q, a.warmup, every=S)[1])))
    if a.out:
        tmp = a.out + ".tmp"
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        os.replace(tmp, a.out)


if __name__ == "__main__":
    main()
