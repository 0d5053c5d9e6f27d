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
trap '[[ -n ${KEEP:-} ]] || rm -rf "$dir"' EXIT
"$hopnav" preprocess "$q16" --density 1900 --period-hours 12.1324 --eigenfunctions 16 --out "$dir/body.h5" 2>/dev/null
"$hopnav" sample "$dir/body.h5" --n 20000 --seed 1 --out "$dir/samples.h5" --quiet 2>/dev/null
cat > "$dir/q16.toml" <<'TOML'
shape = "itokawa_gaskell_q16_3072f.obj"
[defaults]
features = "geodesic-sites"
min_speed_m_s = 0.03
risk_validation_runs = 200
[scenarios.flat]
start_m = [-125.7, 32.5, 94.8]
goals = [{ centre_m = [0.6, 2.9, 123.1], radius_m = 25.0 }]
[scenarios.hazard]
start_m = [-125.7, 32.5, 94.8]
goals = [{ centre_m = [0.6, 2.9, 123.1], radius_m = 25.0 }]
hazards = [{ centre_m = [-48.7, 14.0, 117.0], radius_m = 25.0 }]
TOML
# Selection among two feature sets × two ridges by validation rollouts: all four listed, one chosen.
"$hopnav" train "$dir/body.h5" "$dir/samples.h5" --scenario "$dir/q16.toml:flat" --quiet --validation-runs 100 \
  --features "geodesic-sites;geodesic-sites+geodesic-bearing+slope" --ridges "0.01;0.1" --out "$dir/selected.h5" > "$dir/train.md" 2> "$dir/train.log"
[[ $(grep -c "(chosen)" "$dir/train.md") == 1 ]]
[[ $(grep "^| geodesic-sites" "$dir/train.md" | grep -vcE "retrain of ridge|promoted retrain") == 4 ]]
# The plateau check (selection_plateau, since 0.13), from what the file records: replaying the
# selection in order, every candidate that came to lead on its own bound was retrained at ridge /
# and x sqrt(10) and then competed with the Wilson bound of the three fits' runs pooled (its own
# where lower); no other was; the replayed winner is the chosen one. The walk into a plateau
# (since 0.14): a retrain fitted anew whose own lower bound is above the leader's pooled success
# comes next as a candidate (the same fit listed again), checked in turn, at most 3 per walk; no
# other candidate repeats a retrain. (Optional arguments: the fewest promotions expected, the plateau factor.)
cat > "$dir/selection_fits.py" <<'PY'
"""A policy file's /selection records as fits (features, learner, rows, ridge). A candidate
(neighbour_of -1) that repeats an earlier plateau retrain's fit exactly is one the walk into a
plateau promoted (since 0.14); listed() leaves those and the retrains out: the candidates the
selection was given."""
def fits(f):
    sel = f["selection"]
    text = lambda x: x.decode() if isinstance(x, bytes) else str(x)
    specs, learners = text(sel.attrs["specs"]).split("\n"), text(sel.attrs["learners"]).split("\n")
    rows = [int(x) for x in sel.attrs["transitions"]]
    ridge = sel["ridge_runs_success_lo_time_h_start_value"][:, 0]
    return [(specs[i], learners[i], rows[i], float(ridge[i])) for i in range(len(specs))]
def promoted(f):
    of, fit = [int(x) for x in f["selection"].attrs["neighbour_of"]], fits(f)
    return {i for i in range(len(of)) if of[i] < 0 and any(of[j] >= 0 and fit[j] == fit[i] for j in range(i))}
def listed(f):
    of, up = [int(x) for x in f["selection"].attrs["neighbour_of"]], promoted(f)
    return [i for i in range(len(of)) if of[i] < 0 and i not in up]
PY
cat > "$dir/replay.py" <<'PY'
import math, os, sys, h5py
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from selection_fits import promoted as promoted_of
with h5py.File(sys.argv[1], "r") as f:
    text = lambda x: x.decode() if isinstance(x, bytes) else str(x)
    sel = f["selection"]
    specs, learners = text(sel.attrs["specs"]).split("\n"), text(sel.attrs["learners"]).split("\n")
    val = sel["ridge_runs_success_lo_time_h_start_value"][()]
    plateau, of = list(sel.attrs["plateau_lo"]), [int(x) for x in sel.attrs["neighbour_of"]]
    rows = [int(x) for x in sel.attrs["transitions"]]
    ridge, lo, hours = val[:, 0], val[:, 3], val[:, 4]
    checked = lambda i: not math.isnan(plateau[i])
    same = lambda a, b: specs[a] == specs[b] and learners[a] == learners[b] and rows[a] == rows[b] and abs(ridge[a] - ridge[b]) <= 1e-9 * ridge[b]
    new_fit = lambda k: not any(same(k, j) for j in range(k))  # (a reused record repeats an earlier fit)
    promoted = promoted_of(f).__contains__
    def better(a_lo, a_h, b_lo, b_h):  # rl::train's rule: bounds within 0.01 tie, the faster wins
        if abs(a_lo - b_lo) > 0.01:
            return a_lo > b_lo
        inf = lambda h: math.inf if math.isnan(h) else h
        return inf(a_h) < inf(b_h)
    best, expect, walk, walks, factor = None, None, 0, 0, None
    for i in (i for i in range(len(specs)) if of[i] < 0):
        if promoted(i):
            assert expect is not None and same(i, expect), (i, expect)
            walk, leads = walk + 1, True
        else:
            assert expect is None, ("a retrain that beat the leader was not promoted", expect)
            walk, leads = 0, best is None or better(lo[i], hours[i], plateau[best], hours[best])
        expect = None
        assert leads == checked(i), (i, leads, plateau[i])
        if not leads:
            continue
        kids = [k for k in range(len(specs)) if of[k] == i]
        assert len(kids) == 2 and all(specs[k] == specs[i] and learners[k] == learners[i] for k in kids), (i, kids)
        # (at ridge ÷ and × the one plateau factor: 10^0.5 by default)
        factor = factor or max(ridge[k] / ridge[i] for k in kids)
        assert factor > 1 and all(abs(a - b) < 1e-9 * b for a, b in zip(sorted(ridge[k] / ridge[i] for k in kids), [1 / factor, factor])), ridge
        k = sum(round(val[j, 2] * val[j, 1]) for j in [i] + kids)
        n = sum(val[j, 1] for j in [i] + kids)
        z, p = 1.959963984540054, k / n
        wilson_lo = max(0.0, ((p + z * z / (2 * n)) - z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))) / (1 + z * z / n))
        assert abs(plateau[i] - min(lo[i], wilson_lo)) < 1e-12, (plateau[i], lo[i], wilson_lo)
        if best is None or better(plateau[i], hours[i], plateau[best], hours[best]):
            best = i
        three = [best] + [j for j in range(len(specs)) if of[j] == best]
        bar = sum(round(val[j, 2] * val[j, 1]) for j in three) / sum(val[j, 1] for j in three)
        up = [c for c in kids if new_fit(c) and lo[c] > bar]
        if up and walk < 3:
            expect = up[0]
            for c in up[1:]:
                if better(lo[c], hours[c], lo[expect], hours[expect]):
                    expect = c
            walks += 1
    assert expect is None, ("a retrain that beat the leader was not promoted", expect)
    assert best is not None and specs[best] == text(f.attrs["features"]) and learners[best] == text(f.attrs["learner"]) and \
        abs(ridge[best] - float(f.attrs["fqi_ridge"])) < 1e-12, (best, specs)
assert len(sys.argv) < 3 or walks >= int(sys.argv[2]), ("promotions", walks)
assert len(sys.argv) < 4 or factor is None or abs(factor - float(sys.argv[3])) < 1e-9 * factor, ("plateau factor", factor)
print("plateau check: ok (%d promotion%s)" % (walks, "" if walks == 1 else "s"))
PY
"$python" "$dir/replay.py" "$dir/selected.h5" 0 3.1622776601683795
# The walk into a plateau, forced: the only two candidates at ridges far too high (100, 300: on
# hazard about every action's Q shrinks toward its intercept, ~45 % success) and a plateau factor
# of 100, so that the first candidate's retrain at ridge 1, and that one's at 0.01, validate above
# the plateau they came from (two promotions on this dataset; the chosen one is promoted).
sed 's/^features = "geodesic-sites"$/features = "geodesic-sites"\nselection_plateau = 100/' "$dir/q16.toml" > "$dir/walk.toml"
"$hopnav" train "$dir/body.h5" "$dir/samples.h5" --scenario "$dir/walk.toml:hazard" --validation-runs 60 --learners robust \
  --ridges "100;300" --out "$dir/walk.h5" > "$dir/walk.md" 2> "$dir/walk.log"
grep -q "is above the leader's success" "$dir/walk.log"
[[ $(grep -c "(chosen)" "$dir/walk.md") == 1 && $(grep "(chosen)" "$dir/walk.md" | grep -c "promoted retrain") == 1 ]]
"$python" "$dir/replay.py" "$dir/walk.h5" 1 100
# The averager at its own ridge on each kernel_features spec (kernel_candidate, since 0.7; two specs since 0.9).
[[ $(grep "^| geodesic-kernel:256 .*| kernel |" "$dir/train.md" | grep -vcE "retrain of|promoted retrain") == 1 && $(grep "^| geodesic-kernel:512:4 .*| kernel |" "$dir/train.md" | grep -vcE "retrain of|promoted retrain") == 1 ]]
grep -q "^feasibility: the fastest chain of observed hops reaches the goal" "$dir/train.log"
# Screening by successive halving (selection_transitions below the dataset's): 4 linear candidates
# on 1/4 of the rows, the better 2 on 1/2, the last on all of them (nested subsamples); the kernel
# candidates on all; the kept policy trained on all rows.
sed 's/^features = "geodesic-sites"$/features = "geodesic-sites"\nselection_transitions = 1000/' "$dir/q16.toml" > "$dir/screen.toml"
"$hopnav" train "$dir/body.h5" "$dir/samples.h5" --scenario "$dir/screen.toml:flat" --quiet --validation-runs 40 \
  --features "geodesic-sites;geodesic-sites+geodesic-bearing+slope" --ridges "0.01;0.1" --out "$dir/screened.h5" > "$dir/screen.md" 2> "$dir/screen.log"
[[ $(grep -c "(chosen)" "$dir/screen.md") == 1 ]]
"$python" - "$dir/screened.h5" "$dir/selected.h5" "$dir" <<'PY'
import sys, h5py
sys.path.insert(0, sys.argv[3])
from selection_fits import listed
with h5py.File(sys.argv[1], "r") as f, h5py.File(sys.argv[2], "r") as g:
    n = int(f.attrs["transitions"])
    # (the plateau check's retrains left out: they are the candidates' own, on the same rows; so
    # are the retrains the walk into a plateau listed again as candidates)
    text = lambda x: x.decode() if isinstance(x, bytes) else str(x)
    keep = listed(f)
    rows = [int(f["selection"].attrs["transitions"][i]) for i in keep]
    learners = [text(f["selection"].attrs["learners"]).split("\n")[i] for i in keep]
    specs = [text(f["selection"].attrs["specs"]).split("\n")[i] for i in keep]
    val = f["selection/ridge_runs_success_lo_time_h_start_value"][()][keep]
    assert rows == [n >> 2] * 4 + [n >> 1] * 2 + [n] * 3, rows
    assert learners[-2:] == ["kernel", "kernel"] and "kernel" not in learners[:-2], learners
    # the round of 2 holds 2 of the 4 first, the last linear one of those 2
    first = list(zip(specs[:4], val[:4, 0]))
    second = list(zip(specs[4:6], val[4:6, 0]))
    assert set(second) <= set(first) and len(set(second)) == 2 and tuple(list(zip(specs[6:7], val[6:7, 0]))[0]) in second
    # without screening every candidate saw all the rows
    assert all(int(x) == int(g.attrs["transitions"]) for x in g["selection"].attrs["transitions"])
print("screening by successive halving: ok")
PY
grep -q " on [0-9]* of [0-9]* transitions" "$dir/screen.log"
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
# The learner ablation: LSPI and the kernel averager (on its own features) are trained, selected
# between, recorded and flown; --episodes writes every episode.
"$hopnav" train "$dir/body.h5" "$dir/samples.h5" --scenario "$dir/q16.toml:flat" --quiet --validation-runs 40 --learners lspi,kernel \
  --out "$dir/lspi.h5" > "$dir/lspi.md" 2>/dev/null
grep -q "(chosen)" "$dir/lspi.md"
[[ $(grep "^| geodesic-kernel:.*| kernel |" "$dir/lspi.md" | grep -vcE "retrain of|promoted retrain") == 2 && $(grep "| lspi |" "$dir/lspi.md" | grep -vcE "retrain of|promoted retrain") == 1 ]]
"$hopnav" evaluate "$dir/body.h5" --scenario "$dir/q16.toml:flat" --policy "$dir/lspi.h5" --runs 20 --seed 5 --episodes "$dir/lspi.csv" \
  --time-calibration 3 --calibration-runs 4 > /dev/null 2> "$dir/lspi.log"
[[ $(wc -l < "$dir/lspi.csv") == 21 ]] && head -1 "$dir/lspi.csv" | grep -q "^run,event,time_s,hops$"
grep -q "time map against rollouts from 3 facets" "$dir/lspi.log"
# One kernel spec at one ridge (--kernel-features, since 0.11: results.py's sweep of a kernel winner);
# a single candidate is not plateau-checked (there is nothing to choose).
"$hopnav" train "$dir/body.h5" "$dir/samples.h5" --scenario "$dir/q16.toml:flat" --quiet --validation-runs 20 --learners kernel \
  --kernel-features "geodesic-kernel:64" --ridge 0.3 --out "$dir/kernel.h5" > "$dir/kernel.md" 2>/dev/null
[[ $(grep -c "^| geodesic-kernel:64 (chosen) | kernel | 0.3 |" "$dir/kernel.md") == 1 && $(grep -c "^| geodesic-kernel" "$dir/kernel.md") == 1 ]]
# Risk and localization (issue 20): a bound on P(hazard) searches the penalties by both methods and
# records them; evaluate reports the hazard bound and CVaR, acts on noisy fixes, and QMDP on a belief.
"$hopnav" train "$dir/body.h5" "$dir/samples.h5" --scenario "$dir/q16.toml:hazard" --quiet --validation-runs 40 --max-hazard 0.02 \
  --out "$dir/risk.h5" > "$dir/risk.md" 2> "$dir/risk.log"
[[ $(grep -c "^| [0-9.]* (chosen)" "$dir/risk.md") == 1 ]]
# The search's rules, from the candidates the file records: the risk-neutral policy (λ = 1, retrain,
# no margin) first, flown in full; then per method and margin the penalties ascend from the grid
# [1 … 32] until one meets the bound while arriving (≥ 0.9 × the neutral success) — nothing after
# it — or one fails to arrive, after which only (at most 2) bisection points between grid values
# follow; a validation stopped early holds a hazard count whose bound at 200 runs exceeds 2 %, or
# (since 0.16) a success count that even with every run left could not arrive; where no arriving
# candidate keeps the bound, such a one that could still meet it is flown in full. (At
# 2 % and 200 runs one hazard is too many: the neutral policy's one makes every sequence run.)
# "Meets" is on both streams: an arriving candidate whose validation bound meets it is flown again
# on the confirmation stream; one that does not arrive only when no arriving one keeps the bound
# (fastest first, until one does); the outcome names what was kept. Since 0.15 a search that ends
# with no arriving candidate within the bound is repeated from the other learner family's best
# candidate (a second base: its own λ = 1 first, the same rules), and only then.
cat > "$dir/risk_rules.py" <<'PY'
import math, sys, h5py
P = float(sys.argv[2])  # the bound trained for
grid = [float(x) for x in sys.argv[3].split(",")]  # the scenario's hazard_penalties
text = lambda x: x.decode() if isinstance(x, bytes) else str(x)
with h5py.File(sys.argv[1], "r") as f:
    r = f["/risk/penalty_runs_hazard_hi_success_time_h"][()]
    methods = text(f["/risk"].attrs["methods"]).split("\n")
    margins = list(f["/risk"].attrs["margins"])
    bases = text(f["/risk"].attrs["bases"]).split("\n")
    method = f.attrs["risk_method"]
    base = f"{text(f.attrs['features'])} {text(f.attrs['learner'])} ridge {float(f.attrs['fqi_ridge']):g}"
    chosen = (float(f.attrs["hazard_penalty"]), text(method), float(f.attrs["hazard_margin"]), base)
    conf = f["/risk/confirmation_runs_hazard_hi_success"][()]
    outcome = text(f.attrs["risk_outcome"])
    test_runs, Q = int(f.attrs["risk_test_runs"]), float(f.attrs["risk_pooled_max"])
assert len(conf) == len(r) == len(bases), (conf, bases)
def wilson_hi(k, n, z=1.959963984540054):
    p = k / n
    return (p + z * z / (2 * n) + z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))) / (1 + z * z / n)
# Room for a test (since 0.16): Q is the rate at which a test of test_runs runs shows the bound in
# half its draws (a binomial median at the most hazards such a test may show); both streams pooled
# must bound the rate by Q.
assert test_runs == 2000, test_runs  # the default
most_of = lambda bound, n: max(k for k in range(-1, n + 1) if k < 0 or wilson_hi(k, n) <= bound)  # −1: not even none
most = most_of(P, test_runs)
cdf = lambda q: sum(math.comb(test_runs, j) * q ** j * (1 - q) ** (test_runs - j) for j in range(most + 1))
assert (most < 0 and Q == 0) or abs(cdf(Q) - 0.5) < 1e-6, (most, Q, cdf(Q) if Q > 0 else None)
count = lambda rate, n: round(rate * n)
pooled_ok = lambda x, c: c[0] > 0 and wilson_hi(count(x[2], x[1]) + count(c[1], c[0]), x[1] + c[0]) <= Q
cap = min(most_of(P, 200), most_of(Q, 400))
meets_both = [x[3] <= P and c[0] > 0 and c[2] <= P and pooled_ok(x, c) for x, c in zip(r, conf)]
arriving = [x[4] >= 0.9 * r[0, 4] and x[4] > 0 for x in r]
feasible_somewhere = any(a and b for a, b in zip(arriving, meets_both))
for x, c, arr in zip(r, conf, arriving):
    passed = x[1] == 200 and count(x[2], x[1]) <= cap  # validation met the bound, with room for the pooled one
    assert c[0] == 0 or passed, ("confirmed only where validation met the bound", x, c)
    assert not (passed and arr) or c[0] > 0, ("an arriving candidate that met it on validation is confirmed", x, c)
    # one that does not arrive only when no arriving one keeps the bound, fastest first until one does
    if passed and not arr and c[0] == 0:
        assert feasible_somewhere or any(b and y[5] <= x[5] for y, b in zip(r, meets_both)), (x, c)
    # a validation stopped because it could not arrive is flown in full where nothing arriving keeps
    # the bound and its hazards so far could still meet it
    if x[1] < 200 and count(x[2], x[1]) <= cap:
        assert feasible_somewhere, ("stopped for arrival, never flown in full", x)
    assert c[0] == 0 or c[0] == 200 or c[2] > P or not pooled_ok(x, c), ("a confirmation stops early only on a broken bound", c)
assert len(methods) == len(r) == len(margins), (methods, margins)
assert (r[0, 0], methods[0], margins[0], r[0, 1]) == (1, "retrain", 0.0, 200), r[0]
neutral = r[0, 4]
assert chosen in [(x[0], m, g, b) for x, m, g, b in zip(r, methods, margins, bases)], (chosen, bases)
order = list(dict.fromkeys(bases))  # the bases in the order searched
assert len(order) <= 2 and bases == sorted(bases, key=order.index), bases
if len(order) == 2:
    first = bases.index(order[1])
    assert not any(a and b for a, b in zip(arriving[:first], meets_both[:first])), "a second base after a feasible first"
    assert (r[first, 0], methods[first], margins[first]) == (1, "retrain", 0.0), r[first]
    # ... and stops at its first candidate that keeps the bound and arrives (no sequence after it)
    second = [i for i, b in enumerate(bases) if b == order[1]]
    feasible = [i for i in second if arriving[i] and meets_both[i]]
    assert not feasible or feasible[0] == second[-1], ("the second base's search went on", second, feasible)
    print("risk: the search went on from a second base:", order[1], file=sys.stderr)
seqs = {}
for i, (row, c, m, g, b) in enumerate(zip(r, conf, methods, margins, bases)):
    if bases.index(b) == i:
        continue  # a base's own λ = 1, flown first
    seqs.setdefault((b, m, g), []).append(list(row) + [c[2] if c[0] > 0 else 1.0])
k = [(x[0], m, g, b) for x, m, g, b in zip(r, methods, margins, bases)].index(chosen)
if any(a and b for a, b in zip(arriving, meets_both)):
    assert outcome == "met" and meets_both[k] and arriving[k], (outcome, k)
    assert r[k, 5] == min(x[5] for x, a, b in zip(r, arriving, meets_both) if a and b), ("not the fastest", k)
elif any(meets_both):
    assert outcome == "met by no arriving candidate" and meets_both[k], (outcome, k)
else:
    assert outcome == "not met", outcome
assert {(m, g) for b, m, g in seqs} <= {("retrain", 0.0), ("critic", 0.0), ("retrain", 0.5)} and (order[0], "retrain", 0.5) in seqs, seqs.keys()
if r[0, 3] > P:  # the neutral policy misses the bound: both methods search
    assert (order[0], "retrain", 0.0) in seqs and (order[0], "critic", 0.0) in seqs, seqs.keys()
for key, rows in seqs.items():
    on_grid = [x for x in rows if x[0] in grid]
    assert [x[0] for x in on_grid] == sorted(x[0] for x in on_grid), (key, rows)
    for i, x in enumerate(rows):
        arrives, meets = x[4] >= 0.9 * neutral and x[4] > 0, x[3] <= P and x[6] <= P
        if arrives and meets:
            assert i == len(rows) - 1, ("rows after a feasible candidate", key, rows)
        if not arrives:
            assert len(rows) - 1 - i <= 2 and all(y[0] not in grid for y in rows[i + 1:]), ("after a collapse", key, rows)
    # A sequence that ends on a candidate that arrives without meeting the bound went to the top.
    last = rows[-1]
    if last[4] >= 0.9 * neutral and last[4] > 0 and not (last[3] <= P and last[6] <= P) and last[0] in grid:
        assert last[0] == grid[-1], ("stopped early", key, rows)
    for x in rows:
        if x[1] < 200:
            left = 200 - x[1]
            assert count(x[2], x[1]) > cap or round(x[4] * x[1]) + left < 0.9 * neutral * 200, ("stopped early without cause", key, x)
            if count(x[2], x[1]) <= cap:  # stopped because it could not arrive
                assert not (x[4] >= 0.9 * neutral and x[4] > 0), ("a stopped validation counted as arriving", key, x)
PY
"$python" "$dir/risk_rules.py" "$dir/risk.h5" 0.02 1,2,4,8,16,32
# A bound no candidate can keep on 200 runs (0 hazards in 200 still bound at 1.9 %): the search from
# the selected candidate keeps none, so it goes on from the other learner family's best (since 0.15),
# by the same rules; the safest is kept, outcome "not met".
# (Two penalties keep it short.)
sed 's/^risk_validation_runs = 200$/&\nhazard_penalties = [1, 4]/' "$dir/q16.toml" > "$dir/q16_two.toml"
"$hopnav" train "$dir/body.h5" "$dir/samples.h5" --scenario "$dir/q16_two.toml:hazard" --quiet --validation-runs 40 --max-hazard 0.0001 \
  --out "$dir/risk_tiny.h5" > "$dir/risk_tiny.md" 2> "$dir/risk_tiny.log"
grep -q "the same search from .* (the best of the other learner family)" "$dir/risk_tiny.log"
"$python" "$dir/risk_rules.py" "$dir/risk_tiny.h5" 0.0001 1,4 2>&1 | grep -q "the search went on from a second base"
"$hopnav" evaluate "$dir/body.h5" --scenario "$dir/q16.toml:hazard" --policy "$dir/risk.h5" --runs 40 --seed 5 --cvar-alpha 0.2 \
  --json "$dir/risk.json" > "$dir/risk_eval.md" 2>/dev/null
grep -q "^hazard .* (upper 95 % bound .*CVaR 0.2" "$dir/risk_eval.md"
for belief in none qmdp; do
  "$hopnav" evaluate "$dir/body.h5" --scenario "$dir/q16.toml:flat" --policy "$dir/flat.h5" --runs 20 --seed 5 --localization-sigma-m 25 \
    --belief $belief --belief-particles 8 --json "$dir/loc_$belief.json" > /dev/null 2> "$dir/loc.log"
  grep -q "^localization: fixes off by sigma = 25 m" "$dir/loc.log"
done
# A per-facet sigma map: facets 0-1535 at 5 m, the rest at the default 40 m.
{ echo "facet,sigma_m"; for f in $(seq 0 1535); do echo "$f,5"; done; } > "$dir/sigma.csv"
"$hopnav" evaluate "$dir/body.h5" --scenario "$dir/q16.toml:flat" --policy "$dir/flat.h5" --runs 20 --seed 5 --localization-sigma-m 40 \
  --localization-map "$dir/sigma.csv" --belief qmdp --belief-particles 8 --json "$dir/loc_map.json" > /dev/null 2> "$dir/loc.log"
grep -q "sigma.csv: localization sigma per facet, 5 to 40 m" "$dir/loc.log"
grep -q "^localization: fixes off by sigma = the map's, per facet" "$dir/loc.log"
"$python" - "$dir/risk.json" "$dir/loc_qmdp.json" "$dir/flat.json" "$dir/loc_map.json" <<'PY'
import json, sys
r, q, flat, m = (json.load(open(p)) for p in sys.argv[1:])
assert m["localization_map"].endswith("sigma.csv") and m["runs"] == 20, m
assert r["cvar_alpha"] == 0.2 and r["hazard_upper_95"] >= r["hazard"], r
assert r["time_to_goal_cvar_h"] >= r["time_to_goal_mean_h"] - 1e-12, r
assert q["belief"] == "qmdp" and q["localization_sigma_m"] == 25 and flat["localization_sigma_m"] == 0, q
PY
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
expect_error "learners: lsq" "$hopnav" train "$dir/body.h5" "$dir/samples.h5" --scenario "$dir/q16.toml:flat" --learners lsq --out "$dir/none.h5"
expect_error "belief: needs a trained policy and --localization-sigma-m" "$hopnav" evaluate "$dir/body.h5" --scenario "$dir/q16.toml:flat" \
  --policy "$dir/flat.h5" --belief qmdp --runs 5
printf 'facet,sigma_m\n3072,1\n' > "$dir/bad_sigma.csv"
expect_error "bad_sigma.csv: line 2: facet 3072 is not one of the body's 3072" "$hopnav" evaluate "$dir/body.h5" --scenario "$dir/q16.toml:flat" \
  --policy "$dir/flat.h5" --localization-sigma-m 10 --localization-map "$dir/bad_sigma.csv" --runs 5
expect_error "localization-sigma-m: must be positive with a localization map" "$hopnav" evaluate "$dir/body.h5" --scenario "$dir/q16.toml:flat" \
  --policy "$dir/flat.h5" --localization-map "$dir/sigma.csv" --runs 5
expect_error "time-calibration: needs a trained policy" "$hopnav" evaluate "$dir/body.h5" --scenario "$dir/q16.toml:flat" --policy heuristic --time-calibration 3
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
import json, math, sys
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
    # Two feature sets x two ridges, and the kernel averager at its ridge on both kernel specs
    # (the plateau check's retrains, recorded after them, left out, and the retrains its walk into
    # a plateau listed again as candidates: the same fit as an earlier retrain).
    sys.path.insert(0, d)
    from selection_fits import listed
    of = [int(x) for x in f["selection"].attrs["neighbour_of"]]
    assert f["selection/features_iterations_train_holdout"].shape[0] == len(of)
    val = f["selection/ridge_runs_success_lo_time_h_start_value"][:]
    all_specs = text(f["selection"].attrs["specs"]).split("\n")
    candidates = [i for i, x in enumerate(of) if x < 0]
    keep = listed(f)
    assert len(keep) == 6 and (val[:, 1] == 100).all(), val
    specs = [all_specs[i] for i in keep]
    assert specs[4:] == ["geodesic-kernel:256", "geodesic-kernel:512:4"], specs
    chosen = [i for i in candidates if all_specs[i] == text(f.attrs["features"]) and val[i, 0] == f.attrs["fqi_ridge"]]
    assert len(chosen) == 1, (specs, val)
    # (the rule itself: the plateau check's replay above)
    assert not math.isnan(f["selection"].attrs["plateau_lo"][chosen[0]]), "the chosen one was not plateau-checked"
learned, random = r["flat"]["success"], r["random"]["success"]
print("success: learned %.3f heuristic %.3f random %.3f" % (learned, r["heuristic"]["success"], random))
assert learned >= 0.8 and learned > random + 0.3, "the learned policy must beat the random floor by far"
PY
# Export: textured glTF and OBJ, PLY with every field, the onboard table as CSV, HDF5 and C header.
b=$dir/body.h5 pol=$dir/flat.h5
"$hopnav" export "$b" --policy "$pol" --out "$dir/map.glb" --texture-size 256 2>/dev/null
"$hopnav" export "$b" --policy "$pol" --out "$dir/map.obj" --field time --texture-size 256 2>/dev/null
[[ -s $dir/map.mtl && -s $dir/map.png ]]
"$hopnav" export "$b" --policy "$pol" --out "$dir/fields.ply" 2>/dev/null
"$hopnav" export "$b" --out "$dir/plain.glb" --field slope --texture-size 64 2>/dev/null
"$hopnav" export "$b" --policy "$pol" --out "$dir/table.csv" 2>/dev/null
"$hopnav" export "$b" --policy "$pol" --out "$dir/table.h5" 2>/dev/null
"$hopnav" export "$b" --policy "$pol" --out "$dir/table.h" --prefix rover 2> "$dir/header.txt"
grep -q "bytes" "$dir/header.txt"
[[ $(wc -l < "$dir/table.csv") == 3073 ]]
if command -v cc > /dev/null; then
  # The header compiles as C99 and its lookup at a facet's centroid returns that facet's action.
  read -r cx cy cz action < <(awk -F, 'NR == 101 { print $2, $3, $4, $5 }' "$dir/table.csv")
  printf '#include <stdio.h>\n#include "table.h"\nint main(void) { printf("%%d\\n", rover_lookup(%s, %s, %s)); return 0; }\n' \
    "$cx" "$cy" "$cz" > "$dir/main.c"
  cc -std=c99 -Wall -Werror -I "$dir" -o "$dir/lookup" "$dir/main.c"
  [[ $("$dir/lookup") == "$action" ]]
fi
# Render: a value map with the sites, the three reference figures, paths from simulate; the same
# bytes with one thread and with all.
"$hopnav" render "$b" --policy "$pol" --sites "$dir/q16.toml:flat" --size 200x150 --out "$dir/value.png" 2>/dev/null
"$hopnav" render "$b" --policy "$pol" --sites "$dir/q16.toml:flat" --size 200x150 --threads 1 --out "$dir/value1.png" 2>/dev/null
cmp "$dir/value.png" "$dir/value1.png"
"$hopnav" render "$b" --policy "$pol" --figure convergence --iterations 0,1,5 --size 160x120 --out "$dir/conv.png" 2>/dev/null
"$hopnav" render "$b" --policy "$pol" --sites "$dir/q16.toml:flat" --figure hops --runs 4 --size 160x120 --out "$dir/hops.png" 2>/dev/null
"$hopnav" render "$b" --sites "$dir/q16.toml:hazard" --figure sites --view iso --light 30,40 --shadows --size 160x120 \
  --out "$dir/sites.png" 2>/dev/null
"$hopnav" simulate "$q16" --density 1900 --period-hours 12.1324 --from=-125.7,32.5,94.8 --hop 0,0.05 --runs 3 --field exact \
  --max-hours 1 --out "$dir/paths.csv" 2>/dev/null
"$hopnav" render "$b" --field slope --paths "$dir/paths.csv" --colormap turbo --size 160x120 --out "$dir/paths.png" 2>/dev/null
expect_error "unknown output type" "$hopnav" export "$b" --policy "$pol" --out "$dir/none.txt"
expect_error "needs a policy file" "$hopnav" export "$b" --out "$dir/none.csv"
expect_error "need --policy" "$hopnav" export "$b" --field value --out "$dir/none.glb"
expect_error "another body" "$hopnav" export "$dir/other.h5" --policy "$pol" --out "$dir/none.ply"
expect_error "needs a policy file" "$hopnav" render "$b" --figure convergence --out "$dir/none.png"
expect_error "holds no value after iteration 7" "$hopnav" render "$b" --policy "$pol" --figure convergence --iterations 0,7 \
  --out "$dir/none.png"
expect_error "WIDTHxHEIGHT" "$hopnav" render "$b" --size 20 --out "$dir/none.png"
expect_error "run,t,x,y,z" "$hopnav" render "$b" --paths "$dir/table.csv" --out "$dir/none.png"
[[ ! -e $dir/none.png && ! -e $dir/none.glb && ! -e $dir/none.ply && ! -e $dir/none.csv ]]
"$python" - "$dir" <<'PY'
import struct, sys, json, h5py
d = sys.argv[1]
# glTF 2.0 binary: magic, version 2, a JSON chunk naming an embedded PNG, the PNG in the BIN chunk.
data = open(f"{d}/map.glb", "rb").read()
magic, version, length = struct.unpack("<4sII", data[:12])
assert magic == b"glTF" and version == 2 and length == len(data)
jlen, jtype = struct.unpack("<I4s", data[12:20])
gltf = json.loads(data[20:20 + jlen])
assert jtype == b"JSON" and gltf["images"][0]["mimeType"] == "image/png"
assert b"\x89PNG" in data[20 + jlen:]
assert "TEXCOORD_0" in gltf["meshes"][0]["primitives"][0]["attributes"]
# PLY: binary, every field a float property on the 3072-face q16 body.
ply = open(f"{d}/fields.ply", "rb").read()
head = ply[:ply.index(b"end_header\n")].decode()
assert "format binary_little_endian 1.0" in head and "element face 3072" in head
for name in ("value", "time_to_goal_s", "best_action", "best_psi_deg", "best_speed_m_s", "slope_deg", "geopotential_m2_s2"):
    assert f"property float {name}\n" in head, name
with h5py.File(f"{d}/table.h5", "r") as f:
    assert f["action"].shape == (3072,) and f["action"].dtype == "uint8" and f["centroid_m"].shape == (3072, 3)
for png in ("value", "conv", "hops", "sites", "paths", "map"):
    b = open(f"{d}/{png}.png", "rb").read()
    assert b[:8] == b"\x89PNG\r\n\x1a\n", png
    w, h = struct.unpack(">II", b[16:24])
    assert w > 0 and h > 0, png
w, h = struct.unpack(">II", open(f"{d}/conv.png", "rb").read()[16:24])
assert w > 3 * 160, "three panels side by side"
PY
echo "train + evaluate + export + render end to end: ok"
