#!/bin/sh
# Connectivity bits per vertex, meshlift's CONN against Draco's edgebreaker, on the
# shared sequences' meshes, the glTF models and generated meshes.
#
#   sh bench/conn_bench/run.sh [DATA] [B]      (DATA: ../shared/data, B: build)
#
# Builds the two programs, writes the generated meshes and the glTF primitives as
# OBJ into B/bench/conn_bench/meshes, and prints a markdown table (also written to
# B/bench/conn_bench/table.md).
set -e
DATA=${1:-../shared/data}
B=${2:-build}
O="$B/bench/conn_bench"
sh bench/conn_bench/build.sh "$B"
M="$O/meshes"
mkdir -p "$M"
"$O/conn_size" --gen "$M" >/dev/null
for g in Fox/Fox.glb AnimatedMorphCube/AnimatedMorphCube.gltf MorphStressTest/MorphStressTest.gltf \
         SimpleMorph/SimpleMorph.gltf; do
  if [ -f "$DATA/gltf/$g" ]; then
    python3 bench/conn_bench/gltf_to_obj.py "$DATA/gltf/$g" "$M/gltf_$(basename "$(dirname "$g")")" >/dev/null
  fi
done
set --
for f in "$DATA/cow/cow.obj" "$DATA/samba/samba.obj" "$DATA/horse-gallop/0001.obj"; do
  [ -f "$f" ] && set -- "$@" "$f"
done
set -- "$@" "$M"/gltf_*.obj "$M"/gen_*.obj
"$O/conn_size" "$@" > "$O/meshlift.tsv"
"$O/draco_conn" "$@" > "$O/draco.tsv"
python3 - "$O/meshlift.tsv" "$O/draco.tsv" <<'PY' | tee "$O/table.md"
import sys
ml = [l.rstrip("\n").split("\t") for l in open(sys.argv[1])][1:]
dr = {}
for l in open(sys.argv[2]):
    f = l.rstrip("\n").split("\t")
    dr[(f[0], f[1])] = float(f[5])
print("| mesh | V | T | meshlift method | meshlift connectivity | permutation (default mode) | Draco edgebreaker, valence (speed 0) | Draco, standard (speed 5) | triangle list (method 0) | components / dummy vertices / splits / merges |")
print("|---|---|---|---|---|---|---|---|---|---|")
for r in ml:
    name = r[0].split("/")[-1]
    if "horse" in r[0]: name = "horse-gallop/" + name
    print("| %s | %s | %s | %s | **%.3f** | %.3f | %.3f | %.3f | %.3f | %s / %s / %s / %s |" % (
        name, r[1], r[2], r[3], float(r[5]), float(r[7]), dr[(r[0], "draco-speed0")],
        dr[(r[0], "draco-speed5")], float(r[8]), r[9], r[10], r[11], r[12]))
print("\nbits per vertex; meshlift: the whole CONN payload of a --reorder stream; permutation: what the default stream adds to restore the input order")
PY
