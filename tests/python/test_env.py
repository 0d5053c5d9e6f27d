"""HopEnv: the Gymnasium API, and episodes that reproduce `hopnav evaluate` exactly."""
import numpy as np
import pytest

import hopnav
from conftest import OUTCOME_PHYSICS


def test_spaces():
    d = hopnav.Discrete(5, seed=1)
    assert all(d.contains(d.sample()) for _ in range(50)) and not d.contains(5) and not d.contains(-1) and not d.contains(1.0)
    assert not d.contains(True)
    b = hopnav.Box(np.array([0.0, 0.0]), np.array([360.0, 2.0]), seed=2)
    assert all(b.contains(b.sample()) for _ in range(50)) and not b.contains([361.0, 1.0]) and not b.contains([1.0]) and not b.contains([np.nan, 1])
    u = hopnav.Box(-np.inf, np.inf, (3,), seed=3)
    assert u.contains(u.sample()) and u.sample().shape == (3,)
    s = hopnav.Dict({"a": d, "b": b})
    x = s.sample()
    assert s.contains(x) and not s.contains({"a": 0}) and s["a"] is d
    s.seed(4)
    first = s.sample()
    s.seed(4)
    assert np.array_equal(first["b"], s.sample()["b"])


def replay(env, policy, seed, episodes):
    """Runs episodes 0 .. episodes-1 of `seed` through HopEnv, actions from the policy's own stream."""
    events, times, hops = [], [], []
    for r in range(episodes):
        obs, info = env.reset(seed=seed if r == 0 else None, options={"episode": r})
        assert info["episode"] == r and env.observation_space.contains(obs)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(env.policy_action(policy))
            total += reward
            done = terminated or truncated
            assert terminated != truncated or not done
        events.append(info["event"])
        times.append(info["time_s"])
        hops.append(info["hops"])
    return events, np.array(times), np.array(hops)


def test_env_reproduces_evaluate_in_every_outcome(generated, outcomes):
    body = generated["body"]
    env = hopnav.HopEnv(body, outcomes, physics=OUTCOME_PHYSICS)
    policy, sim = hopnav.open_policy(body, outcomes, "random", simulator=env.simulator)
    n = 120
    ref = hopnav.evaluate(sim, outcomes, policy, runs=n, seed=21)
    events, times, hops = replay(env, policy, 21, n)
    assert events == [hopnav.EVENTS[e] for e in ref["event"]]
    assert np.array_equal(times, ref["time_s"]) and np.array_equal(hops, ref["hops"])
    assert set(events) == {"goal", "hazard", "escape", "timeout"}, sorted(set(events))


def test_env_reproduces_a_learned_and_the_heuristic_policy(generated, trained):
    body, flat = generated["body"], trained["scenario"]
    env = hopnav.HopEnv(body, flat, policy=str(trained["policy"]))
    learned, sim = hopnav.open_policy(body, flat, str(trained["policy"]), simulator=env.simulator)
    ref = hopnav.evaluate(sim, flat, learned, runs=25, seed=5)
    events, times, hops = replay(env, learned, 5, 25)
    assert events == [hopnav.EVENTS[e] for e in ref["event"]] and np.array_equal(times, ref["time_s"]) and np.array_equal(hops, ref["hops"])
    assert isinstance(env.action_space, hopnav.Discrete) and env.action_space.n == learned.grid["headings"] * learned.grid["speeds"]

    cont = hopnav.HopEnv(body, flat, continuous=True)
    heuristic, hsim = hopnav.open_policy(body, flat, "heuristic", simulator=cont.simulator)
    ref = hopnav.evaluate(hsim, flat, heuristic, runs=15, seed=6)
    events, times, hops = replay(cont, heuristic, 6, 15)
    assert events == [hopnav.EVENTS[e] for e in ref["event"]] and np.array_equal(times, ref["time_s"]) and np.array_equal(hops, ref["hops"])
    discrete = hopnav.HopEnv(body, flat)
    discrete.reset(seed=1)
    with pytest.raises(hopnav.InputError, match="continuous"):
        discrete.policy_action(heuristic)


def test_env_api(generated):
    scenario = f"{generated['demo'] / 'scenarios.toml'}:hazard"
    env = hopnav.HopEnv(str(generated["demo"] / "body.h5"), scenario)
    with pytest.raises(hopnav.Error, match="reset"):
        env.step(0)
    obs, info = env.reset(seed=3)
    assert set(obs) == {"position", "facet", "features"} and obs["features"].shape == (len(env.feature_map),)
    assert env.observation_space.contains(obs) and info["episode"] == 0
    obs2, _ = env.reset(seed=3)
    assert np.array_equal(obs["position"], obs2["position"])
    _, info = env.reset()
    assert info["episode"] == 1
    with pytest.raises(hopnav.InputError, match="not in"):
        env.step(env.action_space.n)
    with pytest.raises(hopnav.InputError, match="unknown options"):
        env.reset(options={"bogus": 1})
    a = env.action_space.sample()
    obs, reward, terminated, truncated, info = env.step(a)
    assert isinstance(reward, float) and info["event"] in hopnav.EVENTS and info["hops"] == 1
    assert reward <= 1.0 and env.observation_space.contains(obs)
    # The same action from the same episode flies the same hop.
    env.reset(seed=3, options={"episode": 1})
    again = env.step(a)
    assert again[1] == reward and np.array_equal(again[0]["position"], obs["position"])
    # A start radius draws evaluate's random starts near the start.
    o1, _ = env.reset(seed=3, options={"episode": 4, "start_radius_m": 30.0})
    o2, _ = env.reset(seed=3, options={"episode": 5, "start_radius_m": 30.0})
    assert not np.array_equal(o1["position"], o2["position"])
