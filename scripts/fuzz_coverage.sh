#!/usr/bin/env bash
# Measures how much of each reader the fuzz corpora reach (docs/robustness.md): rebuilds the fuzz
# targets with clang's source-based coverage in build-fuzz-cov, runs every input of each
# target's corpus once (build-fuzz/corpus/<target>, grown by scripts/fuzz.sh; run that first),
# and prints, per target, the share of its reader functions' code regions and branch directions
# that ran. Code run in
# the isolated child (assimp's and PCL's own) is not counted: it is theirs, and uninstrumented.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
out=build-fuzz-cov
[[ -d build-fuzz/corpus ]] || { echo "fuzz_coverage: no corpora in build-fuzz/corpus (run scripts/fuzz.sh first)"; exit 1; }
cmake -S . -B "$out" -DHOPNAV_FUZZ=ON -DHOPNAV_FUZZ_COVERAGE=ON -DHOPNAV_FUZZ_LINK_BUILD="$root/build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ >/dev/null
cmake --build "$out" -j"$(nproc)" >/dev/null
export HOPNAV_FUZZ_TEMPLATES=$root/build-fuzz/templates
mkdir -p "$out/profiles"
for corpus in build-fuzz/corpus/*; do
  t=$(basename "$corpus")
  [[ -x $out/bin/fuzz_$t ]] || continue
  rm -f "$out/profiles/$t".*
  LLVM_PROFILE_FILE="$root/$out/profiles/$t.%p.profraw" "$out/bin/fuzz_$t" -runs=0 "$corpus" >/dev/null 2>&1 || true
  llvm-profdata-14 merge -sparse "$out/profiles/$t".*.profraw -o "$out/profiles/$t.profdata"
  llvm-cov-14 export -format=text -skip-expansions "$out/bin/fuzz_$t" -instr-profile="$out/profiles/$t.profdata" > "$out/profiles/$t.json"
done
python3 - "$out/profiles" <<'EOF'
import json, os, re, subprocess, sys
# The functions that make up each target's reader (demangled-name patterns).
readers = {
    "pds_tab": [r"parse_pds_tab", r"LineCursor"], "plate": [r"parse_plate", r"LineCursor"], "icq": [r"parse_icq", r"LineCursor"],
    "tetgen": [r"parse_tetgen", r"LineCursor"],
    "mesh_obj": [r"check_obj", r"check_plain_text", r"load_mesh", r"read_assimp_format", r"run_isolated", r"unpack_mesh"],
    "mesh_ply": [r"parse_ply_header", r"walk_ply_body", r"check_ply_mesh", r"load_mesh", r"read_assimp_format", r"run_isolated"],
    "mesh_stl": [r"check_stl", r"check_plain_text", r"load_mesh", r"read_assimp_format", r"run_isolated"],
    "mesh_off": [r"check_off", r"check_plain_text", r"load_mesh", r"read_assimp_format", r"run_isolated"],
    "mesh_gltf": [r"check_gltf", r"GltfCheck", r"load_mesh", r"read_assimp_format", r"run_isolated"],
    "mesh_glb": [r"check_gltf", r"GltfCheck", r"load_mesh", r"read_assimp_format", r"run_isolated"],
    "field_ply": [r"load_ply_with_fields", r"parse_ply_header", r"walk_ply_body"],
    "point_cloud_pcd": [r"load_point_cloud", r"check_pcd_header", r"run_isolated"],
    "point_cloud_ply": [r"load_point_cloud", r"check_ply_points", r"parse_ply_header", r"walk_ply_body", r"run_isolated"],
    "scenario": [r"load_scenario", r"scenario_names", r"Reader::", r"scenarios_table", r"rl::\(anonymous namespace\)::parse"],
    "points_csv": [r"read_points_csv"], "paths_csv": [r"load_paths_csv"],
    "body_h5": [r"load_body_file", r"read_matrix", r"read_mesh", r"CachedField::load", r"check_tree", r"read_dataset", r"check_stored_size",
                r"H5File::.*attribute", r"CachedField::locate", r"CachedField::potential_acceleration"],
    "samples_h5": [r"read_sample_file", r"read_sample_info", r"validate_samples", r"read_into", r"checked_action_grid", r"read_dataset",
                   r"check_stored_size"],
    "policy_h5": [r"load_policy_file", r"checked_action_grid", r"read_dataset", r"check_stored_size", r"H5File::.*attribute"],
}
# Regions: the code regions (clang's unit of coverage: a block of statements, a branch arm) of the
# reader's functions that ran for some input; branches: each direction of each condition.
print("| target | reader functions | regions reached | branch directions reached |")
print("|---|---|---|---|")
for t in sorted(readers):
    path = os.path.join(sys.argv[1], t + ".json")
    if not os.path.exists(path):
        continue
    data = json.load(open(path))["data"][0]
    mangled = [f["name"] for f in data["functions"]]
    demangled = subprocess.run(["c++filt"], input="\n".join(mangled), capture_output=True, text=True).stdout.split("\n")
    regions_hit = regions_all = br_hit = br_all = 0
    names = set()
    for f, name in zip(data["functions"], demangled):
        if not any(re.search(p, name) for p in readers[t]):
            continue
        names.add(name)
        for r in f["regions"]:  # [line_start, col_start, line_end, col_end, count, file_id, expanded_file_id, kind]
            if r[7] == 0:
                regions_all += 1
                regions_hit += r[4] > 0
        for b in f.get("branches", []):  # [line_start, col_start, line_end, col_end, true_count, false_count, ...]
            br_all += 2
            br_hit += (b[4] > 0) + (b[5] > 0)
    if regions_all:
        print(f"| {t} | {len(names)} | {100 * regions_hit / regions_all:.0f} % of {regions_all} | "
              f"{(100 * br_hit / br_all if br_all else 0):.0f} % of {br_all} |")
EOF
