#!/usr/bin/env python3
"""Notebook-style example: a tiny tabular Q-learner on hopnav.HopEnv, compared with the heuristic.

The state is the nearest of K surface anchors (farthest-point sampled vertices) to the rest point;
the action the env's Discrete grid (headings x speeds). Q-learning with epsilon-greedy exploration
on training episodes of one seed, then the greedy table and the "hop toward the goal" heuristic on
the same evaluation episodes (another seed). Everything else — physics, rewards, outcomes — is
hopnav's C++ episode step.

    PYTHONPATH=build/python python3 docs/examples/tabular_q_hopenv.py demo/body.h5 demo/scenarios.toml:flat

(after `hopnav demo --out demo`; options: --anchors 32 --train 3000 --eval 200; about 10 s on 2 cores).
"""
import argparse

import numpy as np

import hopnav

# %% Arguments
ap = argparse.ArgumentParser()
ap.add_argument("body")
ap.add_argument("scenario")
ap.add_argument("--anchors", type=int, default=32)
ap.add_argument("--train", type=int, default=3000, help="training episodes")
ap.add_argument("--eval", type=int, default=200, help="evaluation episodes (each policy)")
ap.add_argument("--seed", type=int, default=1)
args = ap.parse_args()

# %% The environment and a discretization of the surface
env = hopnav.HopEnv(args.body, args.scenario)
V = np.asarray(env.body.vertices)
anchors = [0]
d = np.linalg.norm(V - V[0], axis=1)
for _ in range(args.anchors - 1):  # farthest-point sampling: anchors spread evenly over the surface
    anchors.append(int(np.argmax(d)))
    d = np.minimum(d, np.linalg.norm(V - V[anchors[-1]], axis=1))
A = V[anchors]


def state(obs):
    return int(np.argmin(np.linalg.norm(A - obs["position"], axis=1)))


# %% Q-learning (epsilon-greedy, decaying), gamma from the scenario
n_actions = env.action_space.n
Q = np.zeros((len(A), n_actions))
alpha, gamma = 0.2, env.scenario.gamma
rng = np.random.default_rng(args.seed)
for episode in range(args.train):
    eps = max(0.05, 1.0 - episode / (0.7 * args.train))
    obs, _ = env.reset(seed=args.seed if episode == 0 else None)
    s, done = state(obs), False
    while not done:
        a = int(rng.integers(n_actions)) if rng.random() < eps else int(np.argmax(Q[s]))
        obs, reward, terminated, truncated, info = env.step(a)
        s2 = state(obs)
        target = reward + (0.0 if terminated else gamma * Q[s2].max())
        Q[s, a] += alpha * (target - Q[s, a])
        s, done = s2, terminated or truncated

# %% The greedy table against the heuristic on the same evaluation episodes
eval_seed = args.seed + 1000
events, times = [], []
for r in range(args.eval):
    obs, _ = env.reset(seed=eval_seed if r == 0 else None, options={"episode": r})
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(int(np.argmax(Q[state(obs)])))
        done = terminated or truncated
    events.append(info["event"])
    times.append(info["time_s"])
events, times = np.array(events), np.array(times)
heuristic, sim = hopnav.open_policy(env.body, env.scenario, "heuristic", simulator=env.simulator)
h = hopnav.evaluate(sim, env.scenario, heuristic, runs=args.eval, seed=eval_seed)
h_events = np.array([hopnav.EVENTS[e] for e in h["event"]])


def row(name, ev, t):
    ok = ev == "goal"
    mean = f"{t[ok].mean() / 3600:.2f} h" if ok.any() else "-"
    return f"| {name} | {100 * ok.mean():.1f} % | {mean} | {100 * (ev == 'hazard').mean():.1f} % | {100 * (ev == 'timeout').mean():.1f} % |"


print(f"tabular Q-learning: {len(A)} anchors x {n_actions} actions, {args.train} training episodes; {args.eval} evaluation episodes of seed {eval_seed}")
print("| policy | success | mean time of successes | hazard | timeout |")
print("|---|---|---|---|---|")
print(row("tabular Q (HopEnv)", events, times))
print(row("heuristic", h_events, h["time_s"]))
