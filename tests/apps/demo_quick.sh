#!/usr/bin/env bash
# hopnav demo --quick end to end: every output exists and parses. Usage: demo_quick.sh HOPNAV PYTHON
set -euo pipefail
hopnav=$1 python=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$hopnav" demo --quick --out "$dir/demo" > "$dir/stdout.md" 2> "$dir/stderr.txt" || { cat "$dir/stderr.txt"; exit 1; }
grep -q "^| flat | learned |" "$dir/stdout.md"
grep -q "demo finished" "$dir/stderr.txt"
grep -q "^#   flat: the fastest chain of observed hops" "$dir/demo/scenarios.toml"
# The same command again continues the finished demo: every stage skipped, the same results.
rm "$dir/demo/results.md" "$dir/demo/evaluation_hazard_learned.json"
"$hopnav" demo --quick --out "$dir/demo" > "$dir/again.md" 2> "$dir/again.txt"
cmp "$dir/stdout.md" "$dir/again.md"
grep -q "continuing the demo" "$dir/again.txt"
[[ $(grep -c "done before" "$dir/again.txt") == 32 ]]
"$python" - "$dir/demo" <<'PY'
import json, struct, sys, tomllib, h5py
d = sys.argv[1]
scen = tomllib.load(open(f"{d}/scenarios.toml", "rb"))
assert set(scen["scenarios"]) == {"flat", "hazard", "uphill", "risk"}
assert "hazards" in scen["scenarios"]["hazard"] and "hazards" not in scen["scenarios"]["flat"]
risk = scen["scenarios"]["risk"]
assert len(risk["hazards"]) == 5 and risk["max_hazard"] == 0.01 and risk["goals"] == scen["scenarios"]["flat"]["goals"], risk
r = json.load(open(f"{d}/results.json"))
assert len(r["rows"]) == 8 and set(r["learned_not_worse"]) == {"flat", "hazard", "uphill", "risk"}
for row in r["rows"]:
    # the bounded scenario is evaluated on enough runs to confirm a 1 % bound
    assert row["runs"] == (2000 if row["scenario"] == "risk" else 100) and 0.0 <= row["success"] <= 1.0, row
assert set(r["risk"]) == {"risk"} and r["risk"]["risk"]["max_hazard"] == 0.01, r["risk"]
assert r["risk"]["risk"]["bound_met"] == (r["risk"]["risk"]["hazard_upper_95"] <= 0.01)
with h5py.File(f"{d}/policy_risk.h5", "r") as f:
    assert f.attrs["max_hazard"] == 0.01
# The dataset is focused on the two distinct starts (flat, hazard and risk share one; uphill's
# its own) and the two distinct goals: a ball of 3 goal radii around each, weighted up
# (rl::focus_regions, since 0.12 at the goals too).
with h5py.File(f"{d}/samples.h5", "r") as f:
    balls = list(f.attrs["regions_xyz_radius_weight"])
assert len(balls) == 20 and all(w > 1.0 for w in balls[4::5]), balls
for name in ("flat", "uphill"):
    s = scen["scenarios"][name]
    for site in (s["start_m"], s["goals"][0]["centre_m"]):
        assert any(abs(balls[5 * k + 3] - 3 * s["goals"][0]["radius_m"]) < 1e-9 and
                   sum((balls[5 * k + i] - site[i]) ** 2 for i in range(3)) < 1e-6 for k in range(4)), (name, site)
for name in ("body", "samples", "policy_flat", "policy_hazard", "policy_uphill", "policy_risk"):
    with h5py.File(f"{d}/{name}.h5", "r") as f:
        assert "format" in f.attrs, name
for s in ("flat", "hazard", "uphill", "risk"):
    glb = open(f"{d}/value_{s}.glb", "rb").read()
    assert glb[:4] == b"glTF" and struct.unpack("<I", glb[8:12])[0] == len(glb)
    assert open(f"{d}/fields_{s}.ply", "rb").read().startswith(b"ply\nformat binary_little_endian")
    assert "_lookup(" in open(f"{d}/table_{s}.h").read()
    json.load(open(f"{d}/evaluation_{s}_learned.json"))
for png in ("fig_sites_flat", "fig_sites_hazard", "fig_sites_uphill", "fig_sites_risk", "fig_convergence_uphill", "fig_hops_uphill"):
    assert open(f"{d}/{png}.png", "rb").read(8) == b"\x89PNG\r\n\x1a\n", png
assert "| scenario | policy |" in open(f"{d}/results.md").read()
print("demo outputs: ok")
PY
# No command builds the same BVH twice: with HOPNAV_DEBUG_SCENE_BUILDS=1 hopnav reports, on exit,
# how many scenes (Embree BVHs) it built of each mesh; every count must be 1.
d=$dir/demo
check_builds() {
  HOPNAV_DEBUG_SCENE_BUILDS=1 "$hopnav" "$@" > "$dir/builds.out" 2> "$dir/builds.err" || { cat "$dir/builds.err"; exit 1; }
  grep -q "scene builds" "$dir/builds.err" || { echo "$1: no scene-build report"; exit 1; }
  awk -v c="$1" '/scene builds/ && $NF > 1 { print c ": the scene of mesh " $(NF-1) " was built " $NF " times"; bad = 1 } END { exit bad }' \
    "$dir/builds.err"
}
start=$("$python" -c "import sys, tomllib; s = tomllib.load(open(sys.argv[1], 'rb'))['scenarios']['flat']['start_m']; print(','.join(map(str, s)))" \
  "$d/scenarios.toml")
check_builds preprocess "$d/body.obj" --density 1900 --period-hours 12 --eigenfunctions 16 --out "$dir/b.h5"
check_builds sample "$d/body.h5" --n 64 --chunk 64 --quiet --out "$dir/s.h5"
check_builds train "$d/body.h5" "$d/samples.h5" --scenario "$d/scenarios.toml:flat" --quiet --out "$dir/p.h5"
check_builds evaluate "$d/body.h5" --scenario "$d/scenarios.toml:hazard" --policy "$d/policy_hazard.h5" --runs 4
check_builds evaluate "$d/body.h5" --scenario "$d/scenarios.toml:hazard" --policy heuristic --runs 4
check_builds export "$d/body.h5" --policy "$d/policy_flat.h5" --out "$dir/v.glb" --texture-size 64
check_builds render "$d/body.h5" --policy "$d/policy_uphill.h5" --sites "$d/scenarios.toml:uphill" --figure hops --runs 2 \
  --size 64x48 --out "$dir/h.png"
check_builds render "$d/body.h5" --policy "$d/policy_uphill.h5" --figure convergence --size 64x48 --out "$dir/c.png"
check_builds simulate "$d/body.obj" --density 1900 --period-hours 12 --from "$start" --hop 0,0.05 --runs 2 --field cached \
  --max-hours 1 --summary "$dir/sim.csv"
echo "scene builds: one per mesh in every command"
