#!/bin/sh
# Accuracy of the encoder's targets: for each sequence, --rate R (0.5 .. 16 bpvf),
# --kg-error E and --rmse E, streaming (one slope, settling) and --two-pass; prints the achieved
# value beside the target and the relative error, and the spread of bpvf across
# segments for streaming --rate. MODES (default "lifting basis auto") picks the
# coding modes (--mode): lifting streaming and two-pass; basis one pass (it meets a
# target per segment); auto as the CLI does by default (two passes for the lifting
# candidate's --kg-error/--rmse, one pass for --rate).
# Usage: [MODES="..."] sh bench/targets.sh DATA BUILD [OUT.csv]
set -u
DATA=$1; B=$2; OUT=${3:-/dev/stdout}
ML=$B/meshlift
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
[ -x "$ML" ] || { echo "targets: $ML not built" >&2; exit 1; }
MODES=${MODES:-lifting basis auto}
echo "sequence,codec_mode,mode,target,value,achieved,rel_error,bpvf,kg_percent,rmse_over_diag,segment_bpvf_min,segment_bpvf_max" > "$OUT"
inputs() {
  for s in cow samba horse-gallop; do
    case $s in
      horse-gallop) [ -d "$DATA/$s" ] && echo "$s|$DATA/$s|";;
      *) [ -f "$DATA/$s/$s.pc2" ] && echo "$s|$DATA/$s/$s.pc2|$DATA/$s/$s.obj";;
    esac
  done
  "$B/tools/mlgen" "$tmp/gen" --frames 120 >/dev/null 2>&1 && echo "generated-wave|$tmp/gen.pc2|$tmp/gen.obj"
}
inputs | while IFS='|' read -r name in topo; do
  top=""; [ -n "$topo" ] && top="--topology $topo"
  for cm in $MODES; do
  passes="stream two-pass"; [ "$cm" = lifting ] || passes="default"
  for mode in $passes; do
    tp="--one-pass"; [ $mode = two-pass ] && tp="--two-pass"; [ $mode = default ] && tp=""
    for spec in "rate 0.5" "rate 1" "rate 2" "rate 4" "rate 8" "rate 16" "kg-error 2" "kg-error 1" "kg-error 0.3" "kg-error 0.1" "rmse 0.001" "rmse 0.0003" "rmse 0.0001"; do
      set -- $spec
      if ! $ML encode "$in" $top -o "$tmp/s.mlf" --force --mode $cm --$1 $2 $tp >"$tmp/enc" 2>&1; then
        echo "$name,$cm,$mode,$1,$2,FAILED,,,,,," >> "$OUT"; continue
      fi
      $ML decode "$tmp/s.mlf" -o "$tmp/s.pc2" --force >/dev/null 2>&1
      bpvf=$(grep -o '[0-9.]* bpvf$' "$tmp/enc" | head -1 | cut -d' ' -f1)
      cmp=$($ML compare "$in" "$tmp/s.pc2")
      kg=$(echo "$cmp" | sed -n 's/^KG error: *\([0-9.e+-]*\).*/\1/p')
      rm_=$(echo "$cmp" | grep 'RMSE/diag' | grep -o '[0-9.e+-]*$' | head -1)
      case $1 in rate) got=$bpvf;; kg-error) got=$kg;; rmse) got=$rm_;; esac
      seg=$($ML info "$tmp/s.mlf" --json 2>/dev/null | python3 -c '
import json, sys
d = json.load(sys.stdin)
G = 1 << d["levels"]; K = d["segment_gops"] or 10**9; V = d["vertices"]; F = d["frames"]
gops = [c["bytes"] for c in d["chunks"] if c["type"] == "GOPD"]
rates = []
for s in range(0, len(gops), K):
    frames = min(F, (s + K) * G) - s * G
    rates.append(8.0 * sum(gops[s:s + K]) / (V * frames))
print("%.3f,%.3f" % (min(rates), max(rates)) if rates else ",")' 2>/dev/null || echo ",")
      rel=$(awk -v g="$got" -v t="$2" 'BEGIN{printf "%+.2f%%", 100*(g-t)/t}')
      echo "$name,$cm,$mode,$1,$2,$got,$rel,$bpvf,$kg,$rm_,$seg" >> "$OUT"
    done
  done
  done
done
