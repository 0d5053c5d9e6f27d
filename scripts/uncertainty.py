#!/usr/bin/env python3
"""Risk bounds and localization uncertainty on Itokawa (issue 20) -> docs/results_uncertainty.md.

  /usr/bin/python3 scripts/uncertainty.py --hopnav build/bin/hopnav --body BODY.h5 --samples SAMPLES.h5 \\
      [--scenarios scenarios/itokawa.toml] [--work DIR] [--runs 1000] [--risk-runs 2000] [--test-seed 4242]

BODY.h5 from `hopnav preprocess itokawa_gaskell64q_49152f.ply --units km --density 1900
--period-hours 12.1324`, SAMPLES.h5 from `hopnav sample BODY.h5 --n 200000 --seed 1`. Every
setting is the shipped one (scenario file, train defaults); the test seed is used by no choice.

Risk: on the `risk` scenario, the risk-neutral policy and policies trained with --max-hazard at
several bounds, and the heuristic, each evaluated on --risk-runs episodes: P(hazard) against the
mean time to goal (a Pareto figure). Localization: on flat, hazard, uphill and risk, the learned policy
acting on the latest fix, the QMDP policy on a particle belief, and the heuristic on the fix, at
sigma = 0, 1/4, 1/2, 1, 2 goal radii, --runs episodes each, the same runs and seed for every policy.
Work files are cached in --work (stages write atomically), so a rerun resumes.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys

BOUNDS = [0.01, 0.05]
SIGMAS = [0.0, 0.25, 0.5, 1.0, 2.0]  # goal radii
# `risk` joined Itokawa's three in 0.14 (after 0.13.1's uphill interval at sigma = 1 included 0,
# before any localization run on it): its goal is ringed by hazards, where a wrong fix costs most.
LOCALIZATION_SCENARIOS = ["flat", "hazard", "uphill", "risk"]
Z = 1.959963984540054


def run(cmd):
    print("+", " ".join(cmd), file=sys.stderr, flush=True)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def once(path, cmd):
    if not os.path.exists(path):
        run(cmd)
    return path


def load(path):
    with open(path) as f:
        return json.load(f)


def goal_radius(scenarios, name):
    import tomllib
    with open(scenarios, "rb") as f:
        return float(tomllib.load(f)["scenarios"][name]["goals"][0]["radius_m"])


def svg_write(path, parts):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(parts) + "\n")
    os.replace(tmp, path)


def pareto_svg(points, path, grey=()):
    """P(hazard) against the mean time to goal with failures at the horizon; points: (label, time_h,
    hazard, colour) on the test seed; grey: (time_h, hazard) of the risk search's validation
    candidates. P on a log axis (the heuristic's tens of per cent would squeeze the bound's
    region into a few pixels); a rate of 0 is drawn at the axis' floor."""
    w, h, pad, top = 520, 340, 56, 20
    floor, ceil = 1e-4, 1.0
    tmax = max([p[1] for p in points] + [g[0] for g in grey]) * 1.15
    sx = lambda t: pad + (w - pad - 20) * t / tmax
    sy = lambda p: top + (h - pad - top) * (math.log10(ceil) - math.log10(max(p, floor))) / (math.log10(ceil) - math.log10(floor))
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="11">',
             '<rect width="100%" height="100%" fill="white"/>',
             f'<rect x="{pad}" y="{top}" width="{w - pad - 20}" height="{h - pad - top}" fill="none" stroke="#888"/>']
    for tick in (1e-4, 1e-3, 1e-2, 1e-1, 1.0):
        parts.append(f'<text x="{pad - 4}" y="{sy(tick) + 4:.1f}" text-anchor="end">{100 * tick:g} %</text>')
    parts += [f'<line x1="{pad}" y1="{sy(0.01):.1f}" x2="{w - 20}" y2="{sy(0.01):.1f}" stroke="#bbb" stroke-dasharray="3,3"/>',
              f'<text x="{w - 80}" y="{sy(0.01) - 4:.1f}">1 % bound</text>',
              f'<text x="{pad}" y="{h - 14}">mean time to goal, failures at the horizon [h] (0 to {tmax:.1f}); P = 0 drawn at {100 * floor:g} %</text>',
              f'<text x="4" y="12">P(hazard), log scale</text>']
    for t, p in grey:
        parts.append(f'<circle cx="{sx(t):.1f}" cy="{sy(p):.1f}" r="2.5" fill="#bbb"/>')
    placed = []  # label boxes so far: (x, y)
    for label, t, p, colour in points:
        x, y = sx(t), sy(p)
        parts.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="4" fill="{colour}"/>')
        ly = y - 4
        # Labels that would overprint one placed before move down a line at a time.
        while any(abs(ly - py) < 12 and abs(x - px) < 7 * max(len(label), len(other), 8) for px, py, other in placed):
            ly += 12
        placed.append((x, ly, label))
        parts.append(f'<text x="{x + 6:.1f}" y="{ly:.1f}">{label}</text>')
    parts.append("</svg>")
    svg_write(path, parts)


def sigma_svg(curves, sigmas, path):
    """Success against sigma (goal radii), one panel per scenario; curves[scenario][policy] = [success]."""
    w, h, pad = 280, 220, 40
    colours = {"learned": "#1b9e77", "qmdp": "#7570b3", "heuristic": "#d95f02"}
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w * len(curves)}" height="{h + 30}" font-family="sans-serif" font-size="11">',
             '<rect width="100%" height="100%" fill="white"/>']
    for k, (scenario, per) in enumerate(curves.items()):
        x0 = k * w + pad
        sx = lambda s: x0 + (w - pad - 10) * s / max(sigmas)
        sy = lambda p: 10 + (h - pad) * (1 - p)
        parts.append(f'<rect x="{x0}" y="10" width="{w - pad - 10}" height="{h - pad}" fill="none" stroke="#888"/>')
        parts.append(f'<text x="{x0 + 5}" y="24">{scenario}</text>')
        for s in sigmas:
            parts.append(f'<text x="{sx(s) - 6:.1f}" y="{h - pad + 24}">{s:g}</text>')
        for p in (0.0, 0.5, 1.0):
            parts.append(f'<text x="{x0 - 24}" y="{sy(p) + 4:.1f}">{p:.1f}</text>')
        for name, ys in per.items():
            pts = " ".join(f"{sx(s):.1f},{sy(y):.1f}" for s, y in zip(sigmas, ys))
            parts.append(f'<polyline fill="none" stroke="{colours[name]}" stroke-width="1.5" points="{pts}"/>')
    x = 10
    for name, c in colours.items():
        parts.append(f'<rect x="{x}" y="{h + 12}" width="12" height="4" fill="{c}"/><text x="{x + 16}" y="{h + 18}">{name}</text>')
        x += 90
    parts.append(f'<text x="{x + 10}" y="{h + 18}">sigma [goal radii]; y: success</text></svg>')
    svg_write(path, parts)


def paired_diff_ci(a_csv, b_csv):
    """Difference of success (a − b) over the same runs (episode r of both draws from the streams
    of (seed, r)), with a normal 95 % interval of the per-run differences' mean."""
    def goals(path):
        with open(path) as f:
            return {int(row["run"]): row["event"] == "goal" for row in csv.DictReader(f)}
    a, b = goals(a_csv), goals(b_csv)
    if a.keys() != b.keys():
        sys.exit(f"uncertainty: {a_csv} and {b_csv} hold different runs")
    d = [float(a[r]) - float(b[r]) for r in sorted(a)]
    n = len(d)
    mean = sum(d) / n
    sd = math.sqrt(sum((x - mean) ** 2 for x in d) / (n - 1)) if n > 1 else 0.0
    half = Z * sd / math.sqrt(n)
    return mean, mean - half, mean + half


def diff_ci(p1, p2, n):
    """Difference p1 - p2 of two success rates over n runs each, with a normal 95 % interval
    (variances added as if independent: the shared seed makes the true interval narrower)."""
    d = p1 - p2
    half = Z * math.sqrt(p1 * (1 - p1) / n + p2 * (1 - p2) / n)
    return d, d - half, d + half


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hopnav", default="build/bin/hopnav")
    ap.add_argument("--body", required=True)
    ap.add_argument("--samples", required=True)
    ap.add_argument("--scenarios", default="scenarios/itokawa.toml")
    ap.add_argument("--work", default="/tmp/hopnav_uncertainty")
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--risk-runs", type=int, default=2000)
    ap.add_argument("--test-seed", type=int, default=4242)
    ap.add_argument("--out", default="docs/results_uncertainty.md")
    ap.add_argument("--figures", default="docs/images")
    ap.add_argument("--skip-localization", action="store_true")
    ap.add_argument("--skip-risk", action="store_true", help="only the localization table (a confirmation run)")
    ap.add_argument("--skip-heuristic", action="store_true", help="localization cells of the learned and QMDP policies only")
    ap.add_argument("--localization-scenarios", default=",".join(LOCALIZATION_SCENARIOS))
    ap.add_argument("--sigmas", default=",".join(f"{s:g}" for s in SIGMAS), help="goal radii, comma-separated")
    ap.add_argument("--bounds", default=",".join(f"{b:g}" for b in BOUNDS), help="risk bounds to train for, comma-separated")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    W = lambda name: os.path.join(a.work, name)
    hop = a.hopnav
    base_eval = lambda sc, pol, runs, out, extra=(): once(out, [hop, "evaluate", a.body, "--scenario", f"{a.scenarios}:{sc}", "--policy", pol,
                                                              "--samples", a.samples, "--runs", str(runs), "--seed", str(a.test_seed),
                                                              "--json", out, *extra])
    lines = ["# Risk bounds and localization uncertainty on Itokawa (issue 20)", "",
             f"Made by `scripts/uncertainty.py` (body {os.path.basename(a.body)}, samples {os.path.basename(a.samples)}, "
             f"test seed {a.test_seed}, never used by any choice; shipped settings, nothing tuned on these runs).", ""]
    # Risk.
    # The risk-neutral policy, trained where it is flown (the risk table, or risk's localization).
    risk_neutral = lambda: once(W("risk_neutral.h5"), [hop, "train", a.body, a.samples, "--scenario", f"{a.scenarios}:risk", "--quiet",
                                                       "--out", W("risk_neutral.h5")])
    policies = {} if a.skip_risk else {"risk-neutral": risk_neutral()}
    bounds = [] if a.skip_risk else [float(b) for b in a.bounds.split(",") if b]
    for b in bounds:
        out = W(f"risk_{b:g}.h5")
        policies[f"max-hazard {b:g}"] = once(out, [hop, "train", a.body, a.samples, "--scenario", f"{a.scenarios}:risk", "--quiet",
                                                   "--max-hazard", str(b), "--out", out])
    rows, points, sweep = [], [], []
    risk_policies = [] if a.skip_risk else list(policies.items()) + [("heuristic", "heuristic")]
    colours = {"risk-neutral": "#1b9e77", "heuristic": "#d95f02"}
    for label, pol in risk_policies:
        r = load(base_eval("risk", pol, a.risk_runs, W(f"risk_eval_{label.replace(' ', '_')}.json")))
        chosen = ""
        if pol != "heuristic":
            import h5py
            with h5py.File(pol, "r") as f:
                lam = float(f.attrs["hazard_penalty"])
                method = f.attrs["risk_method"]
                method = method.decode() if isinstance(method, bytes) else str(method)
                met = int(f.attrs["risk_bound_met"])
                outcome = f.attrs.get("risk_outcome", b"met" if met else b"not met")  # since 0.11
                outcome = outcome.decode() if isinstance(outcome, bytes) else str(outcome)
                margin = float(f.attrs.get("hazard_margin", 0.0))
                if "/risk" in f and not sweep:
                    methods = f["/risk"].attrs["methods"]
                    methods = (methods.decode() if isinstance(methods, bytes) else str(methods)).split("\n")
                    margins = list(f["/risk"].attrs.get("margins", [0.0] * len(methods)))
                    bases = f["/risk"].attrs.get("bases", "\n".join(["the selected candidate"] * len(methods)))  # since 0.15
                    bases = (bases.decode() if isinstance(bases, bytes) else str(bases)).split("\n")
                    for m, g, base, row in zip(methods, margins, bases, f["/risk/penalty_runs_hazard_hi_success_time_h"][()]):
                        sweep.append((m, float(g), base, *map(float, row)))
            if label != "risk-neutral":
                chosen = f"λ = {lam:g} ({method}{f', hazards grown by {margin:g}' if margin > 0 else ''}){'' if outcome == 'met' else ', bound ' + outcome + ' on validation'}"
            else:
                chosen = "selection only"
        success_time = "—" if r["mean_time_h"] is None else f"{r['mean_time_h']:.2f}"  # none: no run arrived
        rows.append(f"| {label} | {chosen} | {r['runs']} | {100 * r['success']:.1f} % | {100 * r['hazard']:.2f} % | "
                    f"{100 * r['hazard_upper_95']:.2f} % | {success_time} | {r['time_to_goal_mean_h']:.2f} | {r['time_to_goal_cvar_h']:.2f} |")
        points.append((label, r["time_to_goal_mean_h"], r["hazard"], colours.get(label, "#7570b3")))
    sweep_rows = [f"| {lam:g} | {m} | {g:g} | {int(runs)} | {100 * hz:.2f} % | {100 * hi:.2f} % | {100 * su:.1f} % | {t:.2f} | {base} |"
                  for m, g, base, lam, runs, hz, hi, su, t in sweep]
    lines += [] if a.skip_risk else ["## Risk: the `risk` scenario", "",
              "Start D, goal B (20 m) behind a ring of six 20 m hazards open at the back (scenarios/itokawa.toml; since 0.16, "
              "the half ring of 0.9–0.15 is `risk_half_ring`). "
              "`hopnav train --max-hazard P`: the selected candidate is remade at hazard penalties λ of [1, 2, 4, 8, 16, 32] by "
              "two methods (retrained with −λ per hazard, also on labels with the hazards grown by half their radius; a penalized "
              "critic Q − (λ − 1) P_H one policy-improvement step from the risk-neutral policy), each method and margin ascending λ "
              "until a candidate meets the bound while arriving (bisecting after a collapse), each flown up to 2000 times from the "
              "start on validation streams (stopped once the bound cannot be met), and the fastest whose upper 95 % "
              "bound meets P is kept; where none that still arrives keeps it, the same search runs from the other learner "
              "family's best candidate (since 0.15; docs/learning.md \"Risk\"). Evaluation: "
              f"{a.risk_runs} runs on the test seed.", "",
              "| policy | chosen | runs | success | hazard | upper 95 % bound | mean time of successes (h) | mean time to goal, failures at 24 h (h) | CVaR 0.1 of it (h) |",
              "|---|---|---|---|---|---|---|---|---|", *rows, "",
              "![P(hazard) against time](images/itokawa_risk_pareto.svg)", "",
              "Every candidate the risk search tried (validation runs from the start, never the test seed; grey in the figure):", "",
              "| λ | method | hazard margin | runs | hazard | upper 95 % bound | success | mean time to goal, failures at 24 h (h) | made from |",
              "|---|---|---|---|---|---|---|---|---|", *sweep_rows, ""]
    if not a.skip_risk:
        pareto_svg(points, os.path.join(a.figures, "itokawa_risk_pareto.svg"),
                   [(t, hz) for m, g, base, lam, runs, hz, hi, su, t in sweep])
    # Localization.
    if not a.skip_localization:
        curves, table = {}, []
        sigmas = [float(x) for x in a.sigmas.split(",") if x]
        who_flies = ["learned", "qmdp"] if a.skip_heuristic else ["learned", "qmdp", "heuristic"]
        for sc in [x for x in a.localization_scenarios.split(",") if x]:
            # (risk's default train is the risk-neutral policy above, on the same samples)
            pol = risk_neutral() if sc == "risk" else once(W(f"policy_{sc}.h5"), [hop, "train", a.body, a.samples, "--scenario",
                                                                                         f"{a.scenarios}:{sc}", "--quiet", "--out", W(f"policy_{sc}.h5")])
            rg = goal_radius(a.scenarios, sc)
            per = {name: [] for name in who_flies}
            for s in sigmas:
                sigma = s * rg
                res = {}
                for name, who, extra in (("learned", pol, []), ("qmdp", pol, ["--belief", "qmdp"] if sigma > 0 else []), ("heuristic", "heuristic", [])):
                    if name not in who_flies:
                        continue
                    out = W(f"loc_{sc}_{name}_{s:g}.json")
                    episodes = ["--episodes", W(f"loc_{sc}_{name}_{s:g}.csv")] if name != "heuristic" else []
                    res[name] = load(base_eval(sc, who, a.runs, out, ["--localization-sigma-m", f"{sigma:g}", *extra, *episodes]))
                    per[name].append(res[name]["success"])
                d, lo, hi = diff_ci(res["qmdp"]["success"], res["learned"]["success"], a.runs)
                _, plo, phi = paired_diff_ci(W(f"loc_{sc}_qmdp_{s:g}.csv"), W(f"loc_{sc}_learned_{s:g}.csv"))
                fmt_t = lambda r: "—" if r["mean_time_h"] is None else f"{r['mean_time_h']:.2f}"
                heur = f"{100 * res['heuristic']['success']:.1f} % / {fmt_t(res['heuristic'])}" if "heuristic" in res else "not flown"
                table.append(f"| {sc} | {s:g} ({sigma:g} m) | {100 * res['learned']['success']:.1f} % / {fmt_t(res['learned'])} | "
                             f"{100 * res['qmdp']['success']:.1f} % / {fmt_t(res['qmdp'])} | {heur} | "
                             f"{100 * d:+.1f} [{100 * plo:+.1f}, {100 * phi:+.1f}] | [{100 * lo:+.1f}, {100 * hi:+.1f}] |")
            curves[sc] = per
        sigma_svg(curves, sigmas, os.path.join(a.figures, "itokawa_localization.svg"))
        lines += ["## Localization: success against the fix's σ", "",
                  "Each policy acts on a fix off by σ (isotropic on the surface, snapped to the nearest facet) and every hop flies "
                  "from the true rest point: the learned policy on the latest fix, QMDP on a 32-particle belief (predicted through "
                  "each hop by the simulator, weighted by each fix), the heuristic on the latest fix. "
                  f"{a.runs} runs per cell, the same seed for every policy. Difference: QMDP − learned success with a normal 95 % "
                  "interval of the per-run differences (paired: run r of both policies draws from the same streams of (seed, r); "
                  "pairs independent across r), and, as before 0.13.1, the interval with the two variances added as if independent "
                  "(wider: it ignores the pairing).", "",
                  "| scenario | σ (goal radii) | learned: success / mean time (h) | QMDP | heuristic | QMDP − learned (points), paired 95 % | unpaired 95 % |",
                  "|---|---|---|---|---|---|---|", *table, "",
                  "![success against sigma](images/itokawa_localization.svg)", ""]
    tmp = a.out + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, a.out)
    print(f"wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
