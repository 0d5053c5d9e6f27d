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
"$python" - "$dir/one.h5" "$dir/two.h5" "$formats" <<'PY'
import re, sys
import h5py, numpy as np
one, two, formats = sys.argv[1:4]
with h5py.File(one, "r") as a, h5py.File(two, "r") as b:
    for k in a["samples"]:
        assert np.array_equal(a["samples"][k][:], b["samples"][k][:]), k
    assert a.attrs["count"] == 40
text = open(formats).read()
snippet = re.search(r"## Hop sample file.*?```python\n(.*?)```", text, re.S).group(1)
exec(snippet.replace('"SAMPLES.h5"', repr(one)))
print("distributed run identical; docs snippet ran")
PY
