#!/usr/bin/python3
"""Cost of a slot through the Python binding: raw ctypes calls vs the ParallelEnv view, and env-slots
per second of VectorEnv (8 envs, 1 and 2 threads) against ParallelEnv.
Compare with `build/bin/bench_env --benchmark_filter=CApi` (the same slot called from C).
Usage: ISC3_LIBRARY=build/lib/libisc3.so PYTHONPATH=capi/python scripts/bench_python_step.py [--slots N]"""
import argparse
import ctypes as C
import time

import isc3


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--slots", type=int, default=3000)
    args = ap.parse_args()
    cfg = '[env]\npsnr_mode = "fixed"\n'

    env = isc3.ParallelEnv(cfg)
    env.reset(seed=1)
    t0 = time.perf_counter()
    n = 0
    while n < args.slots:
        if not env.agents:
            env.reset(seed=n)
        env.step({"update": n % 3 == 0, "gain": [0.0]})
        n += 1
    parallel_us = (time.perf_counter() - t0) / n * 1e6

    h = env._h
    lib = isc3.load_library()
    h.reset(1)
    t0 = time.perf_counter()
    for i in range(args.slots):
        if lib.isc3_env_step_update(h.id, i % 3 == 0, h.go) != 0:
            h.reset(i)
            continue
        lib.isc3_env_step_gain(h.id, C.c_float(0.0), C.byref(h.info), h.uo)
    raw_us = (time.perf_counter() - t0) / args.slots * 1e6
    print(f"python ctypes, raw two calls per slot: {raw_us:8.1f} us/slot")
    print(f"python ParallelEnv.step (dicts, numpy): {parallel_us:8.1f} us/slot  ({parallel_us / raw_us:.2f}x raw)")
    env.close()

    for threads in (1, 2):
        vec = isc3.VectorEnv(8, threads=threads, config_toml=cfg)
        vec.reset(1)
        steps = max(1, args.slots // 8)
        a, k = [1, 0, 0, 1, 0, 0, 1, 0], [0.0] * 8
        t0 = time.perf_counter()
        for _ in range(steps):
            vec.step(a, k)
        vec_us = (time.perf_counter() - t0) / (steps * 8) * 1e6
        print(f"python VectorEnv.step, 8 envs, {threads} thread(s): {vec_us:8.1f} us/env-slot  "
              f"({parallel_us / vec_us:.2f}x ParallelEnv's slots per second)")
        vec.close()


if __name__ == "__main__":
    main()
