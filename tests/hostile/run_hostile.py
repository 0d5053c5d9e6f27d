#!/usr/bin/env python3
"""Replays hopnav's hostile corpus through the CLI: every case must end with exactly one line
`hopnav: error: <file>: <what>` on stderr (after any progress lines; nothing a library printed), exit code 1, nothing written where the command was
told to write, and — for shape files — within 1 s plus 1 s per 100 MB of file.

Cases: the committed files in tests/hostile/files (the fuzzers' findings and hand-made ones,
listed with the text their error must contain in tests/hostile/files.tsv); shape files cut or
inflated at run time (the shared Itokawa PLY cut at 588,194 bytes, skipped without the shape
data; a 60 MB PLY whose header claims 10^12 vertices); and HDF5 body, sample and policy files
crafted with h5py from ones hopnav writes here (octree cycles, counts beyond the file, ...).

Usage: run_hostile.py HOPNAV SHAPES_DIR"""
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

hopnav, shapes = os.path.abspath(sys.argv[1]), os.path.abspath(os.environ.get("HOPNAV_SHAPES_DIR") or sys.argv[2])
here = os.path.dirname(os.path.abspath(__file__))
work = tempfile.mkdtemp(prefix="hopnav-hostile-")
failures = []
count = 0


def run(args, cwd=work):
    start = time.monotonic()
    p = subprocess.run([hopnav] + args, cwd=cwd, capture_output=True, text=True, errors="replace")
    return p, time.monotonic() - start


def expect_error(args, file, expected, out=None, timed=False):
    """`hopnav ARGS` must fail on FILE with one line containing EXPECTED and write nothing."""
    global count
    count += 1
    before = set(os.listdir(work))
    p, seconds = run(args)
    # Progress lines may come first; the error is the last line, and the only one.
    lines = [l for l in p.stderr.strip().splitlines() if l.startswith("hopnav: error:")]
    if p.stderr.strip() and not p.stderr.strip().splitlines()[-1].startswith("hopnav: error:"):
        lines = lines + ["(the last line is not the error)"]
    label = " ".join(os.path.basename(a) if os.path.isabs(a) else a for a in args)
    problems = []
    if p.returncode != 1:
        problems.append(f"exit {p.returncode}")
    if len(lines) != 1:
        problems.append(f"{len(lines)} error lines on stderr")
    elif not lines[0].startswith(f"hopnav: error: {file}: "):
        problems.append("the line does not start with 'hopnav: error: <file>: '")
    elif expected not in lines[0]:
        problems.append(f"the line lacks '{expected}'")
    noise = [l for l in p.stderr.splitlines() if any(k in l for k in ("ai_assert", "Assertion", "Sanitizer", "terminate called", "Segmentation", "Aborted"))]
    if noise:
        problems.append(f"a library printed: {noise[0][:120]}")
    if out and os.path.exists(out):
        problems.append(f"{out} was written")
    new = set(os.listdir(work)) - before
    if new:
        problems.append(f"left {sorted(new)}")
        for n in new:
            path = os.path.join(work, n)
            shutil.rmtree(path) if os.path.isdir(path) else os.remove(path)
    if timed:
        allowed = 1.0 + os.path.getsize(file) / 1e8
        if seconds > allowed:
            problems.append(f"took {seconds:.2f} s (allowed {allowed:.2f} s)")
    if problems:
        failures.append(f"{label}: {'; '.join(problems)}\n    stderr: {p.stderr.strip()[:600]}")
    else:
        print(f"ok   {label}  ({seconds:.2f} s): {lines[0][len('hopnav: error: ') + len(file) + 2:][:110]}")


def shape_case(path, expected):
    expect_error(["info", path], path, expected, timed=True)


# ---- committed files -------------------------------------------------------------------------
committed = []  # (name, command, expected)
with open(os.path.join(here, "files.tsv")) as f:
    for line in f:
        if line.strip() and not line.startswith("#"):
            committed.append(tuple(line.rstrip("\n").split("\t")))


def committed_cases(command, args_for):
    """Runs the committed files of one command; args_for(path, out) gives the command line."""
    for name, c, expected in committed:
        if c != command:
            continue
        path = os.path.join(work, name)
        shutil.copy(os.path.join(here, "files", name), path)
        out = os.path.join(work, {"convert": "out.obj", "train": "out.h5", "gravity": "out.csv"}.get(command, "out.png"))
        args = args_for(path, out)
        expect_error(args, path, expected, out=out if out in args else None, timed=command == "info")
        os.remove(path)


committed_cases("info", lambda path, out: ["info", path])
committed_cases("convert", lambda path, out: ["convert", path, out])

# ---- shape files made here ---------------------------------------------------------------------
ply = os.path.join(shapes, "itokawa_gaskell64q_49152f.ply")
if os.path.exists(ply):
    cut = os.path.join(work, "itokawa_gaskell64q_49152f_cut.ply")
    with open(ply, "rb") as src, open(cut, "wb") as dst:
        dst.write(src.read(588194))
    shape_case(cut, "truncated")
    os.remove(cut)
    # Binary: the same shape converted by hopnav, then cut in the middle of its faces.
    binary = os.path.join(work, "itokawa_binary.ply")
    p, _ = run(["convert", ply, binary])
    assert p.returncode == 0, p.stderr
    with open(binary, "rb") as f:
        data = f.read()
    os.remove(binary)
    cut = os.path.join(work, "itokawa_binary_cut.ply")
    with open(cut, "wb") as f:
        f.write(data[: len(data) * 3 // 4])
    shape_case(cut, "truncated")
    os.remove(cut)
else:
    print(f"skipped: the cut shared PLY ({ply} not found; set HOPNAV_SHAPES_DIR)")

# A header that claims 10^12 vertices over 60 MB of genuine rows.
big = os.path.join(work, "claims_1e12_vertices.ply")
with open(big, "wb") as f:
    f.write(b"ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\nproperty float y\nproperty float z\n"
            b"element face 1\nproperty list uchar int vertex_indices\nend_header\n")
    row = b"0.125 -1.5 2.75\n"
    f.write(row * (60_000_000 // len(row)))
shape_case(big, "truncated")
os.remove(big)
# The same claim in a binary PLY, an STL, an OFF and a .glb header over a few bytes.
claims = {
    "claims.ply": b"ply\nformat binary_little_endian 1.0\nelement vertex 4294967295\nproperty double x\nproperty double y\n"
                  b"property double z\nelement face 4294967295\nproperty list uint int vertex_indices\nend_header\n" + b"\0" * 64,
    "claims.stl": b"x" * 80 + struct.pack("<I", 0xFFFFFFFF) + b"\0" * 100,
    "claims.off": b"OFF\n1000000000000 1000000000000 0\n0 0 0\n",
    "claims.glb": b"glTF" + struct.pack("<II", 2, 0xFFFFFFF0) + b"\0" * 32,
}
for name, data in claims.items():
    path = os.path.join(work, name)
    with open(path, "wb") as f:
        f.write(data)
    shape_case(path, {"ply": "truncated", "stl": "truncated", "off": "truncated", "glb": "truncated"}[name[-3:]])
    os.remove(path)

# ---- HDF5 files crafted from ones hopnav writes -------------------------------------------------
shape = os.path.join(work, "tiny.obj")
body = os.path.join(work, "tiny.h5")
samples = os.path.join(work, "tiny_samples.h5")
policy = os.path.join(work, "tiny_policy.h5")
scenario = os.path.join(work, "tiny.toml")
shutil.copy(os.path.join(here, "..", "fuzz", "template_scenario.toml"), scenario)
# The body of the fuzz templates (scripts/fuzz.sh): small, so that every case takes a fraction of a second.
for args in (["generate", "--kind", "ellipsoid", "--faces", "80", "--axes", "60,40,30", "--out", shape],
             ["preprocess", shape, "--units", "m", "--density", "1900", "--period-hours", "12", "--eigenfunctions", "4",
              "--field-cell-m", "100", "--gravity-faces", "60", "--out", body],
             ["sample", body, "--n", "300", "--chunk", "300", "--headings", "4", "--speeds", "3", "--out", samples, "--quiet"],
             ["train", body, samples, "--scenario", scenario, "--out", policy, "--quiet"]):
    p, _ = run(args)
    assert p.returncode == 0, f"{args}: {p.stderr}"


def crafted(source, name, edit):
    path = os.path.join(work, name)
    shutil.copy(source, path)
    with h5py.File(path, "r+") as f:
        edit(f)
    return path


def replace(f, name, values, **kw):
    attrs = dict(f[name].attrs)
    del f[name]
    f.create_dataset(name, data=values, **kw)
    for k, v in attrs.items():
        f[name].attrs[k] = v


def set_flat(f, name, index, value):
    """Element `index` (in row-major order) of dataset `name` set to `value`."""
    a = f[name][()]
    a.flat[index] = value
    replace(f, name, a)


cf = "/gravity/cached_field"


def tree_edit(kind):
    def edit(f):
        tree = f[cf + "/tree"][()]
        roots = f[cf + "/roots"][()]
        internal = np.flatnonzero(tree >= 0)
        if kind == "cycle":  # a child link back to its own block
            i = internal[-1]
            tree[i] = (i // 8) * 8
        elif kind == "backward":  # a child link to an earlier block
            i = internal[-1]
            tree[i] = 0
        elif kind == "shared":  # two roots sharing one block
            r = np.flatnonzero(roots >= 0)
            roots[r[1]] = roots[r[0]]
            replace(f, cf + "/roots", roots)
        elif kind == "depth":
            f[cf].attrs["depth"] = np.int64(1)
        replace(f, cf + "/tree", tree)
    return edit


sample_cmd = lambda b, out: ["sample", b, "--n", "10", "--out", out, "--quiet"]
body_cases = [
    ("octree_cycle.h5", tree_edit("cycle"), "links back"),
    ("octree_backward.h5", tree_edit("backward"), "links back"),
    ("octree_shared.h5", tree_edit("shared"), "child of two roots"),
    ("octree_too_deep.h5", tree_edit("depth"), "deeper than its stored depth"),
    ("root_dims_huge.h5", lambda f: f[cf].attrs.__setitem__("root_dims", np.array([1e300, 1.0, 1.0])), "root_dims"),
    ("nodes_nan.h5", lambda f: set_flat(f, cf + "/nodes", 5, np.nan), "non-finite"),
    ("fits_beyond_file.h5", lambda f: (f.__delitem__(cf + "/fits"), f.create_dataset(cf + "/fits", shape=(10**9, 56), dtype="f8", chunks=(4096, 56))),
     "the file holds"),
    ("faces_out_of_range.h5", lambda f: replace(f, "/body/faces", np.where(f["/body/faces"][()] == 3, 10**6, f["/body/faces"][()]).astype(np.int32)),
     "indexes outside"),
]
for name, edit, expected in body_cases:
    path = crafted(body, name, edit)
    out = os.path.join(work, "out.h5")
    expect_error(sample_cmd(path, out), path, expected, out=out)
    os.remove(path)

sample_cases = [
    ("samples_short_end.h5", lambda f: replace(f, "/samples/end", f["/samples/end"][()][:-1]), "wrong size"),
    ("samples_action_range.h5", lambda f: replace(f, "/samples/action", np.full(f["/samples/action"].shape, 10**6, np.int32)), "action grid"),
    ("samples_offsets.h5", lambda f: replace(f, "/samples/contact_offsets", f["/samples/contact_offsets"][()] * 1000), "contact"),
    ("samples_beyond_file.h5", lambda f: (f.__delitem__("/samples/start"), f.create_dataset("/samples/start", shape=(10**10, 3), dtype="f8", chunks=(4096, 3))),
     "the file holds"),
]
sample_cases += [
    # Fuzzer findings: an action grid whose size overflowed int (UBSan in ActionGrid::size).
    ("samples_headings_2e31.h5", lambda f: f.attrs.__setitem__("headings", np.int64(2**31 - 7)), "bad action grid"),
    ("samples_v_max_nan.h5", lambda f: f.attrs.__setitem__("v_max_m_s", np.float64("nan")), "bad action grid"),
]
for name, edit, expected in sample_cases:
    path = crafted(samples, name, edit)
    out = os.path.join(work, "out.h5")
    expect_error(["train", body, path, "--scenario", scenario, "--out", out, "--quiet"], path, expected, out=out)
    os.remove(path)

policy_cases = [
    ("policy_theta_shape.h5", lambda f: replace(f, "/theta", f["/theta"][()][:, :-1]), "theta"),
    ("policy_best_action.h5", lambda f: replace(f, "/table/best_action", np.full(f["/table/best_action"].shape, -5, np.int32)), "action grid"),
]
policy_cases += [
    # Fuzzer finding: a candidate's iteration count of 1e300 was cast to int (UBSan).
    ("policy_selection_1e300.h5", lambda f: set_flat(f, "/selection/features_iterations_train_holdout", 1, 1e300), "/selection holds a bad"),
]
for name, edit, expected in policy_cases:
    path = crafted(policy, name, edit)
    expect_error(["evaluate", body, "--scenario", scenario, "--policy", path, "--runs", "2"], path, expected)
    os.remove(path)

# ---- the committed scenario, points and paths cases, now that a body exists ----------------------
committed_cases("train", lambda path, out: ["train", body, samples, "--scenario", path, "--out", out, "--quiet"])
# Fuzzer finding: a scenario name too long for a file name made std::filesystem::exists throw.
long = scenario + ":" + "s" * 5000
expect_error(["train", body, samples, "--scenario", long, "--out", os.path.join(work, "out.h5"), "--quiet"], scenario, "no scenario")
committed_cases("gravity", lambda path, out: ["gravity", shape, "--units", "m", "--density", "1900", "--points", path, "--out", out])
committed_cases("render", lambda path, out: ["render", body, "--paths", path, "--out", out])

shutil.rmtree(work)
if failures:
    print(f"{len(failures)} of {count} hostile inputs were not refused cleanly:")
    for f in failures:
        print("FAIL " + f)
    sys.exit(1)
print(f"all {count} hostile inputs refused with one line, exit 1, nothing written")
