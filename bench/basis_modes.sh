#!/bin/sh
# The basis mode against the lifting mode on the shared sequences: bpvf (every byte)
# and KG error of `meshlift encode --mode M` at KG targets and qualities.
# Usage: sh bench/basis_modes.sh DATA BUILD   (DATA: ../shared/data)
D=${1:-../shared/data}; B=${2:-build}; T=${TMPDIR:-/tmp}/basis_modes.$$
mkdir -p "$T"
printf "%-13s %-8s %-12s %9s %10s\n" sequence mode setting bpvf "KG %"
for seq in cow samba horse-gallop; do
  if [ "$seq" = horse-gallop ]; then IN="$D/horse-gallop"; TOPO=""; else IN="$D/$seq/$seq.pc2"; TOPO="--topology $D/$seq/$seq.obj"; fi
  for mode in basis lifting; do
    for set in "--kg-error 1" "--kg-error 0.3" "--kg-error 0.1" "--quality 30" "--quality 50" "--quality 70"; do
      "$B/meshlift" encode "$IN" $TOPO --mode $mode $set -o "$T/x.mlf" --force >/dev/null 2>&1 || { echo "$seq $mode $set: encode failed"; continue; }
      bpvf=$("$B/meshlift" info "$T/x.mlf" --json | sed -n 's/.*"bpvf": \([0-9.e+-]*\).*/\1/p')
      kg=$("$B/meshlift" compare "$IN" "$T/x.mlf" --json 2>/dev/null | sed -n 's/.*"kg_error_percent": \([0-9.e+-]*\).*/\1/p')
      printf "%-13s %-8s %-12s %9.4f %10.4f\n" "$seq" "$mode" "$set" "$bpvf" "$kg"
    done
  done
done
rm -rf "$T"
