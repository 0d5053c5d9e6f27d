#!/usr/bin/env python3
"""Rest-point statistics of a hopnav sample file: outcomes, bounces, mean slide per hop and the
share of rests on facets steeper than the friction angle (facet normal against the local effective
gravity of the body file). Pure Python over h5dump (hdf5-tools), so it needs no h5py.

  scripts/rest_stats.py BODY.h5 SAMPLES.h5 [--friction 0.6]
"""
import argparse
import math
import os
import struct
import subprocess
import tempfile


def dataset(path, name, fmt):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "x.bin")
        subprocess.run(["h5dump", "-d", name, "-b", "LE", "-o", out, path], check=True, stdout=subprocess.DEVNULL)
        raw = open(out, "rb").read()
    size = struct.calcsize("<" + fmt)
    return list(struct.unpack("<%d%s" % (len(raw) // size, fmt), raw))


def has(path, name):
    return subprocess.run(["h5ls", path + name], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode == 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("body")
    ap.add_argument("samples")
    ap.add_argument("--friction", type=float, default=0.6, help="friction coefficient whose angle counts as steep")
    a = ap.parse_args()
    v = dataset(a.body, "/body/vertices", "d")
    f = dataset(a.body, "/body/faces", "i")
    g = dataset(a.body, "/surface/g_eff", "d")
    end = dataset(a.samples, "/samples/end_facet", "i")
    outcome = dataset(a.samples, "/samples/outcome", "B")
    bounces = dataset(a.samples, "/samples/bounces", "i")
    slide = dataset(a.samples, "/samples/slide_m", "d") if has(a.samples, "/samples/slide_m") else None
    limit = math.degrees(math.atan(a.friction))
    n = len(end)
    counts = [outcome.count(k) for k in range(4)]
    steep = rests = 0
    for i in range(n):
        if outcome[i] != 0 or end[i] < 0:
            continue
        a0, a1, a2 = f[3 * end[i]:3 * end[i] + 3]
        p = [v[3 * k:3 * k + 3] for k in (a0, a1, a2)]
        e1 = [p[1][j] - p[0][j] for j in range(3)]
        e2 = [p[2][j] - p[0][j] for j in range(3)]
        nrm = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
        ge = [sum(g[3 * k + j] for k in (a0, a1, a2)) / 3.0 for j in range(3)]
        cosang = -sum(nrm[j] * ge[j] for j in range(3)) / (math.sqrt(sum(x * x for x in nrm)) * math.sqrt(sum(x * x for x in ge)))
        slope = math.degrees(math.acos(max(-1.0, min(1.0, cosang))))
        rests += 1
        steep += slope > limit
    print(f"samples {n}: settled {counts[0]}, escaped {counts[1]}, timeout {counts[2]}, max_bounces {counts[3]}")
    capped = sum(1 for i in range(n) if outcome[i] == 0 and bounces[i] >= 60)
    print(f"mean bounces {sum(bounces) / n:.2f}; 'settled' with 60 or more bounces (the default cap; files before 0.3 called these settled): {capped}")
    print(f"mean slide per hop {sum(slide) / n:.4g} m" if slide is not None else "mean slide per hop: not recorded (0 by construction)")
    print(f"rests on facets steeper than the friction angle {limit:.1f} deg: {100.0 * steep / max(rests, 1):.2f} % of {rests}")


if __name__ == "__main__":
    main()
