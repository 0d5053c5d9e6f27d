#!/usr/bin/env python3
"""Regenerates docs/results.md: the three Itokawa scenarios x {heuristic, learned with the
reference work's features, learned with the best surface-native set}, an ablation over feature
families, and the value-function convergence data (docs/results_convergence.csv).

  scripts/results.py --hopnav build/bin/hopnav --body itokawa49k.h5 --samples samples500k.h5 \
      [--scenarios scenarios/itokawa.toml] [--runs 1000] [--seed 20261213] [--work results_work]

The body file comes from `hopnav preprocess itokawa_gaskell64q_49152f.ply --density 1900
--period-hours 12.1324`, the samples from `hopnav sample BODY --n 500000 --seed 1`.
Needs h5py (python3-h5py) for the convergence data.
"""
import argparse
import json
import os
import subprocess
import sys
import time

REFERENCE = "euclid-sites+xyz-monomials:5"
ABLATION = [
    ("geodesic distance only", "geodesic-sites"),
    ("+ geodesic bearing", "geodesic-sites+geodesic-bearing"),
    ("+ Laplace-Beltrami 32 (slope-blind)", "geodesic-sites+geodesic-bearing+laplacian:32"),
    ("+ slope, geopotential (slope-aware)", "geodesic-sites+geodesic-bearing+laplacian:32+slope+geopotential"),
    ("+ multi-scale slope, roughness", "geodesic-sites+geodesic-bearing+laplacian:32+slope+geopotential+slope-multiscale+roughness"),
    ("Laplace-Beltrami 63 instead of 32 (slope-aware)", "geodesic-sites+geodesic-bearing+laplacian:63+slope+geopotential"),
    ("xyz monomials 5, no sites", "xyz-monomials:5"),
]
# The reference work's learned row (Hockman & Pavone 2017), per scenario: success, mean time [h].
REFERENCE_LEARNED = {"flat": (0.99, 2.9), "hazard": (0.98, 3.6), "uphill": (0.96, 5.7)}


def run(cmd):
    print("+", " ".join(cmd), file=sys.stderr, flush=True)
    out = subprocess.run(cmd, check=True, stdout=subprocess.PIPE, text=True)
    return out.stdout


RIDGES = ["1e-6", "1e-4", "1e-3", "3e-3", "1e-2"]
RIDGE_SET = "geodesic-sites+geodesic-bearing+laplacian:32+slope+geopotential"


def train(a, scenario, features, out, ridge=None):
    cmd = [a.hopnav, "train", a.body, a.samples, "--scenario", f"{a.scenarios}:{scenario}", "--out", out, "--quiet"]
    if features:
        cmd += ["--features", features]
    if ridge:
        cmd += ["--ridge", ridge]
    if not os.path.exists(out):
        run(cmd)
    return out


def evaluate(a, scenario, policy, out):
    if not os.path.exists(out):
        # --samples: every policy flies the hop physics the samples were flown with (the heuristic too).
        run([a.hopnav, "evaluate", a.body, "--scenario", f"{a.scenarios}:{scenario}", "--policy", policy, "--samples", a.samples, "--runs", str(a.runs),
             "--seed", str(a.seed), "--json", out])
    with open(out) as f:
        return json.load(f)


def pct(r, key):
    lo, hi = r[key + "_ci"]
    return f"{100 * r[key]:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def hours(r, key):
    if r[key] is None:
        return "–"
    lo, hi = r[key.replace("_h", "_ci")]
    return f"{r[key]:.2f} [{lo:.2f}, {hi:.2f}]"


def policy_info(path):
    import h5py
    with h5py.File(path, "r") as f:
        hist = {k: f["/training/" + k][:] for k in ("max_delta", "train_residual", "holdout_residual", "start_value", "seconds")}
        features = f.attrs["features"]
        return (features.decode() if isinstance(features, bytes) else str(features)), hist


def figures(a, policies):
    """The reference work's Fig. 4-6 for the surface-native policies, rendered by hopnav render
    into docs/images (deterministic: same inputs, same bytes); returns the results.md section."""
    images = os.path.join(os.path.dirname(a.out), "images")
    os.makedirs(images, exist_ok=True)
    sites = lambda s: f"{a.scenarios}:{s}"
    shown = []
    def render(name, args, caption):
        out = os.path.join(images, name)
        run([a.hopnav, "render", a.body] + args + ["--out", out])
        shown.append((name, caption, "hopnav render BODY " + " ".join(x.replace(a.work + "/", "") for x in args) + f" --out {name}"))
    render("itokawa_convergence_uphill.png", ["--policy", policies["uphill"], "--sites", sites("uphill"), "--figure", "convergence",
           "--size", "360x270"], "Value V = max_a Q on Itokawa after the fitted Q-iterations the policy file keeps (0, 1, 5, 15, 50 as far as it ran, and its last; uphill; cf. the reference Fig. 5).")
    render("itokawa_hops_uphill.png", ["--policy", policies["uphill"], "--sites", sites("uphill"), "--figure", "hops", "--size", "640x480"],
           "20 noisy hops from the uphill start with the learned policy's action there, on the geopotential (cf. Fig. 4).")
    for s in policies:
        render(f"itokawa_sites_{s}.png", ["--sites", sites(s), "--figure", "sites", "--size", "480x360"],
               f"Scenario {s}: goal (green), hazard (red) and start (white) on the geopotential (cf. Fig. 6)." if s == "hazard" else
               f"Scenario {s}: goal (green) and start (white) on the geopotential (cf. Fig. 6).")
    render("itokawa_time_hazard.png", ["--policy", policies["hazard"], "--sites", sites("hazard"), "--field", "time", "--view", "+z",
           "--size", "640x480"], "Expected time to the goal t_max (1 - V) of the hazard policy, seen from +z.")
    lines = ["## Figures", "", "Rendered by `hopnav render` (Embree, headlight, viridis); the command under each picture "
             "(POLICY files are this script's `--work` outputs).", ""]
    for name, caption, cmd in shown:
        lines += [f"![{caption}](images/{name})", "", caption, "", f"`{cmd}`", ""]
    return lines


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--hopnav", default="build/bin/hopnav")
    p.add_argument("--body", required=True)
    p.add_argument("--samples", required=True)
    p.add_argument("--scenarios", default="scenarios/itokawa.toml")
    p.add_argument("--runs", type=int, default=1000)
    p.add_argument("--seed", type=int, default=20261213)
    p.add_argument("--work", default="results_work")
    p.add_argument("--out", default="docs/results.md")
    a = p.parse_args()
    # Cached results live in a folder named after everything they depend on (the hopnav version,
    # the scenarios file, the body and dataset files, runs, seed), so changed inputs or another
    # hopnav never reuse stale policies.
    import hashlib
    h = hashlib.sha1()
    h.update(run([a.hopnav, "--version"]).strip().encode())
    for path in (a.scenarios, a.body, a.samples):
        st = os.stat(path)
        h.update(f"{os.path.abspath(path)}:{st.st_size}:{st.st_mtime_ns}".encode())
    h.update(open(a.scenarios, "rb").read())
    h.update(f"{a.runs}:{a.seed}".encode())
    a.work = os.path.join(a.work, h.hexdigest()[:12])
    os.makedirs(a.work, exist_ok=True)
    t0 = time.time()
    scenarios = ["flat", "hazard", "uphill"]
    main_rows, ablation_rows, ridge_rows, convergence = [], [], [], []
    for s in scenarios:
        w = lambda name: os.path.join(a.work, f"{s}_{name}")
        heuristic = evaluate(a, s, "heuristic", w("heuristic.json"))
        xyz = train(a, s, REFERENCE, w("xyz.h5"))
        surf = train(a, s, None, w("surface.h5"))
        rx = evaluate(a, s, xyz, w("xyz.json"))
        rs = evaluate(a, s, surf, w("surface.json"))
        chosen, hist = policy_info(surf)
        main_rows.append((s, "heuristic", "–", heuristic))
        main_rows.append((s, "learned, reference features", REFERENCE, rx))
        main_rows.append((s, "learned, surface-native", chosen, rs))
        for label, path in (("xyz", xyz), ("surface", surf)):
            _, h = policy_info(path)
            for i in range(len(h["max_delta"])):
                convergence.append((s, label, i + 1, h["max_delta"][i], h["train_residual"][i], h["holdout_residual"][i], h["start_value"][i]))
        for label, spec in ABLATION:
            pol = train(a, s, spec, w("ablation_" + spec.replace("+", "_").replace(":", "") + ".h5"))
            r = evaluate(a, s, pol, pol[:-3] + ".json")
            _, h = policy_info(pol)
            ablation_rows.append((s, label, spec, h["holdout_residual"][-1], len(h["max_delta"]), r))
        for ridge in RIDGES:
            pol = train(a, s, RIDGE_SET, w(f"ridge_{ridge}.h5"), ridge)
            r = evaluate(a, s, pol, pol[:-3] + ".json")
            _, h = policy_info(pol)
            ridge_rows.append((s, ridge, h["holdout_residual"][-1], h["start_value"][-1], len(h["max_delta"]), r))
    with open(os.path.join(os.path.dirname(a.out), "results_convergence.csv") + ".tmp", "w") as f:
        f.write("scenario,features,iteration,max_delta,train_residual,holdout_residual,start_value\n")
        for row in convergence:
            f.write(",".join(str(x) for x in row) + "\n")
    os.replace(os.path.join(os.path.dirname(a.out), "results_convergence.csv") + ".tmp", os.path.join(os.path.dirname(a.out), "results_convergence.csv"))
    lines = ["# Results: Itokawa, three scenarios", "",
             "Generated by `scripts/results.py` (do not edit by hand); %d runs per row, evaluation seed %d; training and "
             "evaluation results are cached in `--work`, so a rerun redoes only what is missing (this one took %.0f s)." % (a.runs, a.seed, time.time() - t0),
             "", f"Body: `{os.path.basename(a.body)}`; dataset: `{os.path.basename(a.samples)}`; scenarios: `{a.scenarios}` (sites and their choice explained there).",
             "The body file is `hopnav preprocess itokawa_gaskell64q_49152f.ply --density 1900 --period-hours 12.1324`, the dataset "
             "`hopnav sample BODY --n 500000 --seed 1` (area-uniform start states, uniform actions, 5-80 % of the mean surface escape speed).",
             "Rates with Wilson 95 % intervals, mean time with a normal 95 % interval, median time with an order-statistic 95 % interval; times of successful runs only, in hours.",
             "", "| scenario | policy | features | success | mean time (h) | median time (h) | hazard | escape | timeout | mean hops |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for s, name, spec, r in main_rows:
        lines.append(f"| {s} | {name} | `{spec}` | {pct(r, 'success')} | {hours(r, 'mean_time_h')} | {hours(r, 'median_time_h')} | "
                     f"{pct(r, 'hazard')} | {pct(r, 'escape')} | {pct(r, 'timeout')} | {r['mean_hops']:.1f} |")
    lines += ["", "The reference work's learned row (xyz monomials, its own Itokawa model and sites): " +
              ", ".join(f"{s} {100 * v[0]:.0f} % in {v[1]} h" for s, v in REFERENCE_LEARNED.items()) + ".", ""]
    lines += ["## Checks against the bar", ""]
    by = {(s, n): r for s, n, _, r in main_rows}
    for s in scenarios:
        h, x, u = by[(s, "heuristic")], by[(s, "learned, reference features")], by[(s, "learned, surface-native")]
        ok_order = u["success"] >= x["success"] >= h["success"]
        ok_97 = u["success"] >= 0.97
        ref_t = REFERENCE_LEARNED[s][1]
        ok_t = u["mean_time_h"] is not None and u["mean_time_h"] <= ref_t
        lines.append(f"- {s}: surface {100 * u['success']:.1f} % ≥ xyz {100 * x['success']:.1f} % ≥ heuristic {100 * h['success']:.1f} %: "
                     f"{'yes' if ok_order else 'NO'}; surface ≥ 97 %: {'yes' if ok_97 else 'NO'}; "
                     f"surface mean time {u['mean_time_h'] if u['mean_time_h'] is None else round(u['mean_time_h'], 2)} h ≤ reference {ref_t} h: {'yes' if ok_t else 'NO'}")
    lines += ["", "## Ablation over feature families", "",
              "Held-out Bellman residual (RMS over the 10 % of samples kept out of the fit, at the last iteration) and the policy's evaluation.", "",
              "| scenario | features | spec | held-out residual | iterations | success | mean time (h) | hazard | timeout |", "|---|---|---|---|---|---|---|---|---|"]
    for s, label, spec, res, its, r in ablation_rows:
        lines.append(f"| {s} | {label} | `{spec}` | {res:.4f} | {its} | {pct(r, 'success')} | {hours(r, 'mean_time_h')} | {pct(r, 'hazard')} | {pct(r, 'timeout')} |")
    lines += ["", "## Ridge", "", f"The surface-native set `{RIDGE_SET}` trained with each ridge (Tikhonov weight per sample); "
              "the scenarios file takes the best per scenario.", "",
              "| scenario | ridge | held-out residual | V(start) | iterations | success | mean time (h) | hazard | timeout | mean hops |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for s, ridge, res, v0, its, r in ridge_rows:
        lines.append(f"| {s} | {ridge} | {res:.4f} | {v0:.3f} | {its} | {pct(r, 'success')} | {hours(r, 'mean_time_h')} | {pct(r, 'hazard')} | "
                     f"{pct(r, 'timeout')} | {r['mean_hops']:.1f} |")
    lines += ["", "## Convergence", "", "`docs/results_convergence.csv`: per scenario, feature set and iteration: max_a ‖Δθ_a‖, the training and held-out Bellman residuals and V(start).", ""]
    lines += figures(a, {s: os.path.join(a.work, f"{s}_surface.h5") for s in scenarios})
    tmp = a.out + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines))
    os.replace(tmp, a.out)
    print(f"wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
