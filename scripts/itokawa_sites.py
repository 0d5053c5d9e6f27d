#!/usr/bin/env python3
"""Prints the figures behind the sites of a scenario file: for each site the nearest surface
vertex, the mean and max slope and the mean geopotential over the vertices within 30 m, and the
distances between the sites. Needs numpy and h5py (python3-h5py).

  scripts/itokawa_sites.py BODY.h5 [scenarios/itokawa.toml]

The TOML is read with tomllib (Python >= 3.11) when available, else the site lines are parsed
with a regular expression (the format the shipped file uses).
"""
import re
import sys

import h5py
import numpy as np


def sites_from(path):
    text = open(path).read()
    try:
        import tomllib
        doc = tomllib.loads(text)
        out = []
        for name, s in doc["scenarios"].items():
            out.append((f"{name}.start", s["start_m"], 0.0))
            for kind in ("goals", "hazards"):
                for k, g in enumerate(s.get(kind, [])):
                    out.append((f"{name}.{kind}[{k}]", g["centre_m"], g["radius_m"]))
        return out
    except ImportError:
        out = []
        for m in re.finditer(r"(start_m|centre_m) = \[([^\]]+)\](?:, radius_m = ([0-9.]+))?", text):
            out.append((m.group(1), [float(x) for x in m.group(2).split(",")], float(m.group(3) or 0.0)))
        return out


def main():
    body = sys.argv[1]
    scenario = sys.argv[2] if len(sys.argv) > 2 else "scenarios/itokawa.toml"
    with h5py.File(body, "r") as f:
        v = f["/body/vertices"][:]
        slope = f["/surface/slope_deg"][:, 0]
        u = f["/surface/geopotential"][:, 0]
    print(f"{body}: {len(v)} vertices; U_eff from {u.min():.5f} (highest potential energy) to {u.max():.5f} m^2/s^2 (deepest)")
    sites = sites_from(scenario)
    for name, c, r in sites:
        c = np.asarray(c)
        d = np.linalg.norm(v - c, axis=1)
        near = d < 30.0
        print(f"{name:22s} ({c[0]:7.1f}, {c[1]:6.1f}, {c[2]:7.1f}) r {r:5.1f} m: nearest vertex {d.min():5.1f} m away; "
              f"within 30 m slope mean {slope[near].mean():4.1f} max {slope[near].max():4.1f} deg, U_eff {u[near].mean():.5f}")
    names = [s[0] for s in sites]
    pts = np.array([s[1] for s in sites])
    print("distances [m]:")
    for i in range(len(sites)):
        print("  " + names[i].ljust(22) + " ".join(f"{np.linalg.norm(pts[i] - pts[j]):6.1f}" for j in range(len(sites))))


if __name__ == "__main__":
    main()
