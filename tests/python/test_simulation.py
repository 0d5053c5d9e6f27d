"""Hops, scenarios, policies and the pipeline stages from Python against the CLI."""
import json

import numpy as np
import pytest

import hopnav
from conftest import run


def test_hops_are_pure_functions_of_seed_and_index(generated):
    body = generated["body"]
    sim = hopnav.Simulator(body)
    start = body.vertices[10]
    a = sim.hop(start, psi_deg=30.0, speed_m_s=0.05, seed=4, index=2)
    b = sim.hop(start, psi_deg=30.0, speed_m_s=0.05, seed=4, index=2)
    c = sim.hop(start, psi_deg=30.0, speed_m_s=0.05, seed=4, index=3)
    assert a["time_s"] == b["time_s"] and np.array_equal(a["rest"]["surface"], b["rest"]["surface"])
    assert a["time_s"] != c["time_s"]
    assert a["outcome"] in ("settled", "escaped", "timeout", "max_bounces")
    n = 16
    starts = np.repeat(start[None, :], n, axis=0)
    batch = sim.hop_batch(starts, np.full(n, 30.0), np.full(n, 0.05), seed=4, first_index=0)
    for i in (2, 3):
        h = sim.hop(start, 30.0, 0.05, seed=4, index=i)
        assert batch["time_s"][i] == h["time_s"] and np.array_equal(batch["rest"][i], h["rest"]["surface"])
    assert batch["rest"].shape == (n, 3) and batch["outcome"].dtype == np.uint8
    with pytest.raises(hopnav.InputError):
        sim.hop_batch(starts, np.zeros(3), np.zeros(n))
    paths = hopnav.Simulator(body, record_paths=True).hop(start, 30.0, 0.05, seed=4, index=2)["path"]
    assert paths.shape[1] == 4 and paths.shape[0] > 2
    stiff = hopnav.Simulator(body, physics={"sigma_psi_deg": 0.0, "sigma_speed_rel": 0.0})
    assert "sigma_psi_deg=0;" in stiff.physics
    with pytest.raises(hopnav.InputError, match="physics"):
        hopnav.Simulator(body, physics="no_such_key=1")


def test_scenarios(generated):
    path = generated["demo"] / "scenarios.toml"
    assert hopnav.Scenario.names(str(path)) == ["flat", "hazard", "risk", "uphill"]
    s = hopnav.Scenario(f"{path}:hazard")
    assert len(s.goals) == 1 and len(s.hazards) == 1 and s.horizon_s == 24 * 3600.0
    assert s.reward("goal", 3600.0) == pytest.approx(1.0 - 3600.0 / s.t_max_s)
    with pytest.raises(hopnav.InputError, match="scenarios.toml"):
        hopnav.Scenario(f"{path}:nope")


def cli_episodes(generated, scenario, policy, runs, seed, tmp_path, *extra):
    rc, _, err = run("evaluate", generated["demo"] / "body.h5", "--scenario", scenario, "--policy", policy, "--runs", runs, "--seed", seed,
                     "--episodes", tmp_path / "e.csv", "--json", tmp_path / "e.json", *extra)
    assert rc == 0, err
    rows = np.genfromtxt(tmp_path / "e.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    return rows, json.loads((tmp_path / "e.json").read_text())


def test_evaluate_equals_the_cli(generated, trained, tmp_path):
    body = generated["body"]
    ref = f"{generated['demo'] / 'scenarios.toml'}:flat"
    scenario = hopnav.Scenario(ref)
    for name in ("heuristic", str(trained["policy"])):
        policy, sim = hopnav.open_policy(body, scenario, name)
        py = hopnav.evaluate(sim, scenario, policy, runs=40, seed=11)
        rows, js = cli_episodes(generated, ref, name, 40, 11, tmp_path)
        assert [hopnav.EVENTS[e] for e in py["event"]] == list(rows["event"])
        assert np.array_equal(py["time_s"], rows["time_s"]) and np.array_equal(py["hops"], rows["hops"])
        assert py["summary"]["success"][0] == js["success"]


def test_trained_policy_file(generated, trained, tmp_path):
    p = hopnav.PolicyFile(str(trained["policy"]))
    assert p.scenario == "flat" and p.theta.shape[1] == p.grid["headings"] * p.grid["speeds"]
    assert len(p.candidates) == 1 and p.candidates[0]["validation_runs"] == 40
    assert len(p.table["best_action"]) == len(generated["body"].faces)
    assert p.max_hazard == 0 and p.risk_candidates == [] and p.hazard_margin == 0 and p.risk_bound_met and p.risk_outcome == "met"
    other = hopnav.Scenario(f"{generated['demo'] / 'scenarios.toml'}:uphill")
    with pytest.raises(hopnav.InputError, match="differ"):
        hopnav.open_policy(generated["body"], other, str(trained["policy"]))
    with pytest.raises(hopnav.InputError):
        hopnav.open_policy(generated["body"], other, "nonsense")


def test_sampling_is_chunking_free(generated, trained, tmp_path):
    # Sample i is a pure function of (seed, i): 300 hops of seed 3 in chunks of 100, resumed once,
    # are the first 300 of the fixture's 20,000 (chunks of 4096).
    h5py = pytest.importorskip("h5py")
    out = tmp_path / "s.h5"
    hopnav.sample(generated["body"], str(out), 300, seed=3, chunk=100)
    hopnav.sample(generated["body"], str(out), 300, seed=3, chunk=100, resume=True)
    with h5py.File(out, "r") as a, h5py.File(trained["samples"], "r") as b:
        for key in ("start", "end", "time_s", "action"):
            assert np.array_equal(a["samples/" + key][:], b["samples/" + key][:300]), key
    with pytest.raises(hopnav.InputError):
        hopnav.sample(generated["body"], str(tmp_path / "x.h5"), 0)


def test_localization_map_and_risk_figures_equal_the_cli(generated, trained, tmp_path):
    body = generated["body"]
    ref = f"{generated['demo'] / 'scenarios.toml'}:flat"
    scenario = hopnav.Scenario(ref)
    rows = "\n".join(f"{f},{2.0 + (f % 7)}" for f in range(0, len(body.faces), 3))
    (tmp_path / "sigma.csv").write_text("facet,sigma_m\n" + rows + "\n")
    sigma = hopnav.read_localization_map(str(tmp_path / "sigma.csv"), body, 15.0)
    assert sigma.shape == (len(body.faces),) and sigma[0] == 2.0 and sigma[1] == 15.0
    policy, sim = hopnav.open_policy(body, scenario, str(trained["policy"]), qmdp=True)
    py = hopnav.evaluate(sim, scenario, policy, runs=12, seed=3, localization_sigma_m=15.0, localization_map=sigma, belief_particles=8,
                         cvar_alpha=0.2)
    rows, js = cli_episodes(generated, ref, trained["policy"], 12, 3, tmp_path, "--localization-sigma-m", "15", "--localization-map",
                            tmp_path / "sigma.csv", "--belief", "qmdp", "--belief-particles", "8", "--cvar-alpha", "0.2")
    assert np.array_equal(py["time_s"], rows["time_s"]) and np.array_equal(py["hops"], rows["hops"])
    assert py["risk"]["hazard_upper_95"] == js["hazard_upper_95"] and py["risk"]["time_to_goal_cvar_h"] == js["time_to_goal_cvar_h"]


def test_train_options_of_the_cli(generated, trained, tmp_path):
    out = tmp_path / "p.h5"
    hopnav.train(generated["body"], str(trained["samples"]), trained["scenario"], str(out), features=["geodesic-sites"], ridges=[0.01],
                 learners=["robust"], validation_runs=0, max_iterations=3, plain_fqi=True)
    c = hopnav.PolicyFile(str(out)).candidates
    assert len(c) == 1 and c[0]["iterations"] <= 3
    # The averager on one kernel spec of the caller's (train --kernel-features)
    hopnav.train(generated["body"], str(trained["samples"]), trained["scenario"], str(out), learners=["kernel"],
                 kernel_features=["geodesic-kernel:32"], ridges=[0.3], validation_runs=0, max_iterations=3)
    p = hopnav.PolicyFile(str(out))
    assert [x["spec"] for x in p.candidates] == ["geodesic-kernel:32"] and p.features == "geodesic-kernel:32"


def test_sample_info_and_time_calibration_equal_the_cli(generated, trained, tmp_path):
    info = hopnav.sample_info(str(trained["samples"]))
    assert info["count"] == 20000 and info["seed"] == 3 and info["grid"]["headings"] == 8
    body = generated["body"]
    assert hopnav.Simulator(body, physics=info["hop_physics"]).physics == hopnav.Simulator(body).physics  # sampled with the defaults
    ref = f"{generated['demo'] / 'scenarios.toml'}:flat"
    scenario = hopnav.Scenario(ref)
    _, sim = hopnav.open_policy(body, scenario, str(trained["policy"]))
    cal = hopnav.calibrate_time_map(body, sim, scenario, str(trained["policy"]), facets=4, runs=5, seed=2)
    rows, js = cli_episodes(generated, ref, trained["policy"], 5, 2, tmp_path, "--time-calibration", "4", "--calibration-runs", "5")
    assert cal["pooled_relative_error"] == js["time_calibration"]["pooled_relative_error"]
    assert list(cal["facet"]) == js["time_calibration"]["facet"]


def test_focused_sampling_equals_the_cli(generated, tmp_path):
    # sample(focus=...) draws its starts as `hopnav sample --focus` does, bit for bit, and about
    # one start in eight lies within 3 goal radii of each distinct scenario start.
    h5py = pytest.importorskip("h5py")
    toml = generated["demo"] / "scenarios.toml"
    scenarios = [hopnav.Scenario(f"{toml}:{s.name}") for s in generated["scenarios"]]
    hopnav.sample(generated["body"], str(tmp_path / "py.h5"), 400, seed=5, focus=scenarios)
    rc, _, err = run("sample", generated["demo"] / "body.h5", "--n", 400, "--seed", 5, "--focus", toml, "--quiet", "--out", tmp_path / "cli.h5")
    assert rc == 0, err
    assert "focus: 12.5 % of the starts within" in err
    with h5py.File(tmp_path / "py.h5", "r") as a, h5py.File(tmp_path / "cli.h5", "r") as b:
        assert np.array_equal(a["samples/start"][:], b["samples/start"][:])
        start = a["samples/start"][:]
    s = scenarios[0]
    near = np.linalg.norm(start - np.asarray(s.start), axis=1) <= 3.0 * s.goals[0][1]
    assert 23 < near.sum() < 77, near.sum()  # Binomial(400, 1/8) within 4 standard deviations
    # focus_sites="starts" (0.11's rule) leaves the goal balls out, as --focus-sites starts does.
    hopnav.sample(generated["body"], str(tmp_path / "py_starts.h5"), 50, seed=5, focus=scenarios, focus_sites="starts")
    rc, _, err = run("sample", generated["demo"] / "body.h5", "--n", 50, "--seed", 5, "--focus", toml, "--focus-sites", "starts", "--quiet",
                     "--out", tmp_path / "cli_starts.h5")
    assert rc == 0, err
    with h5py.File(tmp_path / "py_starts.h5", "r") as a, h5py.File(tmp_path / "cli_starts.h5", "r") as b, h5py.File(tmp_path / "py.h5", "r") as c:
        assert np.array_equal(a["samples/start"][:], b["samples/start"][:])
        starts_only, both = len(a.attrs["regions_xyz_radius_weight"]), len(c.attrs["regions_xyz_radius_weight"])
    assert 0 < starts_only < both, (starts_only, both)
    with pytest.raises(hopnav.InputError, match="starts or starts\\+goals"):
        hopnav.sample(generated["body"], str(tmp_path / "bad.h5"), 10, focus=scenarios, focus_sites="goals")
    rc, _, err = run("sample", generated["demo"] / "body.h5", "--n", 10, "--focus", tmp_path / "none.toml", "--out", tmp_path / "x.h5")
    assert rc != 0 and "none.toml" in err
