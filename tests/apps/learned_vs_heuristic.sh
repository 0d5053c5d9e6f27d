#!/usr/bin/env bash
# Learned policies are at least as good as the heuristic (hopnav demo's verdict: success no lower,
# or, where the 95 % interval of the difference includes 0, mean time no worse) in all three
# scenarios, on a generated body whose seed is derived from the commit, so that every commit
# meets a body nobody tuned for. Usage: learned_vs_heuristic.sh HOPNAV SOURCE_DIR PYTHON
# (HOPNAV_BODY_SEED overrides the seed; without git the seed is 1).
set -euo pipefail
hopnav=$1 source=$2 python=$3
seed=${HOPNAV_BODY_SEED:-}
if [[ -z $seed ]]; then
  commit=$(git -C "$source" rev-parse HEAD 2>/dev/null || echo 1)
  seed=$((16#${commit:0:7}))
fi
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
echo "generated body seed $seed"
"$hopnav" generate --kind contact-binary --faces 1280 --seed "$seed" --out "$dir/body.obj" 2>/dev/null
"$hopnav" demo --quick --shape "$dir/body.obj" --units m --samples 100000 --runs 200 --seed "$seed" --out "$dir/demo" > "$dir/results.md" 2> "$dir/stderr.txt" ||
  { cat "$dir/stderr.txt"; exit 1; }
cat "$dir/results.md"
"$python" - "$dir/demo/results.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
# Asserted on issue 19's three scenarios; the risk scenario (issue 20: a policy under a 1 % hazard
# bound, which may pay for it in success) is placed, trained and reported, not asserted here.
three = {"flat", "hazard", "uphill"}
assert set(r["learned_not_worse"]) == three | {"risk"}, r["learned_not_worse"]
worse = [s for s, ok in r["learned_not_worse"].items() if not ok and s in three]
assert not worse, f"the learned policy is worse than the heuristic in: {', '.join(worse)}"
print("learned at least as good as the heuristic in flat, hazard and uphill: ok")
k = r["risk"]["risk"]
print(f"risk (reported): learned not worse {r['learned_not_worse']['risk']}; P(hazard) {100 * k['hazard']:.2f} % "
      f"(upper 95 % bound {100 * k['hazard_upper_95']:.2f} %, {k['runs']} runs) against {100 * k['max_hazard']:.0f} %: "
      f"{'met' if k['bound_met'] else 'not met'}")
# The time maps agree with rollouts from sampled facets (pooled relative error), as issue 19 asks:
# within 20 %. Measured on generated bodies with 0.6's corrected maps 5-15 % (docs/learning.md
# "Time maps"); a map that reads time from the value (t_max (1 - V)) or a broken model fails.
cal = r["time_calibration"]
assert set(cal) == three | {"risk"}, cal
bad = {s: c["pooled_relative_error"] for s, c in cal.items() if s in three and not c["pooled_relative_error"] <= 0.20}
assert not bad, f"time maps off by more than 20 % against rollouts: {bad}"
print("time maps within 20 % of rollouts in flat, hazard and uphill: ok; risk "
      f"{100 * cal['risk']['pooled_relative_error']:.1f} %")
PY
