#!/bin/sh
# glTF import -> encode -> decode to .glb -> re-import, on the glTF models of the
# shared data (Fox with its three clips, AnimatedMorphCube, MorphStressTest,
# SimpleMorph; each at its default sampling rate).
#
#   sh bench/gltf.sh [GLTF_DIR [BUILD]]     defaults: ../shared/data/gltf, build
#
# Per model and setting (lossless, --kg-error 0.3): frames, vertices, bpvf (every
# byte of the stream, the glTF chunks included), the chunks' bytes (gPRT + gATR +
# gMAT, with the base colour images), bpvf without them, KG error of the decoded
# stream against the baked frames (the bake written as a PC2: floats, exact), its
# largest vertex error (Euclidean) in grid steps (at most sqrt(3)/2 = 0.866 when
# lossless: every coordinate within half a step, i.e. exact on the grid), and
# the largest position error (over the bounding-box diagonal) of the exported .glb
# re-imported against the decoded stream.
set -e
DIR=${1:-../shared/data/gltf}
B=${2:-build}
ML=$B/meshlift
[ -x "$ML" ] || { echo "gltf.sh: $ML not built (make)" >&2; exit 2; }
[ -d "$DIR" ] || { echo "gltf.sh: no folder $DIR" >&2; exit 2; }
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT

printf '%-28s %-9s %6s %6s %9s %7s %9s %9s %9s %13s\n' model setting frames verts bpvf chunkB "geom bpvf" "KG %" "max/step" "reimport/diag"
row() {  # name file animation-option...
    name=$1; file=$2; shift 2
    "$ML" decode "$file" "$@" -o "$T/ref.pc2" --force >/dev/null
    for setting in lossless kg0.3; do
        if [ $setting = lossless ]; then opt=--lossless; else opt="--kg-error 0.3"; fi
        # shellcheck disable=SC2086
        "$ML" encode "$file" "$@" $opt -o "$T/s.mlf" --force > "$T/enc.txt"
        frames=$(sed -n 's/.*: \([0-9]*\) frames, \([0-9]*\) vertices, \([0-9]*\) bytes, \([0-9.]*\) bpvf/\1/p' "$T/enc.txt")
        verts=$(sed -n 's/.*: \([0-9]*\) frames, \([0-9]*\) vertices, \([0-9]*\) bytes, \([0-9.]*\) bpvf/\2/p' "$T/enc.txt")
        bpvf=$(sed -n 's/.*: \([0-9]*\) frames, \([0-9]*\) vertices, \([0-9]*\) bytes, \([0-9.]*\) bpvf/\4/p' "$T/enc.txt")
        bytes=$(sed -n 's/.*: \([0-9]*\) frames, \([0-9]*\) vertices, \([0-9]*\) bytes, \([0-9.]*\) bpvf/\3/p' "$T/enc.txt")
        "$ML" info "$T/s.mlf" > "$T/info.txt"
        chunks=$(awk '$1 ~ /^g(PRT|ATR|MAT)$/ { s += $7 } END { print s + 0 }' "$T/info.txt")
        step=$(sed -n 's/^grid step: //p' "$T/info.txt")
        geom=$(awk -v b="$bytes" -v c="$chunks" -v v="$verts" -v f="$frames" 'BEGIN { printf "%.4f", 8 * (b - c) / (v * f) }')
        "$ML" compare "$T/ref.pc2" "$T/s.mlf" > "$T/cmp.txt"
        kg=$(sed -n 's/^KG error: \([0-9.e+-]*\) %/\1/p' "$T/cmp.txt")
        maxstep=$(awk -v s="$step" '/^max error\/diag:/ { m = $3 } /^bounding box diagonal:/ { d = $4 } END { printf "%.3f", m * d / s }' "$T/cmp.txt")
        "$ML" decode "$T/s.mlf" -o "$T/s.glb" --force >/dev/null
        re=$("$ML" compare "$T/s.mlf" "$T/s.glb" | sed -n 's/^max error\/diag: //p')
        printf '%-28s %-9s %6s %6s %9s %7s %9s %9s %9s %13s\n' "$name" $setting "$frames" "$verts" "$bpvf" "$chunks" "$geom" "$kg" "$maxstep" "$re"
    done
}
row "Fox Survey" "$DIR/Fox/Fox.glb" --animation Survey
row "Fox Walk" "$DIR/Fox/Fox.glb" --animation Walk
row "Fox Run" "$DIR/Fox/Fox.glb" --animation Run
row "AnimatedMorphCube" "$DIR/AnimatedMorphCube/AnimatedMorphCube.gltf"
for a in Individuals TheWave Pulse; do
    row "MorphStressTest $a" "$DIR/MorphStressTest/MorphStressTest.gltf" --animation $a
done
row "SimpleMorph" "$DIR/SimpleMorph/SimpleMorph.gltf"
