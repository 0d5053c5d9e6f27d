#!/usr/bin/env bash
# Fuzzes every reader hopnav has (docs/robustness.md): builds the libFuzzer targets of tests/fuzz
# with clang against the libraries of the normal build (scripts/setup.sh makes it when missing),
# writes the HDF5 templates with that build's hopnav, and runs each target for SECONDS seconds
# (default 60), as many at once as there are cores. Each target starts from its committed seeds
# (tests/fuzz/corpus/<target>), its regression inputs (tests/fuzz/regressions/<target>) and the
# hostile files of its format (tests/hostile/files). Fails on any crash, hang (-timeout=10),
# out-of-memory (-rss_limit_mb=2048), sanitizer report or uncaught exception.
#
#   HOPNAV_FUZZ_TARGETS="mesh_ply body_h5"  only these targets
#   HOPNAV_READER_ISOLATION=0               assimp and PCL in-process instead of in a child:
#                                           explores the libraries themselves (their crashes are
#                                           then findings for the format checks, not failures of
#                                           hopnav as users run it; leak reports are off)
#   HOPNAV_FUZZ_FLAGS="-jobs=..."           extra libFuzzer flags
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
root=$PWD
out=build-fuzz
if ! command -v clang++ >/dev/null; then echo "fuzz: clang++ not found (run scripts/install_deps.sh)"; exit 1; fi
[[ -x build/bin/hopnav ]] || ./scripts/setup.sh
cmake -S . -B "$out" -DHOPNAV_FUZZ=ON -DHOPNAV_FUZZ_LINK_BUILD="$root/build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DHOPNAV_WERROR="${HOPNAV_WERROR:-OFF}" >/dev/null
cmake --build "$out" -j"$(nproc)"

# HDF5 templates: a small body (with a gravity mesh and a coarse cached field: 300 KB, so that a
# mutation costs milliseconds), samples and a policy.
templates=$out/templates
if [[ ! -f $templates/policy.h5 || build/bin/hopnav -nt $templates/policy.h5 ]]; then
  rm -rf "$templates" && mkdir -p "$templates"
  hopnav=build/bin/hopnav
  cp tests/fuzz/template_scenario.toml "$templates/scenario.toml"
  "$hopnav" generate --kind ellipsoid --faces 80 --axes 60,40,30 --out "$templates/tiny.obj" 2>/dev/null
  "$hopnav" preprocess "$templates/tiny.obj" --units m --density 1900 --period-hours 12 --eigenfunctions 4 --field-cell-m 100 \
    --gravity-faces 60 --out "$templates/body.h5" 2>/dev/null
  "$hopnav" sample "$templates/body.h5" --n 300 --chunk 300 --headings 4 --speeds 3 --out "$templates/samples.h5" --quiet 2>/dev/null
  "$hopnav" train "$templates/body.h5" "$templates/samples.h5" --scenario "$templates/scenario.toml" --out "$templates/policy.h5" \
    --quiet >/dev/null 2>&1
fi
export HOPNAV_FUZZ_TEMPLATES=$root/$templates
if [[ ${HOPNAV_READER_ISOLATION:-1} == 0 ]]; then
  # assimp leaks on many malformed files: harmless in the child process hopnav runs it in, but
  # here it is in-process, where LeakSanitizer would report each one.
  export ASAN_OPTIONS=detect_leaks=0 HOPNAV_FUZZ_FLAGS="${HOPNAV_FUZZ_FLAGS:-} -detect_leaks=0"
fi

# The extension of each target's inputs (for the hostile files it replays).
declare -A extension=([pds_tab]=tab [plate]=txt [icq]=icq [tetgen]=none [mesh_obj]=obj [mesh_ply]=ply [mesh_stl]=stl
  [mesh_off]=off [mesh_gltf]=gltf [mesh_glb]=glb [field_ply]=ply [point_cloud_pcd]=pcd [point_cloud_ply]=ply [scenario]=toml
  [points_csv]=csv [paths_csv]=csv [localization_csv]=csv [body_h5]=none [samples_h5]=none [policy_h5]=none)
targets=${HOPNAV_FUZZ_TARGETS:-"${!extension[*]}"}
mkdir -p "$out/logs"
for t in $targets; do
  corpus=$out/corpus/$t
  mkdir -p "$corpus" "$out/artifacts/$t"
  for d in tests/fuzz/corpus/$t tests/fuzz/regressions/$t; do
    [[ -d $d ]] && cp -n "$d"/* "$corpus"/ 2>/dev/null || true
  done
  for f in tests/hostile/files/*."${extension[$t]}"; do
    [[ -f $f ]] && cp -n "$f" "$corpus"/ 2>/dev/null || true
  done
done

run_target() {
  local t=$1 seconds=$2 out=$3
  local corpus=$out/corpus/$t largest
  # Room for mutations of the largest seed (at least 4 KiB).
  largest=$(find "$corpus" -type f -printf '%s\n' | sort -n | tail -n 1)
  local max_len=$(((${largest:-0} * 2) > 4096 ? ${largest:-0} * 2 : 4096))
  if "$out/bin/fuzz_$t" -max_total_time="$seconds" -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$out/artifacts/$t/" ${HOPNAV_FUZZ_FLAGS:-} "$corpus" > "$out/logs/$t.log" 2>&1; then
    echo "$t ok"
  else
    echo "$t FAILED (see $out/logs/$t.log and $out/artifacts/$t)"
  fi
}
export -f run_target
echo "fuzz: $(wc -w <<< "$targets") targets for ${seconds} s each, $(nproc) at a time"
results=$(printf '%s\n' $targets | xargs -P "$(nproc)" -I{} bash -c "run_target {} $seconds $out")
echo "$results"

printf '\n| target | runs | exec/s | coverage (edges) | features | corpus | result |\n|---|---|---|---|---|---|---|\n'
for t in $targets; do
  log=$out/logs/$t.log
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | head -n 1)
  done_line=$(grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -n 1 || true)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<< "$done_line")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<< "$done_line")
  execs=$(sed -n 's/.* exec\/s: \([0-9]*\).*/\1/p' <<< "$done_line")
  corp=$(sed -n 's/.* corp: \([0-9]*\/[0-9a-zA-Z]*\).*/\1/p' <<< "$done_line")
  result=$(grep -q "^$t ok" <<< "$results" && echo ok || echo FAILED)
  echo "| $t | ${runs:-?} | ${execs:-?} | ${cov:-?} | ${ft:-?} | ${corp:-?} | $result |"
done
if grep -q FAILED <<< "$results"; then
  echo "fuzz: a target failed"
  exit 1
fi
echo "fuzz: every reader survived"
