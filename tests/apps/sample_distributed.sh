#!/usr/bin/env bash
# hopnav sample under mpirun gives the same samples as one process, and the Python snippet of
# docs/formats.md reads the file. Usage: sample_distributed.sh HOPNAV MPIEXEC PYTHON FORMATS_MD
set -euo pipefail
hopnav=$1 mpiexec=$2 python=$3 formats=$4
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$hopnav" generate --kind ellipsoid --faces 1500 --out "$dir/body.obj" 2>/dev/null
"$hopnav" preprocess "$dir/body.obj" --units m --density 2000 --period-hours 5 --eigenfunctions 8 --no-cached-field \
  --out "$dir/body.h5" 2>/dev/null
"$hopnav" sample "$dir/body.h5" --n 40 --chunk 8 --seed 3 --out "$dir/one.h5" 2>/dev/null
"$mpiexec" -n 2 --oversubscribe --allow-run-as-root "$hopnav" sample "$dir/body.h5" --n 40 --chunk 8 --seed 3 \
  --out "$dir/two.h5"
# kill -9 in the middle, then --resume: the same samples as the uninterrupted run.
"$hopnav" sample "$dir/body.h5" --n 40 --chunk 4 --seed 3 --threads 1 --out "$dir/killed.h5" 2>/dev/null &
pid=$!
sleep 0.7
kill -9 "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
"$hopnav" sample "$dir/body.h5" --n 40 --chunk 4 --seed 3 --resume --out "$dir/killed.h5" 2>/dev/null
"$hopnav" sample "$dir/body.h5" --n 40 --chunk 4 --seed 3 --out "$dir/four.h5" 2>/dev/null
"$python" - "$dir/one.h5" "$dir/two.h5" "$formats" "$dir/killed.h5" "$dir/four.h5" <<'PY'
import re, sys
import h5py, numpy as np
one, two, formats, killed, four = sys.argv[1:6]
for x, y in ((one, two), (killed, four), (one, four)):
    with h5py.File(x, "r") as a, h5py.File(y, "r") as b:
        for k in a["samples"]:
            assert np.array_equal(a["samples"][k][:], b["samples"][k][:]), (x, y, k)
        assert a.attrs["count"] == 40
text = open(formats).read()
snippet = re.search(r"## Hop sample file.*?```python\n(.*?)```", text, re.S).group(1)
exec(snippet.replace('"SAMPLES.h5"', repr(one)))
print("distributed, resumed-after-kill and single runs identical; docs snippet ran")
PY
