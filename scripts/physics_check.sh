#!/usr/bin/env bash
# The contact guarantee of the hop simulator over 10^5 hops: 34,000 on each of Itokawa 49k, Eros
# and Kleopatra with the debug hook (HopOptions::check_arcs) sampling every accepted arc against the
# double-precision signed distance: 0 points deeper than 1 mm, 0 rests inside, 0 launch self-hits.
# Needs the shared shapes and a built tree (scripts/setup.sh). See docs/physics.md for its minutes.
set -euo pipefail
cd "$(dirname "$0")/../build"
ctest --output-on-failure -L physics_check --timeout 5400 -V | grep -E "hops \(float margin|Passed|Failed|tests passed"
