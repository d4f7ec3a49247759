#!/bin/sh
# The benchmark behind `make bench`: meshlift's rate-distortion curves (filters,
# level counts, a quality sweep, lossless) and the peer codecs on the same sequences
# in the same run, then the CSVs, plots and summary in bench/results/. See
# bench/README.md.
#
# usage: sh bench/run.sh [DATA [B]]
#   DATA  folder with cow/, samba/, horse-gallop/ (default ../shared/data)
#   B     build folder of `make all` (default build)
# environment:
#   BENCH_EXTRA="NAME=PATH ..."  more inputs: PATH a folder of OBJ frames, or
#                                NAME=FILE.pc2:TOPOLOGY.obj
#   BENCH_QUICK=1                a few points per curve and one repeat (a smoke test)
set -e
DATA=${1:-../shared/data}
B=${2:-build}
RES=bench/results
START=$(date +%s)
progress() { now=$(date +%s); printf '[bench %2d:%02d] %s\n' $(((now - START) / 60)) $(((now - START) % 60)) "$*"; }

# The inputs: NAME|PATH|TOPOLOGY, one a line.
INPUTS=""
missing=""
[ -f "$DATA/cow/cow.pc2" ] && [ -f "$DATA/cow/cow.obj" ] || missing="$missing cow"
[ -f "$DATA/samba/samba.pc2" ] && [ -f "$DATA/samba/samba.obj" ] || missing="$missing samba"
[ -f "$DATA/horse-gallop/0001.obj" ] || missing="$missing horse-gallop"
if [ -n "$missing" ]; then
  echo "bench: the shared sequences are not all in '$DATA' (missing:$missing)."
  echo "bench: give the folder as 'make bench DATA=/path/to/data', or name inputs in BENCH_EXTRA (see bench/README.md)."
else
  INPUTS="cow|$DATA/cow/cow.pc2|$DATA/cow/cow.obj
samba|$DATA/samba/samba.pc2|$DATA/samba/samba.obj
horse-gallop|$DATA/horse-gallop|"
fi
for e in $BENCH_EXTRA; do
  name=${e%%=*}; rest=${e#*=}
  case "$rest" in *:*) path=${rest%%:*}; topo=${rest#*:} ;; *) path=$rest; topo="" ;; esac
  if [ ! -e "$path" ]; then echo "bench: $path (from BENCH_EXTRA) does not exist"; exit 1; fi
  INPUTS="$INPUTS
$name|$path|$topo"
done
INPUTS=$(printf '%s\n' "$INPUTS" | sed '/^$/d')
if [ -z "$INPUTS" ]; then echo "bench: nothing to measure; exiting."; exit 0; fi

sh tools/setup-bench.sh
# Debian's python3 (the one with python3-matplotlib), whatever else is first in PATH
PY=/usr/bin/python3
progress "building the peer programs"
sh bench/peers/build.sh "$B"


if [ -n "$BENCH_QUICK" ]; then
  QUALITIES="10 50 80"; LEVEL_QUALITIES="20 60"; REPEAT=1; QUICK=--quick
else
  # KG from about 4% down to about 0.03% on the shared sequences
  QUALITIES="10 18 26 34 42 50 58 66 74 82"; LEVEL_QUALITIES="12 28 44 60 76 90"; REPEAT=3; QUICK=
fi
mkdir -p "$RES" "$B/bench/raw"
HEADER="sequence,codec,params,bytes,bpvf,kg_percent,rmse_over_diag,max_over_diag,enc_s,dec_s,enc_mvfps,dec_mvfps,memcpy_mvfps,enc_peak_bytes,dec_peak_bytes,enc_latency_frames,dec_latency_frames"

# mlbench writes its params (which hold "filter=4,2") unquoted: quote them, and add
# the quality, so the CSV parses and each row says what produced it.
ml() { # NAME IN TOPO Q|lossless ARGS...
  n=$1; in=$2; topo=$3; q=$4; shift 4
  if [ "$q" = lossless ]; then qa=--lossless; qs=""; else qa="--quality $q"; qs=" q=$q"; fi
  "$B/bench/mlbench" "$in" ${topo:+--topology "$topo"} $qa --csv --name "$n" "$@" |
    sed -E "s/^([^,]*),(meshlift[-a-z]*),([^,]*),([^,]*[^ ]) *,/\1,\2,\"\3,\4$qs\",/"
}

SEQS=""
printf '%s\n' "$INPUTS" > "$B/bench/raw/inputs.txt"
while IFS='|' read -r name in topo; do
  SEQS="$SEQS $name"
  raw="$B/bench/raw/$name.csv"
  echo "$HEADER" > "$raw"
  for f in 2,0 2,2 4,2 6,2; do
    progress "$name: meshlift filter $f, 4 levels, quality $QUALITIES"
    for q in $QUALITIES; do ml "$name" "$in" "$topo" $q --filter $f --levels 4 --repeat $REPEAT < /dev/null >> "$raw"; done
  done
  for l in 1 2 3 5 6 7; do
    progress "$name: meshlift filter 4,2, $l levels, quality $LEVEL_QUALITIES"
    for q in $LEVEL_QUALITIES; do ml "$name" "$in" "$topo" $q --filter 4,2 --levels $l --repeat $REPEAT < /dev/null >> "$raw"; done
  done
  progress "$name: meshlift lossless"
  ml "$name" "$in" "$topo" lossless --repeat $REPEAT < /dev/null >> "$raw"
  # the basis mode, and --mode auto (the CLI's default for files: both modes, the one
  # with fewer bits at equal error kept); quality 2 reaches KG 1% where the basis
  # mode is that efficient
  for m in basis auto; do
    progress "$name: meshlift --mode $m, quality 2 $QUALITIES"
    r=$REPEAT; [ $m = auto ] && r=1   # auto repeats what the basis and lifting rows time
    for q in 2 $QUALITIES; do ml "$name" "$in" "$topo" $q --mode $m --repeat $r < /dev/null >> "$raw"; done
  done
  # the vertices' order kept, the triangles' not (meshlift encode --reorder-triangles)
  progress "$name: meshlift --mode auto --reorder-triangles, quality 2 $QUALITIES"
  for q in 2 $QUALITIES; do ml "$name" "$in" "$topo" $q --mode auto --reorder-triangles --repeat 1 < /dev/null >> "$raw"; done
  for p in draco meshopt delta pca; do
    progress "$name: peer $p"
    "$B/bench/peers/${p}_peer" "$in" ${topo:+--topology "$topo"} --name "$name" --repeat $REPEAT $QUICK < /dev/null >> "$raw" \
      || echo "bench: WARNING: peer $p failed on $name; its rows are missing"
  done
  cp "$raw" "$RES/$name.csv"
done < "$B/bench/raw/inputs.txt"

STREAM=""
case "$INPUTS" in cow\|*)
  progress "streaming memory: meshlift encode/decode of cow at 100 and 10,000 frames"
  PY=$PY sh bench/streaming.sh "$B/meshlift" "$DATA/cow/cow.pc2" "$DATA/cow/cow.obj" "$RES/streaming.csv"
  STREAM="--streaming $RES/streaming.csv" ;;
esac

progress "looping playback: the held basis segment replayed (bench/replay.sh)"
sh bench/replay.sh "$B" "$B/bench/raw/inputs.txt" "$RES/replay.csv"

progress "another clip of a known mesh: the connectivity shared (bench/mesh_share.sh)"
sh bench/mesh_share.sh "$B" "$B/bench/raw/inputs.txt" "$RES/mesh.csv"

progress "summary and plots"
END=$(date +%s)
"$PY" bench/summarize.py --results "$RES" --seconds $((END - START)) --inputs "$B/bench/raw/inputs.txt" \
  --baselines "$DATA/../baselines/README.md" $STREAM --replay "$RES/replay.csv" --mesh "$RES/mesh.csv" $SEQS
progress "done: $RES/summary.md"
