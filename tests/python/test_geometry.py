"""Meshes, gravity, body files and feature maps from Python against the CLI and the C++ contracts."""
import gc

import numpy as np
import pytest

import hopnav
from conftest import run


def test_load_validate_repair(generated):
    V, F, info = hopnav.load_mesh(str(generated["demo"] / "body.obj"), units="m")
    assert V.dtype == np.float64 and V.shape[1] == 3 and F.dtype == np.int32 and F.shape == (1280, 3)
    assert "m" in info["units"]
    report = hopnav.validate_mesh(V, F)
    assert report["usable"] and report["outward"] and report["problems"] == [] and report["signed_volume_m3"] > 0
    broken = hopnav.validate_mesh(V, F[1:])
    assert not broken["usable"] and broken["boundary_edges"] == 3
    V2, F2, changes = hopnav.repair_mesh(V, F[1:])
    assert hopnav.validate_mesh(V2, F2)["usable"] and any("hole" in c for c in changes)


def test_km_files_are_read_in_metres(q16):
    V, F, info = hopnav.load_mesh(str(q16))
    assert "km" in info["units"] and 200.0 < np.ptp(V[:, 0]) < 1000.0  # Itokawa is ~535 m long


def test_errors_are_python_exceptions_with_the_cli_message(tmp_path):
    missing = tmp_path / "missing.obj"
    with pytest.raises(hopnav.InputError) as e:
        hopnav.load_mesh(str(missing))
    rc, _, err = run("gravity", missing, "--density", "1900")
    assert rc != 0 and err.strip() == "hopnav: error: " + str(e.value)
    assert issubclass(hopnav.InputError, hopnav.Error) and issubclass(hopnav.Error, RuntimeError)
    with pytest.raises(hopnav.InputError, match="faces"):
        hopnav.validate_mesh(np.zeros((3, 3)), np.array([[0, 1, 5]]))
    tetrahedron = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]), np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    hopnav.PolyhedralGravity(*tetrahedron, density=1000.0)
    with pytest.raises(hopnav.InputError):
        hopnav.PolyhedralGravity(*tetrahedron, density=-1.0)


def test_gravity_equals_the_cli_bit_for_bit(generated, tmp_path):
    obj = generated["demo"] / "body.obj"
    rng = np.random.default_rng(3)
    points = rng.normal(size=(200, 3)) * 400.0
    np.savetxt(tmp_path / "p.csv", points, delimiter=",", header="x,y,z", comments="", fmt="%.17g")
    rc, _, err = run("gravity", obj, "--units", "m", "--density", "1900", "--points", tmp_path / "p.csv", "--out", tmp_path / "g.csv")
    assert rc == 0, err
    cli = np.loadtxt(tmp_path / "g.csv", delimiter=",", skiprows=1)
    V, F, _ = hopnav.load_mesh(str(obj), units="m")
    g = hopnav.PolyhedralGravity(V, F, density=1900.0)
    U, acc, lap = g.evaluate(points)
    assert np.array_equal(cli[:, :3], points)
    assert np.array_equal(cli[:, 3], U) and np.array_equal(cli[:, 4:7], acc) and np.array_equal(cli[:, 7], lap)
    assert g.mass == pytest.approx(1900.0 * g.volume)


def test_body_fields_and_cached_gravity(generated):
    body = generated["body"]
    n = len(body.vertices)
    f = body.fields()
    assert f["slope_deg"].shape == (n,) and f["g_eff"].shape == (n, 3) and f["eigenfunctions"].shape == (n, 40)
    assert not f["slope_deg"].flags.writeable and not body.vertices.flags.writeable
    assert np.all(np.diff(f["eigenvalues"]) >= 0) and f["uv"].shape == (n, 2)
    assert body.density == 1900.0 and body.period_s == pytest.approx(12 * 3600.0) and body.has_cached_field
    normals = f["normal"]
    points = body.vertices + 5.0 * normals  # 5 m above the surface, inside the cached field's region
    Uc, g_cached = body.gravity(points)
    Ue, ge = body.gravity(points, cached=False)
    assert np.max(np.linalg.norm(g_cached - ge, axis=1) / np.linalg.norm(ge, axis=1)) < 1e-2
    U2, g2, _ = body.exact_gravity().evaluate(points)
    assert np.array_equal(Ue, U2)  # field_batch over the exact model and its own evaluate_batch: the same bits
    # The views keep their body alive: a body opened here, dropped, its fields still read.
    other = hopnav.Body(str(generated["demo"] / "body.h5"))
    kept = other.fields()["geopotential"]
    del other
    gc.collect()
    assert np.array_equal(kept, f["geopotential"])


def test_feature_map(generated, outcomes):
    body = generated["body"]
    fm = body.feature_map("geodesic-sites+slope", outcomes)
    phi = fm.evaluate(body.vertices[:10])
    assert phi.shape == (10, len(fm)) and len(fm.names) == len(fm) and np.isfinite(phi).all()
    with pytest.raises(hopnav.InputError, match="features"):
        body.feature_map("no-such-family", outcomes)
