#!/usr/bin/env bash
# Sets up (scripts/setup.sh) and runs every test. Shape models are read from ../shared/shapes
# (override with HOPNAV_SHAPES_DIR); tests that need them are skipped, with a message, without.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cd build
# The physics_check label (10^5 hops of the contact guarantee, scripts/physics_check.sh) is not
# part of the default run.
ctest --output-on-failure -j"$(nproc)" --timeout 900 -LE physics_check
