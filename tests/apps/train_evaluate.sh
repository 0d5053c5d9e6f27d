#!/usr/bin/env bash
# End to end on the q16 Itokawa model: preprocess, a small dataset, train (with feature
# selection), evaluate learned / heuristic / random, the JSON fields, thread-count identity and
# the errors users meet. Usage: train_evaluate.sh HOPNAV SHAPES_DIR PYTHON
set -euo pipefail
hopnav=$1 shapes=${HOPNAV_SHAPES_DIR:-$2} python=$3
q16=$shapes/itokawa_gaskell_q16_3072f.obj
if [[ ! -f $q16 ]]; then
  echo "shape data not found: $q16 (set HOPNAV_SHAPES_DIR)"
  exit 77
fi
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$hopnav" preprocess "$q16" --density 1900 --period-hours 12.1324 --eigenfunctions 16 --out "$dir/body.h5" 2>/dev/null
"$hopnav" sample "$dir/body.h5" --n 20000 --seed 1 --out "$dir/samples.h5" --quiet 2>/dev/null
cat > "$dir/q16.toml" <<'TOML'
shape = "itokawa_gaskell_q16_3072f.obj"
[defaults]
features = "geodesic-sites"
min_speed_m_s = 0.03
[scenarios.flat]
start_m = [-125.7, 32.5, 94.8]
goals = [{ centre_m = [0.6, 2.9, 123.1], radius_m = 25.0 }]
[scenarios.hazard]
start_m = [-125.7, 32.5, 94.8]
goals = [{ centre_m = [0.6, 2.9, 123.1], radius_m = 25.0 }]
hazards = [{ centre_m = [-48.7, 14.0, 117.0], radius_m = 25.0 }]
TOML
# Selection between two feature sets by held-out Bellman error: both listed, one chosen.
"$hopnav" train "$dir/body.h5" "$dir/samples.h5" --scenario "$dir/q16.toml:flat" --quiet \
  --features "geodesic-sites;geodesic-sites+geodesic-bearing+slope" --out "$dir/selected.h5" > "$dir/train.md" 2>/dev/null
[[ $(grep -c "(chosen)" "$dir/train.md") == 1 ]]
[[ $(grep -c "^| geodesic" "$dir/train.md") == 2 ]]
# The scenario's own features for the evaluation (a dataset this small suits the smallest set).
"$hopnav" train "$dir/body.h5" "$dir/samples.h5" --scenario "$dir/q16.toml:flat" --quiet --out "$dir/flat.h5" > /dev/null 2>&1
for policy in "$dir/flat.h5" heuristic random; do
  name=$(basename "$policy" .h5)
  "$hopnav" evaluate "$dir/body.h5" --scenario "$dir/q16.toml:flat" --policy "$policy" --runs 150 --seed 5 \
    --json "$dir/$name.json" > "$dir/$name.md" 2>/dev/null
  grep -q "^| flat | " "$dir/$name.md"
done
"$hopnav" evaluate "$dir/body.h5" --scenario "$dir/q16.toml:flat" --policy "$dir/flat.h5" --runs 150 --seed 5 --threads 1 \
  --json "$dir/flat1.json" > /dev/null 2>&1
cmp "$dir/flat.json" "$dir/flat1.json"
# Errors: a policy of another scenario, an unknown scenario, a corrupt policy file, a sample file
# of another body; each one line, exit code 1, nothing written.
expect_error() {
  local pattern=$1
  shift
  if "$@" > "$dir/out.txt" 2> "$dir/err.txt"; then
    echo "expected failure: $*"
    exit 1
  fi
  grep -q "$pattern" "$dir/err.txt" || { echo "message lacks '$pattern':"; cat "$dir/err.txt"; exit 1; }
  [[ $(wc -l < "$dir/err.txt") == 1 ]] || { echo "not one line:"; cat "$dir/err.txt"; exit 1; }
}
expect_error "trained for scenario 'flat'" "$hopnav" evaluate "$dir/body.h5" --scenario "$dir/q16.toml:hazard" --policy "$dir/flat.h5" \
  --runs 5 --json "$dir/none.json"
expect_error "no scenario 'steep'" "$hopnav" train "$dir/body.h5" "$dir/samples.h5" --scenario "$dir/q16.toml:steep" --out "$dir/none.h5"
head -c 5000 "$dir/flat.h5" > "$dir/cut.h5"
expect_error "cut.h5" "$hopnav" evaluate "$dir/body.h5" --scenario "$dir/q16.toml:flat" --policy "$dir/cut.h5" --runs 5
"$hopnav" generate --kind ellipsoid --faces 500 --out "$dir/other.obj" 2>/dev/null
"$hopnav" preprocess "$dir/other.obj" --units m --density 2000 --period-hours 5 --eigenfunctions 4 --no-cached-field \
  --out "$dir/other.h5" 2>/dev/null
sed 's/itokawa_gaskell_q16_3072f.obj/other.obj/' "$dir/q16.toml" > "$dir/other.toml"
expect_error "another body" "$hopnav" train "$dir/other.h5" "$dir/samples.h5" --scenario "$dir/other.toml:flat" --out "$dir/none.h5"
# The same mesh preprocessed with another density: samples and policy of the first are refused.
"$hopnav" preprocess "$q16" --density 2500 --period-hours 12.1324 --eigenfunctions 16 --no-cached-field --out "$dir/dense.h5" 2>/dev/null
expect_error "was simulated with density 1900" "$hopnav" train "$dir/dense.h5" "$dir/samples.h5" --scenario "$dir/q16.toml:flat" \
  --out "$dir/none.h5"
expect_error "was trained on a body with density 1900" "$hopnav" evaluate "$dir/dense.h5" --scenario "$dir/q16.toml:flat" \
  --policy "$dir/flat.h5" --runs 5 --json "$dir/none.json"
[[ ! -e $dir/none.h5 && ! -e $dir/none.json ]]
"$python" - "$dir" <<'PY'
import json, sys
d = sys.argv[1]
r = {n: json.load(open(f"{d}/{n}.json")) for n in ("flat", "heuristic", "random")}
for name, x in r.items():
    for k in ("runs", "success", "success_ci", "mean_time_h", "median_time_h", "hazard", "escape", "timeout", "mean_hops"):
        assert k in x, (name, k)
    assert x["runs"] == 150
    for k in ("success", "hazard", "escape", "timeout"):
        assert 0.0 <= x[k] <= 1.0, (name, k, x[k])
    assert abs(x["success"] + x["hazard"] + x["escape"] + x["timeout"] - 1.0) < 1e-9, name
    lo, hi = x["success_ci"]
    assert lo <= x["success"] <= hi, name
import h5py
def text(x):
    return x.decode() if isinstance(x, bytes) else str(x)
with h5py.File(f"{d}/flat.h5", "r") as f:
    # min_speed_m_s = 0.03 drops the two slowest of the ten speeds (0.008, 0.022 m/s).
    assert f.attrs["speeds"] == 8 and f.attrs["headings"] == 8, (f.attrs["speeds"], f.attrs["headings"])
    assert f.attrs["v_min_m_s"] >= 0.03
    assert f["theta"].shape[1] == 64
    best = f["table/best_action"][:]
    assert best.shape[0] == 3072 and best.min() >= 0 and best.max() < 64
    assert len(f["training/holdout_residual"][:]) == len(f["training/start_value"][:]) > 0
    its = list(f["training/snapshot_iterations"][:])
    assert its[0] == 0 and its == sorted(its) and f["training/theta_snapshots"].shape == (len(its),) + f["theta"].shape
with h5py.File(f"{d}/selected.h5", "r") as f:
    assert f["selection/features_iterations_train_holdout"].shape == (2, 4)
    hold = f["selection/features_iterations_train_holdout"][:, 3]
    specs = text(f["selection"].attrs["specs"]).split("\n")
    assert text(f.attrs["features"]) == specs[int(hold.argmin())], "the chosen set has the lowest held-out residual"
learned, random = r["flat"]["success"], r["random"]["success"]
print("success: learned %.3f heuristic %.3f random %.3f" % (learned, r["heuristic"]["success"], random))
assert learned >= 0.8 and learned > random + 0.3, "the learned policy must beat the random floor by far"
PY
echo "train + evaluate end to end: ok"
