#!/bin/sh
# Peak memory of the streaming CLI: `meshlift encode` and `meshlift decode` of cow
# played back and forth to ~100 and ~10,000 frames, each under GNU time (-v: maximum
# resident set size). Memory must not grow with the frame count.
# usage: streaming.sh MESHLIFT COW.pc2 COW.obj OUT.csv
set -e
ML=$1; PC2=$2; OBJ=$3; OUT=$4
TMP=$(mktemp -d "${TMPDIR:-/tmp}/meshlift-stream.XXXXXX")
trap 'rm -rf "$TMP"' EXIT INT TERM
here=$(dirname "$0")
echo "frames,step,seconds,peak_rss_kib,input_bytes,output_bytes" > "$OUT"
rss() { sed -n 's/.*Maximum resident set size (kbytes): //p' "$1"; }
secs() { sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$1" | awk -F: '{ s = 0; for (i = 1; i <= NF; i++) s = s * 60 + $i; print s }'; }
for n in 100 10000; do
  "${PY:-python3}" "$here/pingpong.py" "$PC2" $n "$TMP/long.pc2"
  /usr/bin/time -v "$ML" encode "$TMP/long.pc2" --topology "$OBJ" -o "$TMP/long.mlf" --mode lifting --force 2> "$TMP/enc.txt" >/dev/null \
    || { cat "$TMP/enc.txt"; exit 1; }
  echo "$n,encode,$(secs "$TMP/enc.txt"),$(rss "$TMP/enc.txt"),$(stat -c %s "$TMP/long.pc2"),$(stat -c %s "$TMP/long.mlf")" >> "$OUT"
  /usr/bin/time -v "$ML" decode "$TMP/long.mlf" -o "$TMP/out.pc2" --force 2> "$TMP/dec.txt" >/dev/null \
    || { cat "$TMP/dec.txt"; exit 1; }
  echo "$n,decode,$(secs "$TMP/dec.txt"),$(rss "$TMP/dec.txt"),$(stat -c %s "$TMP/long.mlf"),$(stat -c %s "$TMP/out.pc2")" >> "$OUT"
  echo "  streaming: $n frames done ($(tail -2 "$OUT" | cut -d, -f2,4 | tr '\n' ' ')KiB)"
  rm -f "$TMP/long.pc2" "$TMP/long.mlf" "$TMP/out.pc2"
done
