"""Shared fixtures: a generated body preprocessed from Python, its placed scenarios, and a scenario
whose episodes reach every outcome. Environment (set by CTest, tests/python/CMakeLists.txt):
PYTHONPATH (the build tree's python/), HOPNAV_BINARY, HOPNAV_SHAPES_DIR, HOPNAV_SOURCE_DIR."""
import os
import pathlib
import subprocess

import numpy as np
import pytest

import hopnav

BINARY = os.environ.get("HOPNAV_BINARY", "hopnav")
SHAPES = pathlib.Path(os.environ.get("HOPNAV_SHAPES_DIR", "../shared/shapes"))
SOURCE = pathlib.Path(os.environ.get("HOPNAV_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))


def run(*args, cwd=None):
    """Runs the hopnav CLI; returns (returncode, stdout, stderr)."""
    p = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True, cwd=cwd)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture(scope="session")
def generated(tmp_path_factory):
    """demo/body.obj (a contact binary, 1280 faces), demo/body.h5 preprocessed from Python
    (1900 kg/m^3, 12 h), demo/scenarios.toml placed by the demo's rule, in a temporary folder."""
    root = tmp_path_factory.mktemp("hopnav")
    demo = root / "demo"
    demo.mkdir()
    rc, _, err = run("generate", "--kind", "contact-binary", "--faces", "1280", "--seed", "7", "--out", demo / "body.obj")
    assert rc == 0, err
    V, F, info = hopnav.load_mesh(str(demo / "body.obj"), units="m")
    hopnav.preprocess(V, F, str(demo / "body.h5"), density=1900.0, period_hours=12.0, eigenfunctions=40, source="body.obj")
    body = hopnav.Body(str(demo / "body.h5"))
    scenarios = hopnav.place_scenarios(body)
    (demo / "scenarios.toml").write_text(hopnav.scenarios_toml(scenarios, "body.obj", "placed by rule (tests/python)"))
    return {"root": root, "demo": demo, "body": body, "scenarios": scenarios}


# GM uncertainty at its largest (a hop may fly in half the body's GM): fast random hops escape.
OUTCOME_PHYSICS = {"gm_sigma_rel": 0.5}


def site(c):
    return "{ centre_m = [%.17g, %.17g, %.17g], radius_m = %.17g }" % (c[0][0], c[0][1], c[0][2], c[1])


@pytest.fixture(scope="session")
def outcomes(generated):
    """A scenario on the generated body in which random hops end in every way (with the physics
    OUTCOME_PHYSICS): the hazard scenario's sites with a goal three times as wide and a horizon of
    8 h. Measured, random policy, 120 episodes of seed 21: 91 timeouts, 16 escapes, 7 hazards, 6 goals."""
    h = [s for s in generated["scenarios"] if s.name == "hazard"][0]
    goal, hazard = h.goals[0], h.hazards[0]
    text = f"""shape = "body.obj"
[scenarios.outcomes]
start_m = [{h.start[0]!r}, {h.start[1]!r}, {h.start[2]!r}]
goals = [{site((goal[0], 3.0 * goal[1]))}]
hazards = [{site(hazard)}]
horizon_hours = 8
features = "geodesic-sites+slope"
"""
    path = generated["demo"] / "outcomes.toml"
    path.write_text(text)
    return hopnav.Scenario(f"{path}:outcomes")


@pytest.fixture(scope="session")
def q16():
    path = SHAPES / "itokawa_gaskell_q16_3072f.obj"
    if not path.exists():
        pytest.skip(f"shape data not found: {path} (set HOPNAV_SHAPES_DIR)")
    return path


@pytest.fixture(scope="session")
def trained(generated):
    """20,000 hops sampled and a flat-scenario policy trained from Python (one candidate)."""
    demo = generated["demo"]
    hopnav.sample(generated["body"], str(demo / "samples.h5"), 20000, seed=3)
    flat = hopnav.Scenario(f"{demo / 'scenarios.toml'}:flat")
    hopnav.train(generated["body"], str(demo / "samples.h5"), flat, str(demo / "policy_flat.h5"), features=["geodesic-sites+geodesic-bearing+slope"],
                 ridges=[0.01], learners=["robust"], validation_runs=40)
    return {"samples": demo / "samples.h5", "policy": demo / "policy_flat.h5", "scenario": flat}
