#!/bin/sh
# Demo: generates a synthetic animation, encodes it at a few quality settings and
# losslessly, decodes each stream, and prints the size, bits per vertex per frame
# and KG error of every setting.
#
#   sh tools/demo.sh BUILD_DIR        (uses BUILD_DIR/meshlift and BUILD_DIR/tools/mlgen)
#
# Exits nonzero on any failure.

if [ $# -ne 1 ]; then
    echo "usage: sh tools/demo.sh BUILD_DIR" >&2
    exit 2
fi
ML=$1/meshlift
GEN=$1/tools/mlgen
for tool in "$ML" "$GEN"; do
    if [ ! -x "$tool" ]; then
        echo "demo: $tool not found (run make first)" >&2
        exit 1
    fi
done

T=$(mktemp -d 2>/dev/null) || { T=${TMPDIR:-/tmp}/meshlift_demo.$$; mkdir "$T" || exit 1; }
trap 'rm -rf "$T"' EXIT
trap 'exit 130' INT TERM

FRAMES=128
GRID=64
fail() {
    echo "demo: $*" >&2
    exit 1
}

"$GEN" "$T/wave" --frames $FRAMES --grid $GRID --kind wave >/dev/null || fail "mlgen failed"
# The number of points is in the PC2 header; the raw size is 32 + 12 * V * T bytes.
RAW=$(wc -c <"$T/wave.pc2" | tr -d ' ')
VERTICES=$(((RAW - 32) / (12 * FRAMES)))
echo "meshlift demo: $FRAMES frames of a $VERTICES-vertex wave torus ($RAW bytes as float32 .pc2)"
echo
printf '%-12s %10s %8s %14s  %s\n' setting bytes bpvf "KG error (%)" "mode (--mode auto keeps the one with fewer bits at equal error)"

for setting in "quality 30" "quality 60" "quality 90" lossless; do
    name=$(echo "$setting" | tr ' ' '_')
    # $setting is deliberately split into a flag and its value.
    # shellcheck disable=SC2086
    "$ML" encode "$T/wave.pc2" --topology "$T/wave.obj" --$setting -o "$T/$name.mlf" >"$T/$name.enc" ||
        fail "encode ($setting) failed"
    mode=$("$ML" info "$T/$name.mlf" | sed -n 's/^mode: //p')
    "$ML" decode "$T/$name.mlf" -o "$T/$name.pc2" >/dev/null || fail "decode ($setting) failed"
    "$ML" compare "$T/wave.pc2" "$T/$name.pc2" >"$T/$name.txt" || fail "compare ($setting) failed"
    kg=$(sed -n 's/^KG error: *\([^ ]*\).*/\1/p' "$T/$name.txt")
    [ -n "$kg" ] || fail "no KG error in the compare output ($setting)"
    bytes=$(wc -c <"$T/$name.mlf" | tr -d ' ')
    bpvf=$(awk -v b="$bytes" -v v="$VERTICES" -v t="$FRAMES" 'BEGIN { printf "%.3f", 8 * b / (v * t) }')
    printf '%-12s %10s %8s %14s  %s\n' "$setting" "$bytes" "$bpvf" "$kg" "$mode"
done
