#!/bin/sh
# The mixed mode against the single modes at equal KG error: for cow, samba and
# horse-gallop at KG 1%, 0.3% and 0.1%, the bpvf (every byte counted) and the KG
# error (meshlift compare) of --mode lifting, --mode basis (each meeting the target
# as the CLI does by default: two passes) and --mode mixed (a search over quality),
# and each mixed stream's segment kinds (meshlift info). Also a generated clip of two
# characters (mlgen --walk: a shared wave, then every vertex's own random walk),
# where the segments choose differently. SEQS picks the sequences (default all).
# Usage: [SEQS="cow samba horse-gallop two-character"] sh bench/mixed_modes.sh DATA BUILD [OUT.csv]
set -u
DATA=$1; B=$2; OUT=${3:-/dev/stdout}
ML=$B/meshlift
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
[ -x "$ML" ] || { echo "mixed_modes: $ML not built" >&2; exit 1; }
echo "sequence,kg_target,mode,bpvf,kg_percent,segments" > "$OUT"
for s in ${SEQS:-cow samba horse-gallop two-character}; do
  case $s in
    horse-gallop) in=$DATA/$s; top="";;
    two-character) "$B/tools/mlgen" "$tmp/two" --frames 512 --grid 32 --walk 0.03 >/dev/null || exit 1
                   in=$tmp/two.pc2; top="--topology $tmp/two.obj";;
    *) in=$DATA/$s/$s.pc2; top="--topology $DATA/$s/$s.obj";;
  esac
  for kg in 1 0.3 0.1; do
    for mode in lifting basis mixed; do
      if ! $ML encode "$in" $top -o "$tmp/s.mlf" --force --mode $mode --kg-error $kg >"$tmp/enc" 2>&1; then
        echo "$s,$kg,$mode,FAILED,," >> "$OUT"; continue
      fi
      bpvf=$(grep -o '[0-9.]* bpvf$' "$tmp/enc" | head -1 | cut -d' ' -f1)
      got=$($ML compare "$in" "$tmp/s.mlf" | sed -n 's/^KG error: *\([0-9.e+-]*\).*/\1/p')
      segs=$($ML info "$tmp/s.mlf" | sed -n 's/^segment [0-9]*: \([a-z]\).*/\1/p' | tr -d '\n')
      echo "$s,$kg,$mode,$bpvf,$got,$segs" >> "$OUT"
    done
  done
done
