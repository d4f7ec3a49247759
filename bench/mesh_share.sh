#!/bin/sh
# Another clip of a mesh the player knows (ml_mesh): for each input, the CLI's
# default encode at KG 0.3% (--mode auto, triangles in the input's order) and
# --mode lifting at KG 0.3%, each decoded by build/bench/decbench --mesh: the
# connectivity made into an ml_mesh once, then whole decodes by fresh decoders
# given it alternated with decodes of their own, thread CPU time, medians of 11,
# every frame compared. Each input is encoded a second time with --mesh naming
# the first stream's connectivity (CONN method 2): the bytes such a clip takes
# (named_bytes), which decode to the same frames (checked by cmp of the PC2s).
#
#   sh bench/mesh_share.sh BUILD_DIR INPUTS_FILE OUT.csv
#
# INPUTS_FILE has NAME|INPUT|TOPOLOGY lines (bench/run.sh writes it).
set -u
B=$1; INPUTS=$2; OUT=$3
TMP=$(mktemp -d "${TMPDIR:-/tmp}/meshlift-mesh.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
echo "sequence,stream,bytes,named_bytes,mesh_bytes,create_ms,shared_mvfps,own_mvfps,ratio,peak_shared,peak_own" > "$OUT"
while IFS='|' read -r name in topo; do
  for kind in auto lifting; do
    s="$TMP/$name-$kind.mlf"
    if ! "$B/meshlift" encode "$in" ${topo:+--topology "$topo"} --kg-error 0.3 --mode $kind -o "$s" --force \
        > /dev/null 2>&1 < /dev/null; then
      echo "mesh_share: WARNING: encoding $name failed"; continue
    fi
    r=$("$B/bench/decbench" "$s" --reuse --mesh --repeat 11 2>&1 < /dev/null)
    bytes=$(stat -c %s "$s")
    named=""
    if "$B/meshlift" encode "$in" ${topo:+--topology "$topo"} --kg-error 0.3 --mode $kind --mesh "$s" \
          -o "$TMP/named.mlf" --force > /dev/null 2>&1 < /dev/null &&
       "$B/meshlift" decode "$s" -o "$TMP/own.pc2" --force > /dev/null 2>&1 < /dev/null &&
       "$B/meshlift" decode "$TMP/named.mlf" --mesh "$s" -o "$TMP/named.pc2" --force > /dev/null 2>&1 < /dev/null &&
       cmp -s "$TMP/own.pc2" "$TMP/named.pc2"; then
      named=$(stat -c %s "$TMP/named.mlf")
    else
      echo "mesh_share: WARNING: the named clip of $name ($kind) failed or decoded otherwise"
    fi
    # "mesh (ml_mesh_create, once): X ms, B bytes", "whole decode given the mesh:
    # median S M ..., peak P bytes;", "decoding its own connectivity: median O M,
    # peak Q bytes; with / without Rx ..."
    printf '%s\n' "$r" | awk -v n="$name" -v k="$kind" -v b="$bytes" -v nb="$named" '
      /^mesh [(]/ { x = $0; sub(/.*once[)]: /, "", x); split(x, f, " "); ms = f[1]; mb = f[3] }
      /^whole decode given/ { x = $0; sub(/.*median /, "", x); sub(/ M.*/, "", x); sh = x;
                              y = $0; sub(/.*peak /, "", y); sub(/ bytes.*/, "", y); ps = y }
      /^decoding its own/ { x = $0; sub(/.*median /, "", x); sub(/ M.*/, "", x); own = x;
                            y = $0; sub(/.*peak /, "", y); sub(/ bytes.*/, "", y); po = y;
                            z = $0; sub(/.*without /, "", z); sub(/x.*/, "", z); ratio = z }
      END { if (sh == "") { printf "%s,%s,%s,%s,,,,,,,\n", n, k, b, nb } else
            printf "%s,%s,%s,%s,%s,%s,%s,%s,%s,%s,%s\n", n, k, b, nb, mb, ms, sh, own, ratio, ps, po }' >> "$OUT"
  done
done < "$INPUTS"
