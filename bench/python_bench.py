#!/usr/bin/env python3
"""The Python module's costs against the C++ calls it wraps, measured in one process (issue 21):

1. the cached gravity field at 10^5 points on Itokawa q16 (preprocessed here): hopnav.Body.gravity
   from Python against dynamics::field_batch timed in C++ (hopnav._hopnav._bench_gravity), medians of
   the repeats, both on every core;
2. HopEnv.step against the C++ episode step (rl::Episode, hopnav._hopnav._bench_episodes) on one
   thread: the same episodes (seed, r) with the same command, so the very same hops.

Usage: PYTHONPATH=build/python python3 bench/python_bench.py [--shapes ../shared/shapes]
[--hopnav build/bin/hopnav] [--repeats 15] [--episodes 40]. Prints a Markdown table (docs/python.md).
"""
import argparse
import os
import pathlib
import statistics
import subprocess
import tempfile
import time

import numpy as np

import hopnav
from hopnav import _hopnav


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--shapes", default=os.environ.get("HOPNAV_SHAPES_DIR", "../shared/shapes"))
    ap.add_argument("--hopnav", default="build/bin/hopnav")
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--episodes", type=int, default=40)
    a = ap.parse_args()
    q16 = pathlib.Path(a.shapes) / "itokawa_gaskell_q16_3072f.obj"
    if not q16.exists():
        raise SystemExit(f"shape data not found: {q16}")
    with tempfile.TemporaryDirectory() as d:
        body_file = pathlib.Path(d) / "q16.h5"
        subprocess.run([a.hopnav, "preprocess", str(q16), "--density", "1900", "--period-hours", "12.1324", "--eigenfunctions", "16",
                        "--out", str(body_file)], check=True, capture_output=True)
        body = hopnav.Body(str(body_file))
        rows = []

        # 1. Cached field, 10^5 points 0-50 m above random vertices (inside the field's tables).
        rng = np.random.default_rng(1)
        v = rng.integers(len(body.vertices), size=100_000)
        points = np.ascontiguousarray(body.vertices[v] + rng.uniform(0.5, 50.0, size=(100_000, 1)) * body.fields()["normal"][v])
        body.gravity(points)  # warm: load the tables
        py_times = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            body.gravity(points)
            py_times.append(time.perf_counter() - t0)
        cpp_times = _hopnav._bench_gravity(body, points, a.repeats)
        py_m, cpp_m = statistics.median(py_times), statistics.median(cpp_times)
        rows.append(("cached field, 10^5 points, q16 (all cores)", f"{1e3 * py_m:.2f} ms", f"{1e3 * cpp_m:.2f} ms", py_m / cpp_m, "<= 1.1"))

        # 2. HopEnv.step against rl::Episode::step, one thread, the same hops.
        scenario_file = pathlib.Path(d) / "q16.toml"
        scenario_file.write_text('''shape = "itokawa_gaskell_q16_3072f.obj"
[scenarios.flat]
start_m = [-125.7, 32.5, 94.8]
goals = [{ centre_m = [0.6, 2.9, 123.1], radius_m = 25.0 }]
features = "geodesic-sites+slope"
horizon_hours = 24
''')
        scenario = hopnav.Scenario(f"{scenario_file}:flat")
        env = hopnav.HopEnv(body, scenario, continuous=True)
        command = np.array([90.0, 0.6 * env.grid["v_max_m_s"]])
        cpp_s, cpp_hops = _hopnav._bench_episodes(env.simulator, scenario, 9, a.episodes, float(command[0]), float(command[1]))
        t0 = time.perf_counter()
        steps = 0
        for r in range(a.episodes):
            env.reset(seed=9 if r == 0 else None, options={"episode": r})
            done = False
            while not done:
                _, _, terminated, truncated, _ = env.step(command)
                done = terminated or truncated
                steps += 1
        py_s = time.perf_counter() - t0
        assert steps == cpp_hops, (steps, cpp_hops)
        py_rate, cpp_rate = steps / py_s, cpp_hops / cpp_s
        rows.append((f"HopEnv.step vs rl::Episode::step, {steps} hops (1 thread)", f"{py_rate:.0f} hops/s", f"{cpp_rate:.0f} hops/s",
                     py_rate / cpp_rate, ">= 0.9"))

    print("| what | Python | C++ | ratio (Python / C++) | asked |")
    print("|---|---|---|---|---|")
    for what, p, c, ratio, asked in rows:
        print(f"| {what} | {p} | {c} | {ratio:.3f} | {asked} |")


if __name__ == "__main__":
    main()
