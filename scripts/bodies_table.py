#!/usr/bin/env python3
"""The across-bodies table of docs/results_bodies.md from finished `hopnav demo --shape` folders.

Usage: scripts/bodies_table.py [--out FILE] NAME=DEMO_DIR [NAME=DEMO_DIR ...]

Each DEMO_DIR holds a demo's results.json, results.md (its feasibility lines) and
demo_options.txt (the command's options). Nothing is recomputed here: the numbers are the demo's.
"""
import argparse
import json
import os
import re
import sys


def pct(x):
    return f"{100.0 * x:.1f} %"


def interval(row, key):
    lo, hi = row[key + "_ci"]
    return f"[{100.0 * lo:.1f}, {100.0 * hi:.1f}]"


def hours(row):
    return "–" if row["mean_time_h"] is None else f"{row['mean_time_h']:.2f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dirs", nargs="+", metavar="NAME=DEMO_DIR")
    ap.add_argument("--out", help="write the table here (default: stdout)")
    a = ap.parse_args()
    lines = ["| body | scenario | learned success | learned mean time (h) | heuristic success | heuristic mean time (h) | "
             "learned ≥ heuristic | fastest observed chain |", "|---|---|---|---|---|---|---|---|"]
    options = []
    for item in a.dirs:
        name, _, d = item.partition("=")
        if not d:
            sys.exit(f"bodies_table: {item}: expected NAME=DEMO_DIR")
        try:
            r = json.load(open(os.path.join(d, "results.json")))
            md = open(os.path.join(d, "results.md")).read()
            options.append(f"- {name}: `{open(os.path.join(d, 'demo_options.txt')).read().strip()}`")
        except OSError as e:
            sys.exit(f"bodies_table: {d}: {e.strerror} ({e.filename})")
        chains = dict(re.findall(r"^- (\w+): (the fastest chain.*|no chain.*)$", md, re.M))
        rows = {(x["scenario"], x["policy"]): x for x in r["rows"]}
        for s in ("flat", "hazard", "uphill"):
            l, h = rows[(s, "learned")], rows[(s, "heuristic")]
            chain = chains.get(s, "–")
            m = re.match(r"the fastest chain of observed hops reaches the goal in (\d+) hop\(s\), ([\d.]+) h", chain)
            chain = f"{m.group(1)} hops, {m.group(2)} h" if m else chain
            verdict = "yes" if r["learned_not_worse"][s] else "**no**"
            lines.append(f"| {name} | {s} | {pct(l['success'])} {interval(l, 'success')} | {hours(l)} | "
                         f"{pct(h['success'])} {interval(h, 'success')} | {hours(h)} | {verdict} | {chain} |")
    text = "\n".join(lines) + "\n\nDemo options (`demo_options.txt`):\n\n" + "\n".join(options) + "\n"
    if a.out:
        open(a.out, "w").write(text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
