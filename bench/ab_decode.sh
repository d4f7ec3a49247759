#!/bin/sh
# A/B decode speed: the library of the working tree against the library of another
# commit, in one process (bench/decbench.c built with -DDECBENCH_AB), on the same
# stream, checking both decode it to the same bytes.
#
#   bench/ab_decode.sh BASE_COMMIT STREAM.mlf [decbench options]
#
# Both libraries are built with the same compiler and flags (CC, default cc;
# CFLAGS, default -O2 -g: the Makefile's). The old one's symbols (every global
# symbol starts with ml_) are renamed old_ml_* with objcopy.
set -e
base=$1; shift
cc=${CC:-cc}
cflags=${CFLAGS:--O2 -g}
root=$(cd "$(dirname "$0")/.." && pwd)
work=${AB_WORK:-/tmp/ml_ab.$$}
mkdir -p "$work/old" "$work/new"
(cd "$root" && git archive "$base" lib) | tar -x -C "$work/old"
cp -r "$root/lib" "$work/new/"
for side in old new; do
  objs=
  for f in "$work/$side"/lib/src/*.c; do
    o="$work/$side/$(basename "$f" .c).o"
    $cc -std=c99 -I"$work/$side/lib/include" $cflags -c "$f" -o "$o"
    objs="$objs $o"
  done
  rm -f "$work/$side.a"
  ar rcs "$work/$side.a" $objs
done
nm -g --defined-only "$work/old.a" | awk 'NF==3 && $3 ~ /^ml_/ {print $3 " old_" $3}' | sort -u > "$work/syms"
objcopy --redefine-syms="$work/syms" "$work/old.a" "$work/old_renamed.a"
# undefined references inside the old archive are renamed by the same map
$cc -std=c99 -D_POSIX_C_SOURCE=200809L -I"$root/lib/include" $cflags -DDECBENCH_AB "$root/bench/decbench.c" \
    "$work/new.a" "$work/old_renamed.a" -lz -lm -o "$work/decbench_ab"
"$work/decbench_ab" "$@"
[ -n "$AB_WORK" ] || rm -rf "$work"
