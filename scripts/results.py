#!/usr/bin/env python3
"""Regenerates docs/results.md by the protocol of issue 19: the shipped configuration, frozen before
the test, trained on several dataset seeds; the reference work's features (xyz) selected by the
same procedure; a test seed no selection ever saw; success within t_max and within the horizon;
P(goal by t) curves; ratios to the in-project heuristic; a regularization sweep around the
selected value; the time maps against rollouts.

  scripts/results.py --hopnav build/bin/hopnav --shape ../shared/shapes/itokawa_gaskell64q_49152f.ply \\
      --units km --density 1900 --period-hours 12.1324 --scenarios scenarios/itokawa.toml \\
      [--dataset-seeds 1,2,3,4,5] [--samples 200000] [--runs 500] [--test-seed 4242] [--work results_work]

Every stage's output is kept in --work (named after the inputs and the hopnav version) and reused,
so an interrupted run continues. Needs h5py (python3-h5py) to read the policy files.
"""
import argparse
import csv
import hashlib
import json
import math
import os
import subprocess
import sys
import time
import tomllib

SCENARIOS = ["flat", "hazard", "uphill"]
# The reference work's features (Hockman & Pavone 2017): Euclidean site distances and xyz
# monomials, selected among the same ridges and learners as the surface set and, like its two
# eigenfunction counts (32, 63), between two basis sizes: degree 5 (56 monomials) and 7 (120).
# Degree 5 alone until 0.14 (xyz uphill 46.8 % against the heuristic's 73.0 %); 3, 5 and 7 were
# then run on dataset seed 1's uphill validation rollouts only (3: at most 3.5 %).
REFERENCE = "euclid-sites+xyz-monomials:5;euclid-sites+xyz-monomials:7"
# The linear learners of the default selection: xyz cannot use the kernel averager, which learns
# on its own (geodesic kernel) features.
LINEAR = "robust,plain"
SWEEP = [10 ** -0.5, 10 ** 0.5]  # a decade around the selected ridge


def run(cmd, quiet=False):
    print("+", " ".join(cmd), file=sys.stderr, flush=True)
    out = subprocess.run(cmd, check=True, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL if quiet else None, text=True)
    return out.stdout


STAGE_SECONDS = {}  # output name -> wall seconds of the stage that made it (kept in --work's timings.json)


def once(path, cmd):
    """Runs cmd unless its output `path` exists (stages write atomically); records its wall time."""
    if not os.path.exists(path):
        t = time.time()
        run(cmd, quiet=True)
        STAGE_SECONDS[os.path.basename(path)] = time.time() - t
        timings = os.path.join(os.path.dirname(path), "timings.json")
        old = json.load(open(timings)) if os.path.exists(timings) else {}
        old.update(STAGE_SECONDS)
        with open(timings + ".tmp", "w") as f:
            json.dump(old, f, indent=1, sort_keys=True)
        os.replace(timings + ".tmp", timings)
    return path


def read_episodes(path):
    with open(path) as f:
        return [(row["event"], float(row["time_s"])) for row in csv.DictReader(f)]


def stats(episodes, t_max_s):
    n = len(episodes)
    goal = [t for e, t in episodes if e == "goal"]
    return {
        "success": len(goal) / n,
        "success_tmax": sum(1 for t in goal if t <= t_max_s) / n,
        "hazard": sum(1 for e, _ in episodes if e == "hazard") / n,
        "mean_time_h": (sum(goal) / len(goal) / 3600.0) if goal else float("nan"),
        # The MDP's own objective, undiscounted: +1 at the goal, -1 in a hazard or off the body,
        # -t/t_max for the time flown (every hop's cost summed), so a safe but slow policy and a
        # fast one that sometimes fails are weighed as the training weighs them.
        "return": sum((1.0 if e == "goal" else -1.0 if e in ("hazard", "escape") else 0.0) - t / t_max_s for e, t in episodes) / n,
    }


def wilson(k, n):
    """Wilson's 95 % score interval of k successes in n runs."""
    z = 1.959963984540054
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def not_worse(a, b, t_max_s):
    """The demo's verdict (issue 19; apps/src/cmd_demo.cpp not_worse) for episodes a against b:
    success at least b's, or the 95 % interval of the difference (Newcombe's hybrid score interval
    from the two Wilson intervals) includes 0 and the mean time of successes is no worse. Episodes
    pooled over dataset seeds count as independent (they share the test seed's streams)."""
    sa, sb = stats(a, t_max_s), stats(b, t_max_s)
    if sa["success"] >= sb["success"]:
        return True
    goals = lambda episodes: sum(1 for e, _ in episodes if e == "goal")
    a_hi, b_lo = wilson(goals(a), len(a))[1], wilson(goals(b), len(b))[0]
    hi = sa["success"] - sb["success"] + math.sqrt((a_hi - sa["success"]) ** 2 + (sb["success"] - b_lo) ** 2)
    if hi < 0 or math.isnan(sa["mean_time_h"]):
        return False
    return math.isnan(sb["mean_time_h"]) or sa["mean_time_h"] <= sb["mean_time_h"]


def mean_sd(values):
    v = [x for x in values if not math.isnan(x)]
    if not v:
        return float("nan"), float("nan")
    m = sum(v) / len(v)
    return m, (math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else 0.0)


def policy_attrs(path):
    import h5py
    with h5py.File(path, "r") as f:
        text = lambda k: f.attrs[k].decode() if isinstance(f.attrs[k], bytes) else str(f.attrs[k])
        listed = lambda k: (lambda v: v.decode() if isinstance(v, bytes) else str(v))(f["/selection"].attrs[k]).split("\n")
        specs, learners = listed("specs"), listed("learners")
        ridges = [float(r) for r in f["/selection/ridge_runs_success_lo_time_h_start_value"][:, 0]]
        # The plateau check's retrains (since 0.13) are counted apart: they test a candidate, they compete with none.
        of = [int(x) for x in f["/selection"].attrs["neighbour_of"]] if "neighbour_of" in f["/selection"].attrs else [-1] * len(specs)
        # A configuration is (features, learner, ridge): a screening round (successive halving on
        # a subsample) tries one again on more rows, it is no other configuration.
        configurations = len(set((s, l, r) for s, l, r, o in zip(specs, learners, ridges, of) if o < 0))
        val = f["/selection/ridge_runs_success_lo_time_h_start_value"][()]
        n, rows = int(f.attrs["transitions"]), [int(x) for x in f["/selection"].attrs["transitions"]]
        # The candidate 0.12's rule (no plateau check) would have kept, replayed: the candidates of the
        # selection trained on all rows, in the order tried, by the Wilson lower bound of validation
        # success, bounds within 0.01 tied and going to the faster.
        hours = lambda i: math.inf if math.isnan(val[i, 4]) else val[i, 4]
        best = None
        # (0.12 fitted no retrain, so a retrain promoted to a candidate by 0.14's walk into a
        # plateau — the same fit as an earlier retrain — is none of its candidates.)
        promoted = lambda i: any(of[j] >= 0 and (specs[j], learners[j], rows[j], val[j, 0]) == (specs[i], learners[i], rows[i], val[i, 0]) for j in range(i))
        for i in range(len(specs)):
            if of[i] >= 0 or rows[i] not in (0, n) or promoted(i):
                continue
            if best is None or (val[i, 3] > val[best, 3] if abs(val[i, 3] - val[best, 3]) > 0.01 else hours(i) < hours(best)):
                best = i
        return {"features": text("features"), "ridge": float(f.attrs["fqi_ridge"]), "learner": text("learner"),
                "candidates": configurations, "retrains": sum(1 for o in of if o >= 0), "promoted": sum(1 for i in range(len(specs)) if of[i] < 0 and promoted(i)),
                "time_model": text("time_model"),
                "unchecked": {"features": specs[best], "learner": learners[best], "ridge": float(val[best, 0])}}


def short(sel):
    """The selected candidate in a few words: learner, ridge, and the features' distinguishing part."""
    parts = sel["features"].split("+")
    return f"{sel['learner']} {sel['ridge']:g} {parts[2] if len(parts) > 2 else parts[-1]}"


def retrain_args(sel, ridge):
    """train's options that fit the selected learner and features alone at `ridge`."""
    features = ["--kernel-features", sel["features"]] if sel["learner"] == "kernel" else ["--features", sel["features"]]
    return features + ["--learners", sel["learner"], "--ridge", f"{ridge:.6g}"]


def goal_by_time_svg(curves, horizon_h, t_max_h, path):
    """P(goal by t) per scenario (one panel each): the empirical cumulative incidence of the goal
    (Kaplan-Meier with only the horizon censoring, so the two coincide), pooled over dataset seeds."""
    w, h, pad = 300, 220, 40
    colours = {"surface": "#1b9e77", "xyz": "#7570b3", "heuristic": "#d95f02"}
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w * len(curves)}" height="{h + 30}" font-family="sans-serif" font-size="11">',
             f'<rect width="100%" height="100%" fill="white"/>']
    for k, (scenario, per_policy) in enumerate(curves.items()):
        x0 = k * w + pad
        sx = lambda t: x0 + (w - pad - 10) * t / horizon_h
        sy = lambda p: 10 + (h - pad) * (1 - p)
        parts.append(f'<rect x="{x0}" y="10" width="{w - pad - 10}" height="{h - pad}" fill="none" stroke="#888"/>')
        parts.append(f'<text x="{x0 + 5}" y="24">{scenario}</text>')
        parts.append(f'<line x1="{sx(t_max_h):.1f}" y1="10" x2="{sx(t_max_h):.1f}" y2="{h - pad + 10}" stroke="#bbb" stroke-dasharray="3,3"/>')
        for tick in range(0, int(horizon_h) + 1, 6):
            parts.append(f'<text x="{sx(tick) - 4:.1f}" y="{h - pad + 24}">{tick}</text>')
        for p in (0.0, 0.5, 1.0):
            parts.append(f'<text x="{x0 - 24}" y="{sy(p) + 4:.1f}">{p:.1f}</text>')
        for name, episodes in per_policy.items():
            times = sorted(t / 3600.0 for e, t in episodes if e == "goal")
            n, steps, k = len(episodes), 500, 0
            pts = []
            for j in range(steps + 1):  # the step function sampled on a grid finer than the plot's pixels
                t = horizon_h * j / steps
                while k < len(times) and times[k] <= t:
                    k += 1
                pts.append((sx(t), sy(k / n)))
            parts.append(f'<polyline fill="none" stroke="{colours[name]}" stroke-width="1.5" points="' +
                         " ".join(f"{x:.1f},{y:.1f}" for x, y in pts) + '"/>')
    legend_x = 10
    for name, c in colours.items():
        parts.append(f'<rect x="{legend_x}" y="{h + 12}" width="12" height="4" fill="{c}"/><text x="{legend_x + 16}" y="{h + 18}">{name}</text>')
        legend_x += 90
    parts.append(f'<text x="{legend_x + 10}" y="{h + 18}">time [h] (dashed: t_max); y: P(goal by t)</text></svg>')
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(parts) + "\n")
    os.replace(tmp, path)


def figures(a, body, work, policies):
    """The reference work's Fig. 4-6 for the surface-native policies, rendered by hopnav render
    into docs/images (deterministic: same inputs, same bytes); returns the results.md section."""
    images = os.path.join(os.path.dirname(a.out), "images")
    os.makedirs(images, exist_ok=True)
    sites = lambda s: f"{a.scenarios}:{s}"
    shown = []
    def render(name, args, caption):
        out = os.path.join(images, name)
        run([a.hopnav, "render", body] + args + ["--out", out], quiet=True)
        shown.append((name, caption, "hopnav render BODY " + " ".join(x.replace(work + "/", "") for x in args) + f" --out {name}"))
    render("itokawa_convergence_uphill.png", ["--policy", policies["uphill"], "--sites", sites("uphill"), "--figure", "convergence",
           "--size", "360x270"], "Value V = max_a Q on Itokawa after the fitted Q-iterations the policy file keeps (0, 1, 5, 15, 50 as far as it ran, and its last; uphill; cf. the reference Fig. 5).")
    render("itokawa_hops_uphill.png", ["--policy", policies["uphill"], "--sites", sites("uphill"), "--figure", "hops", "--size", "640x480"],
           "20 noisy hops from the uphill start with the learned policy's action there, on the geopotential (cf. Fig. 4).")
    for s in policies:
        render(f"itokawa_sites_{s}.png", ["--sites", sites(s), "--figure", "sites", "--size", "480x360"],
               f"Scenario {s}: goal (green), hazard (red) and start (white) on the geopotential (cf. Fig. 6)." if s == "hazard" else
               f"Scenario {s}: goal (green) and start (white) on the geopotential (cf. Fig. 6).")
    render("itokawa_time_hazard.png", ["--policy", policies["hazard"], "--sites", sites("hazard"), "--field", "time", "--view", "+z",
           "--size", "640x480"], "Expected time to the goal (the policy's time model) of the hazard policy, seen from +z.")
    lines = ["## Figures", "", "Rendered by `hopnav render` (Embree, headlight, viridis); the command under each picture "
             "(POLICY files are this script's `--work` outputs).", ""]
    for name, caption, cmd in shown:
        lines += [f"![{caption}](images/{name})", "", caption, "", f"`{cmd}`", ""]
    return lines


def shared_bodies_section(report):
    """The "## Every shared body" section of the existing report (up to the next section), or a pointer."""
    lines = open(report).read().split("\n") if os.path.exists(report) else []
    if "## Every shared body" in lines:
        k = lines.index("## Every shared body")
        end = next((j for j in range(k + 1, len(lines)) if lines[j].startswith("## ")), len(lines))
        return lines[k:end]
    return ["## Every shared body", "", "`hopnav demo --shape` on each shared body: docs/results_bodies.md (scripts/bodies_table.py).", ""]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--hopnav", default="build/bin/hopnav")
    p.add_argument("--shape", required=True)
    p.add_argument("--units", default="km")
    p.add_argument("--density", type=float, required=True)
    p.add_argument("--period-hours", type=float, required=True)
    p.add_argument("--scenarios", default="scenarios/itokawa.toml")
    p.add_argument("--dataset-seeds", default="1,2,3,4,5")
    p.add_argument("--samples", type=int, default=200000)
    p.add_argument("--runs", type=int, default=500)
    p.add_argument("--test-seed", type=int, default=4242)
    p.add_argument("--calibration-facets", type=int, default=40)
    p.add_argument("--focus-share", type=float, default=0.125)
    p.add_argument("--focus-sites", default="starts+goals", choices=["starts", "starts+goals"],
                   help="where the focus balls lie (hopnav sample --focus-sites; 0.11's docs/results.md: starts)")
    p.add_argument("--skip-ablation", action="store_true", help="leave the learner ablation out (12 more trains)")
    p.add_argument("--work", default="results_work")
    p.add_argument("--out", default="docs/results.md")
    a = p.parse_args()
    seeds = [int(s) for s in a.dataset_seeds.split(",")]
    version = run([a.hopnav, "--version"]).strip()
    h = hashlib.sha1()
    h.update(version.encode())
    # The protocol's own scenarios and defaults (its `risk` scenario is not flown here), every
    # scenario's start and goals (the samples' --focus balls come from all of them), and the
    # reference's candidates (a change of those alone redoes every stage: conservative).
    doc = tomllib.load(open(a.scenarios, "rb"))
    focus = {k: [v.get("start_m"), v.get("goals")] for k, v in doc["scenarios"].items()}
    h.update(json.dumps({"defaults": doc["defaults"], "scenarios": {s: doc["scenarios"][s] for s in SCENARIOS}, "focus": focus,
                         "reference": [REFERENCE, LINEAR]}, sort_keys=True).encode())
    st = os.stat(a.shape)
    h.update(f"{os.path.abspath(a.shape)}:{st.st_size}:{a.units}:{a.density}:{a.period_hours}:{a.samples}:{a.runs}:{a.test_seed}:{a.focus_share}:{a.focus_sites}".encode())
    work = os.path.join(a.work, h.hexdigest()[:12])
    os.makedirs(work, exist_ok=True)
    W = lambda name: os.path.join(work, name)
    t0 = time.time()
    body = once(W("body.h5"), [a.hopnav, "preprocess", a.shape, "--units", a.units, "--density", str(a.density), "--period-hours",
                               str(a.period_hours), "--out", W("body.h5")])
    ref = lambda s: f"{a.scenarios}:{s}"
    defaults = doc["defaults"]
    t_max_s, horizon_s = 3600.0 * defaults["t_max_hours"], 3600.0 * defaults["horizon_hours"]

    def evaluate(scenario, policy, name, samples):
        csv_path, json_path = W(f"episodes_{name}.csv"), W(f"evaluation_{name}.json")
        once(csv_path, [a.hopnav, "evaluate", body, "--scenario", ref(scenario), "--policy", policy, "--samples", samples, "--runs",
                        str(a.runs), "--seed", str(a.test_seed), "--json", json_path, "--episodes", csv_path])
        return read_episodes(csv_path)

    results = {s: {"surface": {}, "xyz": {}} for s in SCENARIOS}
    attrs = {s: {"surface": {}, "xyz": {}} for s in SCENARIOS}
    for seed in seeds:
        # Focused as the demo's (docs/learning.md "Focused data"): 1/8 of the hops start near each scenario start and goal.
        samples = once(W(f"samples_{seed}.h5"), [a.hopnav, "sample", body, "--n", str(a.samples), "--seed", str(seed), "--quiet",
                                                 "--focus", a.scenarios, "--focus-share", str(a.focus_share), "--focus-sites", a.focus_sites,
                                                 "--out", W(f"samples_{seed}.h5")])
        for s in SCENARIOS:
            for kind, extra in (("surface", []), ("xyz", ["--features", REFERENCE, "--learners", LINEAR])):
                pol = once(W(f"policy_{kind}_{s}_{seed}.h5"), [a.hopnav, "train", body, samples, "--scenario", ref(s), "--quiet", "--out",
                                                               W(f"policy_{kind}_{s}_{seed}.h5")] + extra)
                attrs[s][kind][seed] = policy_attrs(pol)
                results[s][kind][seed] = evaluate(s, pol, f"{kind}_{s}_{seed}", samples)
    first = W(f"samples_{seeds[0]}.h5")
    heuristic = {s: evaluate(s, "heuristic", f"heuristic_{s}", first) for s in SCENARIOS}

    # The plateau check's ablation: the policy 0.12's rule (no check) would have kept, retrained
    # alone and flown on the same test episodes where it differs from the one kept.
    unchecked = {s: {"surface": {}, "xyz": {}} for s in SCENARIOS}
    for seed in seeds:
        for s in SCENARIOS:
            for kind in ("surface", "xyz"):
                sel = attrs[s][kind][seed]
                w = sel["unchecked"]
                if (w["features"], w["learner"], w["ridge"]) == (sel["features"], sel["learner"], sel["ridge"]):
                    unchecked[s][kind][seed] = (w, results[s][kind][seed], False)
                    continue
                name = f"unchecked_{kind}_{s}_{seed}"
                samples = W(f"samples_{seed}.h5")
                pol = once(W(f"policy_{name}.h5"), [a.hopnav, "train", body, samples, "--scenario", ref(s), "--quiet", "--out",
                                                    W(f"policy_{name}.h5")] + retrain_args(w, w["ridge"]))
                unchecked[s][kind][seed] = (w, evaluate(s, pol, name, samples), True)

    # The regularization sweep: the selected learner and features of the first dataset seed at a
    # decade around its ridge.
    sweep = {}
    for s in SCENARIOS:
        sel = attrs[s]["surface"][seeds[0]]
        rows = [(sel["ridge"], stats(results[s]["surface"][seeds[0]], t_max_s)["success"])]
        for f in SWEEP:
            r = sel["ridge"] * f
            name = f"sweep_{s}_{r:.3g}"
            cmd = [a.hopnav, "train", body, first, "--scenario", ref(s), "--quiet", "--out", W(f"policy_{name}.h5")] + retrain_args(sel, r)
            pol = once(W(f"policy_{name}.h5"), cmd)
            rows.append((r, stats(evaluate(s, pol, name, first), t_max_s)["success"]))
        sweep[s] = sorted(rows)

    # The learner ablation on the first dataset seed: each learner alone, selected by the same
    # validation procedure over the same feature candidates.
    ablation = {}
    for s in SCENARIOS if not a.skip_ablation else []:
        ablation[s] = {}
        for learner in ("robust", "plain", "lspi", "kernel"):
            name = f"learner_{learner}_{s}"
            pol = once(W(f"policy_{name}.h5"), [a.hopnav, "train", body, first, "--scenario", ref(s), "--learners", learner, "--quiet",
                                                "--out", W(f"policy_{name}.h5")])
            ablation[s][learner] = stats(evaluate(s, pol, name, first), t_max_s)

    # The time maps of the first seed's surface policies against rollouts.
    calibration = {}
    for s in SCENARIOS:
        out = W(f"calibration_{s}.json")
        once(out, [a.hopnav, "evaluate", body, "--scenario", ref(s), "--policy", W(f"policy_surface_{s}_{seeds[0]}.h5"), "--runs", "2",
                   "--seed", str(a.test_seed), "--time-calibration", str(a.calibration_facets), "--calibration-runs", "40", "--json", out])
        calibration[s] = json.load(open(out))["time_calibration"]

    images = os.path.join(os.path.dirname(a.out), "images")
    os.makedirs(images, exist_ok=True)
    # Each scenario's episodes pooled over the dataset seeds: the figure's curves and the check's not-worse verdict.
    curves = {s: {"surface": [e for seed in seeds for e in results[s]["surface"][seed]],
                  "xyz": [e for seed in seeds for e in results[s]["xyz"][seed]], "heuristic": heuristic[s]} for s in SCENARIOS}
    goal_by_time_svg(curves, horizon_s / 3600.0, t_max_s / 3600.0, os.path.join(images, "itokawa_goal_by_time.svg"))

    # The report.
    timings = json.load(open(W("timings.json"))) if os.path.exists(W("timings.json")) else {}
    scratch_min = sum(timings.values()) / 60.0
    ablation_min = sum(v for k, v in timings.items() if "learner_" in k) / 60.0
    L = ["# Results: Itokawa under the protocol (hopnav " + version.split()[-1] + ")", "",
         f"Generated by `scripts/results.py` (the command in its docstring). This invocation took {(time.time() - t0) / 60:.0f} min: "
         f"stages already in `--work` were reused, not rerun; the whole protocol from scratch took {scratch_min:.0f} min on {os.cpu_count()} cores "
         f"(the sum of its stages' recorded wall times; the learner ablation {ablation_min:.0f} of them).", "",
         "## Protocol", "",
         f"- Body: `{os.path.basename(a.shape)}` (`--units {a.units}`), {a.density:g} kg/m^3, period {a.period_hours:g} h; scenarios "
         f"`{a.scenarios}` (flat, hazard, uphill; t_max {t_max_s / 3600:g} h, horizon {horizon_s / 3600:g} h).",
         "- Configuration frozen before the test: the shipped scenario file and hopnav's defaults, no option per body, scenario or seed. "
         "`hopnav train` selects learner, ridge and feature set by validation rollouts on streams `evaluate` never uses "
         "(docs/learning.md); the test seed below was never used in any choice.",
         f"- Dataset seeds {', '.join(map(str, seeds))}: {a.samples} hops each (`hopnav sample --seed k`); every policy flown "
         f"{a.runs} episodes on test seed {a.test_seed} (`hopnav evaluate --seed {a.test_seed}`). Mean ± sd over the dataset seeds.",
         f"- surface = the shipped candidates; xyz = the reference work's features, candidates `{REFERENCE}`, selected by the same procedure "
         f"(the same ridges and linear learners, `--learners {LINEAR}`). The heuristic is the in-project \"hop toward the goal\" at its best (escape-speed cap), "
         "flown once per scenario (it needs no data).",
         f"- Datasets focused as the demo's: `hopnav sample --focus {a.scenarios} --focus-share {a.focus_share:g} --focus-sites {a.focus_sites}` "
         f"(that share of the hops starts within 3 goal radii of each distinct scenario {'start and goal' if a.focus_sites == 'starts+goals' else 'start'}, the rest area-uniform).",
         "- Configurations (features × learner × regularization) tried by selection, per train: " +
         ", ".join(f"{s} surface {attrs[s]['surface'][seeds[0]]['candidates']}, xyz {attrs[s]['xyz'][seeds[0]]['candidates']}" for s in SCENARIOS) +
         " on dataset seed " + str(seeds[0]) + "; plateau retrains (two per candidate that came to lead) over all " + str(len(seeds)) +
         " seeds: " + ", ".join(f"{s} surface {sum(attrs[s]['surface'][k]['retrains'] for k in seeds)}, xyz "
                                f"{sum(attrs[s]['xyz'][k]['retrains'] for k in seeds)}" for s in SCENARIOS) +
         "; retrains promoted to candidates by the walk into a plateau (0.14): " +
         ", ".join(f"{s} surface {sum(attrs[s]['surface'][k]['promoted'] for k in seeds)}, xyz "
                   f"{sum(attrs[s]['xyz'][k]['promoted'] for k in seeds)}" for s in SCENARIOS) +
         f" (xyz: the linear learners `--learners {LINEAR}`; the kernel averager learns on its own features). Design choices made "
         "before this run were made on validation figures and, but for three, never on a test seed: 0.4's ridge grid, plain candidate and value floor "
         "on Eros and Castalia; the kernel averager as a candidate (0.7) and both kernels (0.9) on generated bodies and Castalia; the "
         "512:4 kernel (0.8) on validation runs of Itokawa's `risk` scenario (not one of these three); the focus share (0.10) on a "
         "generated body; the goal balls (0.12) on a generated body. The one that followed a test-seed figure of this protocol: the "
         "plateau check (0.13: a leading candidate is retrained at its ridge ÷ and × 10^0.5 and competes with the three fits' "
         "pooled validation bound) was added because 0.11's sweep below found uphill's selected ridge at a cliff's edge; its factor is "
         "the sweep's own, no value was tried, but this sweep is no independent evidence for it. The other followed a test-seed figure of "
         "the demos: the walk into a plateau (0.14: a plateau retrain whose own validation lower bound is above the leader's pooled success "
         "becomes a candidate, checked in turn), added because 0.13's decade sweeps of the demos (their evaluation seed) found two choices "
         "at a cliff whose own retrain had validated better; two forms were run on two demo trains (docs/learning.md), none on this "
         "protocol, which is independent evidence for it. The third concerns the baseline: the reference's second basis size (degree 7 "
         "beside 5, with hopnav 0.14's binary, 2026-12-24) followed this protocol's test-seed figure of xyz on uphill (46.8 ± 20.4 %, "
         "below the heuristic); degrees 3, 5 and 7 were run on dataset seed 1's uphill validation rollouts alone (3: at most 3.5 %), and "
         "7 joined 5 as the surface set has two eigenfunction counts, so the xyz rows are not independent evidence about the reference "
         "features at their best. This script has no setting of its own to tune.",
         "", "## Success and time (mean ± sd over dataset seeds)", "",
         "Mean return: the MDP's objective per episode, undiscounted (+1 at the goal, −1 in a hazard or off the body, −t/t_max "
         "for the time flown, to the horizon for a timeout): what training maximizes (discounted), so a faster policy that "
         "sometimes fails and a slower safe one are weighed as the training weighs them.", "",
         "| scenario | policy | success (horizon) | success within t_max | mean time of successes (h) | hazard | mean return | success / heuristic | time / heuristic |",
         "|---|---|---|---|---|---|---|---|---|"]
    verdict = []
    for s in SCENARIOS:
        hs = stats(heuristic[s], t_max_s)
        per = {}
        for kind in ("surface", "xyz"):
            st = [stats(results[s][kind][seed], t_max_s) for seed in seeds]
            per[kind] = st
            m = {k: mean_sd([x[k] for x in st]) for k in st[0]}
            ratio_s = m["success"][0] / hs["success"] if hs["success"] > 0 else float("inf")
            ratio_t = m["mean_time_h"][0] / hs["mean_time_h"] if hs["mean_time_h"] == hs["mean_time_h"] else float("nan")
            L.append(f"| {s} | {kind} | {100 * m['success'][0]:.1f} ± {100 * m['success'][1]:.1f} % | {100 * m['success_tmax'][0]:.1f} ± "
                     f"{100 * m['success_tmax'][1]:.1f} % | {m['mean_time_h'][0]:.2f} ± {m['mean_time_h'][1]:.2f} | {100 * m['hazard'][0]:.1f} % | "
                     f"{m['return'][0]:.3f} ± {m['return'][1]:.3f} | {ratio_s:.2f} | {ratio_t:.2f} |")
        L.append(f"| {s} | heuristic | {100 * hs['success']:.1f} % | {100 * hs['success_tmax']:.1f} % | {hs['mean_time_h']:.2f} | "
                 f"{100 * hs['hazard']:.1f} % | {hs['return']:.3f} | 1 | 1 |")
        surface_ok = all(x["success"] >= 0.97 for x in per["surface"])
        order_ok = mean_sd([x["success"] for x in per["surface"]])[0] >= mean_sd([x["success"] for x in per["xyz"]])[0] >= hs["success"]
        pooled = curves[s]
        loose = (not_worse(pooled["surface"], pooled["xyz"], t_max_s), not_worse(pooled["xyz"], pooled["heuristic"], t_max_s))
        verdict.append((s, surface_ok, order_ok, min(x["success"] for x in per["surface"]), loose))
    L += ["", "Per dataset seed (success within the horizon, surface / xyz):", "",
          "| scenario | " + " | ".join(f"seed {k}" for k in seeds) + " |", "|---|" + "---|" * len(seeds)]
    for s in SCENARIOS:
        L.append(f"| {s} | " + " | ".join(f"{100 * stats(results[s]['surface'][k], t_max_s)['success']:.1f} / "
                                        f"{100 * stats(results[s]['xyz'][k], t_max_s)['success']:.1f} %" for k in seeds) + " |")
    L += ["", "Selected per seed (surface): " + "; ".join(
        f"{s}: " + ", ".join(short(attrs[s]["surface"][k]) for k in seeds) for s in SCENARIOS) +
          "; xyz: " + "; ".join(f"{s}: " + ", ".join(short(attrs[s]["xyz"][k]) for k in seeds) for s in SCENARIOS), "",
          "**Itokawa check** (surface-native ≥ 97 % in every scenario on every dataset seed, and surface ≥ xyz ≥ heuristic in mean success):", ""]
    for s, ok, order, worst, loose in verdict:
        L.append(f"- {s}: ≥ 97 % on every seed: {'yes' if ok else 'no'} (lowest {100 * worst:.1f} %); surface ≥ xyz ≥ heuristic: {'yes' if order else 'no'}; "
                 f"by the demo's not-worse rule (success at least the other's, or the 95 % interval of the difference — Newcombe's, "
                 f"the episodes pooled over the seeds — includes 0 and the mean time is no worse) surface not worse than xyz: {'yes' if loose[0] else 'no'}, xyz not worse "
                 f"than the heuristic: {'yes' if loose[1] else 'no'}")
    L += ["", "![P(goal by t), pooled over the dataset seeds](images/itokawa_goal_by_time.svg)", "",
          "P(goal by t) per scenario (the Kaplan–Meier estimate; with censoring only at the horizon it is the empirical fraction of "
          "episodes that reached the goal by t), pooled over the dataset seeds; dashed: t_max.", "",
          "## Regularization sweep (no cliffs)", "",
          f"The selected learner and features of dataset seed {seeds[0]}, retrained at a decade around the selected ridge "
          f"(×10^-0.5, ×10^0.5), {a.runs} test episodes each. Requirement: success varies ≤ 10 points.", "",
          "| scenario | learner, features | ridge: success | spread | ≤ 10 points |", "|---|---|---|---|---|"]
    for s in SCENARIOS:
        sel = attrs[s]["surface"][seeds[0]]
        spread = max(x for _, x in sweep[s]) - min(x for _, x in sweep[s])
        L.append(f"| {s} | {sel['learner']}, `{sel['features']}` | " +
                 ", ".join(f"{r:.3g}: {100 * x:.1f} %" for r, x in sweep[s]) + f" | {100 * spread:.1f} | {'yes' if spread <= 0.10 else 'no'} |")
    L += ["", "## The plateau check (since 0.13)", "",
          "What the selection's plateau check (docs/learning.md \"The plateau check\") changed: per train, the candidate 0.12's rule "
          "(the best own validation bound, no check) would have kept, replayed from the policy file's candidates; where it differs from the "
          "one kept it was retrained alone (`--learners L --ridge R`) and flown on the same test episodes. Success within the horizon, "
          "mean ± sd over the dataset seeds; \"changed\": trains whose choice the check changed.", "",
          "| scenario | features | with the check | without (0.12's rule) | changed | per seed, with / without |", "|---|---|---|---|---|---|"]
    for s in SCENARIOS:
        for kind in ("surface", "xyz"):
            w = [stats(results[s][kind][k], t_max_s)["success"] for k in seeds]
            wo = [stats(unchecked[s][kind][k][1], t_max_s)["success"] for k in seeds]
            changed = sum(1 for k in seeds if unchecked[s][kind][k][2])
            mw, mwo = mean_sd(w), mean_sd(wo)
            L.append(f"| {s} | {kind} | {100 * mw[0]:.1f} ± {100 * mw[1]:.1f} % | {100 * mwo[0]:.1f} ± {100 * mwo[1]:.1f} % | {changed} of {len(seeds)} | " +
                     ", ".join(f"{100 * x:.1f} / {100 * y:.1f}" for x, y in zip(w, wo)) + " |")
    L += ["", "## Learner ablation", "",
          f"Dataset seed {seeds[0]}: each learner alone over the same feature candidates, selected by the same validation rollouts "
          "(`hopnav train --learners L`), then the same test episodes. \"selection\" is the shipped default (robust at each ridge, "
          "plain, and the kernel averager on each of `kernel_features`). LSPI and the kernel averager: docs/learning.md." +
          (" **Not run in this invocation (`--skip-ablation`).**" if a.skip_ablation else ""), ""]
    if ablation:
        L += ["| scenario | selection | robust only | plain only | LSPI only | kernel averager only |", "|---|---|---|---|---|---|"]
    for s in ablation:
        sel = stats(results[s]["surface"][seeds[0]], t_max_s)
        cell = lambda x: f"{100 * x['success']:.1f} % ({x['mean_time_h']:.2f} h)"
        L.append(f"| {s} | {cell(sel)} | {cell(ablation[s]['robust'])} | {cell(ablation[s]['plain'])} | {cell(ablation[s]['lspi'])} | {cell(ablation[s]['kernel'])} |")
    L += ["", "## Time maps against rollouts", "",
          f"`hopnav evaluate --time-calibration {a.calibration_facets} --calibration-runs 40` on dataset seed {seeds[0]}'s surface policies: "
          "the map's expected time until the episode ends against the mean of 40 rollouts from each of the facets drawn by area "
          "(docs/learning.md \"Time maps\").", "",
          "| scenario | time model | median relative error | pooled relative error |", "|---|---|---|---|"]
    for s in SCENARIOS:
        c = calibration[s]
        L.append(f"| {s} | {attrs[s]['surface'][seeds[0]]['time_model']} | {100 * c['median_relative_error']:.1f} % | "
                 f"{100 * c['pooled_relative_error']:.1f} % |")
    L += [""] + figures(a, body, work, {s: W(f"policy_surface_{s}_{seeds[0]}.h5") for s in SCENARIOS})
    # The shared bodies' section is docs/results_bodies.md's summary (scripts/bodies_table.py and the
    # demo runs it describes, not this protocol): kept as the existing report has it.
    L += [""] + shared_bodies_section(a.out)
    L += ["## Risk bounds and localization uncertainty", "",
          "The `risk` scenario (P(hazard) against time, `train --max-hazard`) and success against the localization fix's σ "
          "(learned, QMDP on a particle belief, heuristic): docs/results_uncertainty.md, made by scripts/uncertainty.py; "
          "methods in docs/learning.md \"Risk\" and \"Localization\".", ""]
    tmp = a.out + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(L) + "\n")
    os.replace(tmp, a.out)
    print(f"wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
