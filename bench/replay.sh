#!/bin/sh
# Looping playback of a basis clip (ml_decoder_seek_frame): for each input, the
# CLI's default encode at KG 0.3% (triangles in the input's order) and the same
# with --reorder-triangles, each decoded by build/bench/decbench --replay: whole
# decodes by fresh decoders alternated with replays of the segment the decoder
# holds after the end, thread CPU time, medians of 11.
#
#   sh bench/replay.sh BUILD_DIR INPUTS_FILE OUT.csv
#
# INPUTS_FILE has NAME|INPUT|TOPOLOGY lines (bench/run.sh writes it). A stream the
# CLI codes in the lifting mode has nothing to replay: its row says so.
set -u
B=$1; INPUTS=$2; OUT=$3
TMP=$(mktemp -d "${TMPDIR:-/tmp}/meshlift-replay.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
echo "sequence,stream,bytes,frames_replayed,replay_mvfps,decode_mvfps,ratio" > "$OUT"
while IFS='|' read -r name in topo; do
  for kind in default reorder-triangles; do
    extra=""; [ $kind = reorder-triangles ] && extra=--reorder-triangles
    s="$TMP/$name-$kind.mlf"
    if ! "$B/meshlift" encode "$in" ${topo:+--topology "$topo"} --kg-error 0.3 $extra -o "$s" --force \
        > /dev/null 2>&1 < /dev/null; then
      echo "replay: WARNING: encoding $name failed"; continue
    fi
    r=$("$B/bench/decbench" "$s" --reuse --replay --repeat 11 2>&1 < /dev/null)
    bytes=$(stat -c %s "$s")
    case "$r" in
      replay*)
        # "replay of the held frames (A..B, R runs): median X M ...;" then
        # "whole decode by a fresh decoder: median Y M; replay / decode Zx"
        printf '%s\n' "$r" | awk -v n="$name" -v k="$kind" -v b="$bytes" '
          /^replay of/ { x = $0; sub(/^[^(]*[(]/, "", x); split(x, f, "[.][.]|,");
                         frames = f[2] - f[1] + 1; sub(/.*median /, ""); sub(/ M.*/, ""); rep = $0 }
          /^whole decode/ { x = $0; sub(/.*median /, "", x); sub(/ M.*/, "", x); dec = x;
                            y = $0; sub(/.*replay \/ decode /, "", y); sub(/x.*/, "", y); ratio = y }
          END { printf "%s,%s,%s,%d,%s,%s,%s\n", n, k, b, frames, rep, dec, ratio }' >> "$OUT" ;;
      *) echo "$name,$kind,$bytes,0,,," >> "$OUT" ;;
    esac
  done
done < "$INPUTS"
