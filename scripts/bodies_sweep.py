#!/usr/bin/env python3
"""The regularization sweep of docs/results_bodies.md from finished `hopnav demo --shape` folders.

Usage: scripts/bodies_sweep.py [--hopnav build/bin/hopnav] [--work DIR] [--out FILE] NAME=DEMO_DIR [...]

For each demo folder and each of flat, hazard and uphill: the learner and features the demo's
selection kept (policy_SCENARIO.h5) are trained alone on the demo's own samples at a decade
around the kept ridge (÷ and × 10^0.5, as scripts/results.py sweeps Itokawa) and flown on the
demo's evaluation seed and run count (its evaluation JSON); the kept ridge's success is the
demo's own figure. The spread (highest − lowest success of the three) is issue 19's "no cliffs"
figure: ≤ 10 points. Stages are kept in --work (written atomically by hopnav) and reused.
"""
import argparse
import hashlib
import json
import os
import sys

# The protocol's own pieces, so that this sweep is the one results.py runs on Itokawa: the
# decade, the stage cache, the policy file's selection and the retrain's options.
from results import SCENARIOS, SWEEP, once, policy_attrs, retrain_args, short


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dirs", nargs="+", metavar="NAME=DEMO_DIR")
    ap.add_argument("--hopnav", default="build/bin/hopnav")
    ap.add_argument("--work", default="bodies_sweep_work")
    ap.add_argument("--out", help="write the table here (default: stdout)")
    ap.add_argument("--scenarios", default=",".join(SCENARIOS), help="which of them to sweep (default: all)")
    a = ap.parse_args()
    lines = ["| body | scenario | kept | success at ridge ÷ √10 | at the kept ridge | at ridge × √10 | spread (points) |",
             "|---|---|---|---|---|---|---|"]
    for item in a.dirs:
        name, _, d = item.partition("=")
        if not d:
            sys.exit(f"bodies_sweep: {item}: expected NAME=DEMO_DIR")
        work = os.path.join(a.work, name)
        os.makedirs(work, exist_ok=True)
        body, samples, scenarios = (os.path.join(d, f) for f in ("body.h5", "samples.h5", "scenarios.toml"))
        for s in a.scenarios.split(","):
            if s not in SCENARIOS:
                sys.exit(f"bodies_sweep: --scenarios: {s}: expected some of {','.join(SCENARIOS)}")
            try:
                sel = policy_attrs(os.path.join(d, f"policy_{s}.h5"))
                kept = json.load(open(os.path.join(d, f"evaluation_{s}_learned.json")))
            except OSError as e:
                sys.exit(f"bodies_sweep: {d}: {e.strerror} ({e.filename})")
            success = {}
            # (stages named after the learner and features too: another selection's retrain at the same ridge is another fit)
            fit = hashlib.sha256(f"{sel['learner']}\n{sel['features']}".encode()).hexdigest()[:8]
            for factor in SWEEP:
                r = sel["ridge"] * factor
                pol = os.path.join(work, f"policy_{s}_{fit}_{r:.3g}.h5")
                once(pol, [a.hopnav, "train", body, samples, "--scenario", f"{scenarios}:{s}", "--quiet", "--out", pol] + retrain_args(sel, r))
                out = os.path.join(work, f"evaluation_{s}_{fit}_{r:.3g}.json")
                once(out, [a.hopnav, "evaluate", body, "--scenario", f"{scenarios}:{s}", "--policy", pol, "--samples", samples, "--runs",
                           str(kept["runs"]), "--seed", str(kept["seed"]), "--json", out])
                success[factor] = json.load(open(out))["success"]
            values = [success[SWEEP[0]], kept["success"], success[SWEEP[1]]]
            lines.append(f"| {name} | {s} | {short(sel)} | " +
                         " | ".join(f"{100 * v:.1f} %" for v in values) + f" | {100 * (max(values) - min(values)):.1f} |")
    text = "\n".join(lines) + "\n"
    if a.out:
        tmp = a.out + ".tmp"
        open(tmp, "w").write(text)
        os.replace(tmp, a.out)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
