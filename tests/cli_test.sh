#!/bin/sh
# End-to-end tests of the meshlift command-line tool on generated animations.
#
#   sh tests/cli_test.sh MESHLIFT MLGEN
#
# Prints one line per test ("ok - ..." or "FAIL - ...") and finally
# "N passed, M failed"; exits nonzero if any test failed. POSIX sh only.

if [ $# -ne 2 ]; then
    echo "usage: sh tests/cli_test.sh MESHLIFT MLGEN" >&2
    exit 2
fi
ML=$1
GEN=$2
for tool in "$ML" "$GEN"; do
    if [ ! -x "$tool" ]; then
        echo "cli_test: $tool is not an executable" >&2
        exit 2
    fi
done

T=$(mktemp -d 2>/dev/null) || { T=${TMPDIR:-/tmp}/meshlift_cli_test.$$; mkdir "$T" || exit 2; }
trap 'rm -rf "$T"' EXIT
trap 'exit 130' INT TERM

pass=0
fail=0

ok() {
    pass=$((pass + 1))
    echo "ok - $1"
}

bad() {
    fail=$((fail + 1))
    echo "FAIL - $1"
    if [ -n "$2" ]; then
        printf '    %s\n' "$2"
    fi
}

# run CMD...: runs a command, keeping its stdout, stderr and exit status.
run() {
    "$@" >"$T/out" 2>"$T/err"
    rc=$?
}

errtext() {
    head -c 400 "$T/err" | tr '\n' ' '
}

# expect_rc STATUS NAME CMD...: the command must exit with STATUS.
expect_rc() {
    want=$1
    name=$2
    shift 2
    run "$@"
    if [ "$rc" -eq "$want" ]; then
        ok "$name"
    else
        bad "$name" "exit status $rc, expected $want: $(errtext)"
    fi
}

# expect_error NAME TEXT CMD...: exit status 1 and TEXT (e.g. the file name) in stderr.
expect_error() {
    name=$1
    text=$2
    shift 2
    run "$@"
    if [ "$rc" -ne 1 ]; then
        bad "$name" "exit status $rc, expected 1: $(errtext)"
    elif ! grep -F -- "$text" "$T/err" >/dev/null; then
        bad "$name" "message does not mention '$text': $(errtext)"
    else
        ok "$name"
    fi
}

# check NAME CMD...: the command must succeed (its output is not kept).
check() {
    name=$1
    shift
    if "$@" >/dev/null 2>&1; then ok "$name"; else bad "$name"; fi
}

# kg FILE: the number on the "KG error:" line of a compare output.
kg() {
    sed -n 's/^KG error: *\([^ ]*\).*/\1/p' "$1"
}

# less A B: true if the number A is smaller than B.
less() {
    awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 < b + 0) }'
}

# no_leftovers DIR: no hidden temporary outputs remain in DIR.
no_leftovers() {
    ! ls -A "$1" | grep '\.tmp-' >/dev/null
}

S=$T/sample      # wave animation, also as an OBJ folder
F=$T/frames
# Small enough to run quickly under the sanitizers, long enough for several GOPs.
if ! "$GEN" "$S" --frames 40 --grid 20 --obj-folder "$F" >/dev/null 2>"$T/err"; then
    echo "cli_test: $GEN failed: $(errtext)" >&2
    exit 1
fi

# ---------------------------------------------------------------- help, version
expect_rc 0 "top-level --help" "$ML" --help
expect_rc 0 "top-level -h" "$ML" -h
for c in encode decode info compare; do
    expect_rc 0 "$c --help" "$ML" $c --help
done
run "$ML" --version
if [ "$rc" -eq 0 ] && grep '^meshlift [0-9][0-9]*\.[0-9][0-9]*\.[0-9][0-9]*$' "$T/out" >/dev/null; then
    ok "--version prints the library version"
else
    bad "--version prints the library version" "$(cat "$T/out")"
fi
expect_rc 2 "no command is a usage error" "$ML"
expect_rc 2 "unknown command is a usage error" "$ML" frobnicate

# ---------------------------------------------------------------- encode
run "$ML" encode "$F" -o "$T/folder.mlf"
if [ "$rc" -eq 0 ] && grep 'bpvf' "$T/out" >/dev/null && [ -s "$T/folder.mlf" ]; then
    ok "encode an OBJ folder"
else
    bad "encode an OBJ folder" "$(errtext)"
fi
expect_rc 0 "encode a .pc2 with --topology" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/pc2.mlf"
# The folder's names are frame_0 ... frame_39 without padding: equal streams mean
# the folder was read in numeric order and OBJ parsing kept every float exactly.
check "OBJ folder and .pc2 give the same stream" cmp "$T/folder.mlf" "$T/pc2.mlf"
# A folder holding a point cache beside the OBJ of its faces (the way such caches
# are shipped) is read as that pair, not as a one-frame OBJ folder.
mkdir "$T/cache_folder" && cp "$S.pc2" "$S.obj" "$T/cache_folder/"
expect_rc 0 "encode a folder of one .pc2 and its .obj" "$ML" encode "$T/cache_folder" -o "$T/cache_folder.mlf"
check "a .pc2 + .obj folder gives the .pc2's stream" cmp "$T/cache_folder.mlf" "$T/pc2.mlf"
cp "$S.obj" "$T/cache_folder/second.obj"
expect_error "a .pc2 beside two .obj files is refused as ambiguous" "1 .pc2 point cache and 2 .obj files" \
    "$ML" encode "$T/cache_folder" -o "$T/cache_folder2.mlf"
expect_rc 0 "a .pc2 folder with --topology names the faces" "$ML" encode "$T/cache_folder" \
    --topology "$S.obj" -o "$T/cache_folder3.mlf"
run "$ML" encode "$S.obj" -o "$T/single.mlf"
if [ "$rc" -eq 0 ] && grep '^[^ ]*: 1 frames' "$T/out" >/dev/null; then
    ok "encode a single .obj as one frame"
else
    bad "encode a single .obj as one frame" "$(errtext) $(cat "$T/out")"
fi
expect_rc 0 "encode with every option" "$ML" encode "$F" -o "$T/opts.mlf" --quality 50 \
    --mode lifting --filter 2,2 --levels 3 --segment 2 --bits 14 --fps 29.97
run "$ML" info "$T/opts.mlf"
if grep '^fps: 2997/100' "$T/out" >/dev/null && grep '^levels: 3$' "$T/out" >/dev/null &&
   grep '^filter: 2,2$' "$T/out" >/dev/null && grep '^grid bits: 14$' "$T/out" >/dev/null &&
   grep '^segment GOPs: 2$' "$T/out" >/dev/null; then
    ok "encode options reach the stream header"
else
    bad "encode options reach the stream header" "$(cat "$T/out" | tr '\n' ' ')"
fi
expect_rc 0 "encode with --bounds auto" "$ML" encode "$S.pc2" --topology "$S.obj" --bounds auto -o "$T/bounds.mlf"

# ---------------------------------------------------------------- decode
expect_rc 0 "decode to an OBJ folder" "$ML" decode "$T/folder.mlf" -o "$T/dec_folder"
n=$(ls "$T/dec_folder" 2>/dev/null | grep -c '^frame_[0-9]*\.obj$')
if [ "$n" -eq 40 ]; then ok "decoded folder has 40 frames"; else bad "decoded folder has 40 frames" "found $n"; fi
expect_rc 0 "decode to a .pc2" "$ML" decode "$T/folder.mlf" -o "$T/dec.pc2"
size=$(wc -c <"$T/dec.pc2" | tr -d ' ')
if [ "$size" -eq $((32 + 40 * 400 * 12)) ]; then
    ok "decoded .pc2 has the expected size"
else
    bad "decoded .pc2 has the expected size" "$size bytes"
fi
cat "$T/folder.mlf" | "$ML" decode - -o "$T/stdin.pc2" >/dev/null 2>"$T/err"
if [ $? -eq 0 ] && cmp "$T/dec.pc2" "$T/stdin.pc2" >/dev/null 2>&1; then
    ok "decode from standard input through a pipe"
else
    bad "decode from standard input through a pipe" "$(errtext)"
fi
run "$ML" compare "$T/dec_folder" "$T/dec.pc2"
if [ "$rc" -eq 0 ] && [ "$(kg "$T/out")" = "0.000000" ]; then
    ok "folder and .pc2 decodes are identical"
else
    bad "folder and .pc2 decodes are identical" "$(errtext) $(kg "$T/out")"
fi
"$ML" encode "$S.pc2" --topology "$S.obj" -o - 2>/dev/null | "$ML" decode - -o "$T/piped.pc2" >/dev/null 2>"$T/err"
if [ $? -eq 0 ] && cmp "$T/dec.pc2" "$T/piped.pc2" >/dev/null 2>&1; then
    ok "encode to standard output piped into decode"
else
    bad "encode to standard output piped into decode" "$(errtext)"
fi
check "decode leaves no temporary files" no_leftovers "$T"

# ---------------------------------------------------------------- info
run "$ML" info "$T/folder.mlf"
if [ "$rc" -eq 0 ] && grep '^format version: ' "$T/out" >/dev/null &&
   grep '^vertices: 400$' "$T/out" >/dev/null && grep '^frames: 40' "$T/out" >/dev/null &&
   grep -E 'GOPD|BSEG' "$T/out" >/dev/null && grep '^bpvf: ' "$T/out" >/dev/null; then
    ok "info shows the header, chunks and bpvf"
else
    bad "info shows the header, chunks and bpvf" "$(errtext)"
fi
run "$ML" info "$T/folder.mlf" --json
missing=
for key in format_version vertices triangles fps frames filter levels segment_gops \
           grid_bits grid_origin grid_step chunks gop_bytes total_bytes bpvf decoder_peak_bytes; do
    grep "\"$key\":" "$T/out" >/dev/null || missing="$missing $key"
done
if [ "$rc" -eq 0 ] && [ -z "$missing" ]; then
    ok "info --json has the expected keys"
else
    bad "info --json has the expected keys" "missing:$missing $(errtext)"
fi
if command -v python3 >/dev/null 2>&1; then
    check "info --json is valid JSON" python3 -c 'import json,sys; json.load(open(sys.argv[1]))' "$T/out"
    # the decoder's peak memory: more than one frame (400 vertices), less than the
    # whole animation's 40 frames and a megabyte of state
    check "info reports the decoder's peak memory" python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
p = d["decoder_peak_bytes"]
sys.exit(0 if 400 * 12 < p < 40 * 400 * 12 + (1 << 20) else 1)' "$T/out"
    run "$ML" compare "$S.pc2" "$T/dec.pc2" --json
    check "compare --json is valid JSON" python3 -c 'import json,sys; json.load(open(sys.argv[1]))' "$T/out"
fi
cat "$T/folder.mlf" | "$ML" info - >"$T/out" 2>"$T/err"
if [ $? -eq 0 ] && grep '^file: <stdin>' "$T/out" >/dev/null; then
    ok "info reads standard input"
else
    bad "info reads standard input" "$(errtext)"
fi

# ---------------------------------------------------------------- connectivity
run "$ML" info "$T/pc2.mlf"
if [ "$rc" -eq 0 ] && grep '^connectivity: valence coding' "$T/out" >/dev/null &&
   grep '^permutation: [0-9]* bytes' "$T/out" >/dev/null; then
    ok "info reports the valence-coded connectivity and its permutation"
else
    bad "info reports the valence-coded connectivity and its permutation" "$(errtext)"
fi
"$ML" decode "$T/pc2.mlf" -o "$T/dec_conn" >/dev/null 2>&1
if grep '^f' "$S.obj" >"$T/faces_in" && grep '^f' "$T/dec_conn/$(ls "$T/dec_conn" | head -n 1)" >"$T/faces_out" &&
   cmp -s "$T/faces_in" "$T/faces_out"; then
    ok "decoded faces are the input's, in its order"
else
    bad "decoded faces are the input's, in its order"
fi
run "$ML" encode "$S.pc2" --topology "$S.obj" --reorder -o "$T/reorder.mlf"
expect_ok_reorder=$rc
run "$ML" info "$T/reorder.mlf" --json
if [ "$expect_ok_reorder" -eq 0 ] && [ "$rc" -eq 0 ] && grep '"traversal_order": true' "$T/out" >/dev/null &&
   grep '"permutation": false' "$T/out" >/dev/null &&
   [ "$(wc -c <"$T/reorder.mlf")" -lt "$(wc -c <"$T/pc2.mlf")" ]; then
    ok "encode --reorder drops the permutation"
else
    bad "encode --reorder drops the permutation" "$(errtext)"
fi
# --reorder-triangles: the vertices as given (the same frames as the default
# stream's), the input's triangles in the coder's order (the same faces, each with
# its orientation, from any first corner), the permutation's vertex part only
awk '/^f/ { f[n++] = $0; next } { print } END { for (i = 0; i < n; i++) print f[(i * 7919) % n] }' "$S.obj" > "$T/scattered_t.obj"
run "$ML" encode "$S.pc2" --topology "$T/scattered_t.obj" -o "$T/scat_full.mlf"
run "$ML" encode "$S.pc2" --topology "$T/scattered_t.obj" --reorder-triangles -o "$T/scat_tri.mlf"
expect_ok_tri=$rc
run "$ML" info "$T/scat_tri.mlf" --json
canon_faces() { # the faces of an OBJ, each from its smallest index, sorted
    awk '/^f/ { n = NF - 1; m = 2; for (i = 3; i <= NF; i++) if ($i + 0 < $m + 0) m = i;
                s = "f"; for (k = 0; k < n; k++) s = s " " $(2 + (m - 2 + k) % n); print s }' "$1" | sort
}
rm -rf "$T/dec_full" "$T/dec_tri"
"$ML" decode "$T/scat_full.mlf" -o "$T/dec_full" >/dev/null 2>&1
"$ML" decode "$T/scat_tri.mlf" -o "$T/dec_tri" >/dev/null 2>&1
first_full="$T/dec_full/$(ls "$T/dec_full" | head -n 1)"; first_tri="$T/dec_tri/$(ls "$T/dec_tri" | head -n 1)"
if [ "$expect_ok_tri" -eq 0 ] && [ "$rc" -eq 0 ] && grep '"triangles_reordered": true' "$T/out" >/dev/null &&
   grep '"traversal_order": false' "$T/out" >/dev/null && grep '"permutation": true' "$T/out" >/dev/null &&
   grep '"format_version": 8' "$T/out" >/dev/null &&
   [ "$(wc -c <"$T/scat_tri.mlf")" -lt "$(wc -c <"$T/scat_full.mlf")" ]; then
    ok "encode --reorder-triangles codes the permutation's vertex part only (format version 8)"
else
    bad "encode --reorder-triangles codes the permutation's vertex part only (format version 8)" "$(cat "$T/out" | tr '\n' ' ') $(errtext)"
fi
grep '^v' "$first_full" > "$T/v_full"; grep '^v' "$first_tri" > "$T/v_tri"
grep '^f' "$first_tri" > "$T/f_tri"; grep '^f' "$T/scattered_t.obj" > "$T/f_in"
canon_faces "$T/scattered_t.obj" > "$T/cf_in"; canon_faces "$first_tri" > "$T/cf_tri"
if [ -s "$T/v_full" ] && cmp -s "$T/v_full" "$T/v_tri" && [ -s "$T/cf_in" ] && cmp -s "$T/cf_in" "$T/cf_tri" &&
   ! cmp -s "$T/f_in" "$T/f_tri"; then
    ok "a --reorder-triangles stream decodes to the input's vertices and faces, the faces in another order"
else
    bad "a --reorder-triangles stream decodes to the input's vertices and faces, the faces in another order"
fi
expect_rc 2 "--reorder with --reorder-triangles is a usage error" "$ML" encode "$S.pc2" --topology "$S.obj" --reorder --reorder-triangles -o "$T/never.mlf"
# the sample's faces in a scattered order: the permutation then takes a good part of
# the stream, and encode says so (and what --reorder saves); --mode auto with
# --reorder measures each mode's error against the input vertex by vertex through
# the coder's vertex order, so it meets the target (it once compared the reordered
# vertices with the input's and measured over 100%)
awk '/^f/ { f[n++] = $0; next } { print } END { for (i = 0; i < n; i++) print f[(i * 7919) % n] }' "$S.obj" > "$T/scattered.obj"
run "$ML" encode "$S.pc2" --topology "$T/scattered.obj" --kg-error 0.5 -o "$T/scattered.mlf"
if [ "$rc" -eq 0 ] && grep 'note: [0-9]*% of the stream ([0-9]* bytes) is the permutation' "$T/err" >/dev/null; then
    ok "encode notes what the input order costs"
else
    bad "encode notes what the input order costs" "$(errtext)"
fi
run "$ML" encode "$S.pc2" --topology "$T/scattered.obj" --kg-error 0.5 --reorder -o "$T/scattered_r.mlf"
kg_auto=$(sed -n 's/.*kept [a-z]* (lifting [0-9.]* bpvf at KG \([0-9.]*\)%.*/\1/p' "$T/out")
if [ "$rc" -eq 0 ] && ! grep 'is the permutation' "$T/err" >/dev/null && [ -n "$kg_auto" ] &&
   awk -v k="$kg_auto" 'BEGIN { exit !(k > 0.4 && k < 0.6) }' &&
   [ "$(wc -c <"$T/scattered_r.mlf")" -lt "$(wc -c <"$T/scattered.mlf")" ]; then
    ok "--mode auto --reorder measures the error in the input's vertex order ($kg_auto%)"
else
    bad "--mode auto --reorder measures the error in the input's vertex order (${kg_auto:-?}%)" "$(cat "$T/out" | tr '\n' ' ') $(errtext)"
fi
# compare maps a reordered stream's vertices back through the other side's faces
run "$ML" encode "$F" --kg-error 0.5 --reorder --mode lifting -o "$T/folder_r.mlf"
run "$ML" compare "$F" "$T/folder_r.mlf"
kg_cmp=$(sed -n 's/^KG error: \([0-9.]*\) %/\1/p' "$T/out")
if [ "$rc" -eq 0 ] && [ -n "$kg_cmp" ] && awk -v k="$kg_cmp" 'BEGIN { exit !(k > 0.4 && k < 0.6) }'; then
    ok "compare measures a --reorder stream in the input's vertex order ($kg_cmp%)"
else
    bad "compare measures a --reorder stream in the input's vertex order (${kg_cmp:-?}%)" "$(cat "$T/out" | tr '\n' ' ') $(errtext)"
fi
run "$ML" compare "$S.pc2" "$T/folder_r.mlf"
if [ "$rc" -ne 0 ] && grep "coder's vertex order" "$T/err" >/dev/null; then
    ok "compare of a --reorder stream with a .pc2 (no faces) says why it cannot"
else
    bad "compare of a --reorder stream with a .pc2 (no faces) says why it cannot" "$(errtext)"
fi
run "$ML" compare "$S.pc2" "$T/folder_r.mlf" --topology "$S.obj"
kg_top=$(sed -n 's/^KG error: \([0-9.]*\) %/\1/p' "$T/out")
if [ "$rc" -eq 0 ] && [ "$kg_top" = "$kg_cmp" ]; then
    ok "compare of a --reorder stream with a .pc2 and --topology ($kg_top%)"
else
    bad "compare of a --reorder stream with a .pc2 and --topology (${kg_top:-?}%, from the folder ${kg_cmp:-?}%)" "$(errtext)"
fi
expect_rc 2 "compare --topology without a .pc2 side is a usage error" "$ML" compare "$F" "$T/folder_r.mlf" --topology "$S.obj"

# ---------------------------------------------------------------- compare, quality
run "$ML" compare "$S.pc2" "$T/dec.pc2"
if [ "$rc" -eq 0 ] && grep '^KG error: [0-9.]* %$' "$T/out" >/dev/null &&
   grep '^RMSE/diag: ' "$T/out" >/dev/null && grep '^max error/diag: ' "$T/out" >/dev/null &&
   grep '^worst frame: ' "$T/out" >/dev/null; then
    ok "compare prints KG error, RMSE, max error and worst frame"
else
    bad "compare prints KG error, RMSE, max error and worst frame" "$(errtext)"
fi
run "$ML" compare "$S.pc2" "$F"
if [ "$rc" -eq 0 ] && [ "$(kg "$T/out")" = "0.000000" ]; then
    ok "an animation compared with itself has KG error 0"
else
    bad "an animation compared with itself has KG error 0" "$(errtext)"
fi

"$ML" encode "$S.pc2" --topology "$S.obj" --lossless --bits 20 -o "$T/lossless.mlf" >/dev/null 2>&1 &&
"$ML" decode "$T/lossless.mlf" -o "$T/lossless1.pc2" >/dev/null 2>&1 &&
"$ML" decode "$T/lossless.mlf" -o "$T/lossless2.pc2" >/dev/null 2>&1
if [ $? -eq 0 ] && cmp "$T/lossless1.pc2" "$T/lossless2.pc2" >/dev/null; then
    ok "lossless decodes are reproducible"
else
    bad "lossless decodes are reproducible"
fi
run "$ML" compare "$S.pc2" "$T/lossless1.pc2"
v=$(kg "$T/out")
# Lossless is exact on the quantization grid, so only the grid rounding remains.
if [ "$rc" -eq 0 ] && [ -n "$v" ] && less "$v" 0.001; then
    ok "lossless KG error below 0.001 % ($v)"
else
    bad "lossless KG error below 0.001 %" "KG error '$v' $(errtext)"
fi
# With the same explicit grid, positions that are already on the grid must come
# back bit for bit: encode losslessly, decode, and do it again.
B=-2,-2,-2,2,2,2
"$ML" encode "$S.pc2" --topology "$S.obj" --lossless --bounds $B -o "$T/grid1.mlf" >/dev/null 2>&1 &&
"$ML" decode "$T/grid1.mlf" -o "$T/grid1.pc2" >/dev/null 2>&1 &&
"$ML" encode "$T/grid1.pc2" --topology "$S.obj" --lossless --bounds $B -o "$T/grid2.mlf" >/dev/null 2>&1 &&
"$ML" decode "$T/grid2.mlf" -o "$T/grid2.pc2" >/dev/null 2>&1
if [ $? -eq 0 ] && cmp "$T/grid1.pc2" "$T/grid2.pc2" >/dev/null 2>&1; then
    ok "lossless round trip of grid positions is exact"
else
    bad "lossless round trip of grid positions is exact"
fi
run "$ML" compare "$T/grid1.pc2" "$T/grid2.pc2"
if [ "$rc" -eq 0 ] && [ "$(kg "$T/out")" = "0.000000" ]; then
    ok "KG error of identical animations is exactly 0"
else
    bad "KG error of identical animations is exactly 0" "KG error '$(kg "$T/out")' $(errtext)"
fi

prev=
ordered=yes
for q in 30 60 90; do
    "$ML" encode "$S.pc2" --topology "$S.obj" --quality $q -o "$T/q$q.mlf" >/dev/null 2>&1 &&
    "$ML" decode "$T/q$q.mlf" -o "$T/q$q.pc2" >/dev/null 2>&1 &&
    "$ML" compare "$S.pc2" "$T/q$q.pc2" >"$T/q$q.txt" 2>&1 || ordered=no
    v=$(kg "$T/q$q.txt")
    [ -n "$v" ] || ordered=no
    if [ -n "$prev" ] && [ -n "$v" ] && ! less "$v" "$prev"; then ordered=no; fi
    prev=$v
done
if [ "$ordered" = yes ]; then
    ok "KG error falls as quality rises (30: $(kg "$T/q30.txt"), 60: $(kg "$T/q60.txt"), 90: $(kg "$T/q90.txt"))"
else
    bad "KG error falls as quality rises" "30: $(kg "$T/q30.txt") 60: $(kg "$T/q60.txt") 90: $(kg "$T/q90.txt")"
fi
s30=$(wc -c <"$T/q30.mlf" | tr -d ' ')
s90=$(wc -c <"$T/q90.mlf" | tr -d ' ')
if [ "$s30" -lt "$s90" ]; then ok "higher quality costs more bytes"; else bad "higher quality costs more bytes" "$s30 vs $s90"; fi

# ---------------------------------------------------------------- bad inputs
head -c 3000 "$T/folder.mlf" >"$T/truncated.mlf"
expect_error "truncated stream: decode fails naming the file" "truncated.mlf" \
    "$ML" decode "$T/truncated.mlf" -o "$T/never"
if grep 'byte offset' "$T/err" >/dev/null; then ok "stream error gives the byte offset"; else bad "stream error gives the byte offset" "$(errtext)"; fi
if [ ! -e "$T/never" ] && no_leftovers "$T"; then
    ok "failed decode leaves no output"
else
    bad "failed decode leaves no output" "$(ls -A "$T" | tr '\n' ' ')"
fi
cat "$T/truncated.mlf" | "$ML" decode - -o "$T/never.pc2" >/dev/null 2>"$T/err"
if [ $? -eq 1 ] && [ ! -e "$T/never.pc2" ] && no_leftovers "$T"; then
    ok "failed decode from a pipe leaves no output"
else
    bad "failed decode from a pipe leaves no output" "$(errtext)"
fi
expect_error "truncated stream: info fails" "truncated.mlf" "$ML" info "$T/truncated.mlf"

# Flip one byte in the middle of the stream: the chunk CRC must catch it.
size=$(wc -c <"$T/folder.mlf" | tr -d ' ')
half=$((size / 2))
{ head -c $half "$T/folder.mlf"; printf 'X'; tail -c $((size - half - 1)) "$T/folder.mlf"; } >"$T/corrupt.mlf"
if cmp "$T/corrupt.mlf" "$T/folder.mlf" >/dev/null 2>&1; then
    # The byte was already an X; use another one.
    { head -c $half "$T/folder.mlf"; printf 'Y'; tail -c $((size - half - 1)) "$T/folder.mlf"; } >"$T/corrupt.mlf"
fi
expect_error "corrupted stream fails naming the file" "corrupt.mlf" \
    "$ML" decode "$T/corrupt.mlf" -o "$T/never2.pc2"
expect_error "a non-stream fails naming the file" "sample.obj" "$ML" info "$S.obj"

mkdir "$T/badobj"
cp "$F"/*.obj "$T/badobj/"
sed '10s/.*/v 1.0 abc 2.0/' "$F/frame_5.obj" >"$T/badobj/frame_5.obj"
expect_error "malformed OBJ number fails with file and line" "frame_5.obj:10:" \
    "$ML" encode "$T/badobj" -o "$T/never3.mlf"

mkdir "$T/extra"
cp "$F"/*.obj "$T/extra/"
echo "v 0 0 0" >>"$T/extra/frame_7.obj"
expect_error "frame with another vertex count fails naming the file" "frame_7.obj" \
    "$ML" encode "$T/extra" -o "$T/never4.mlf"

mkdir "$T/fewer"
cp "$F"/*.obj "$T/fewer/"
grep -v '^f ' "$F/frame_3.obj" >"$T/fewer/frame_3.obj"
expect_error "frame without the faces fails naming the file" "frame_3.obj" \
    "$ML" encode "$T/fewer" -o "$T/never5.mlf"

printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n' >"$T/range.obj"
expect_error "out-of-range face index fails with file and line" "range.obj:4:" \
    "$ML" encode "$T/range.obj" -o "$T/never6.mlf"

"$GEN" "$T/other" --frames 5 --grid 12 >/dev/null 2>&1
expect_error "pc2 and topology with different vertex counts fail" "other.obj" \
    "$ML" encode "$S.pc2" --topology "$T/other.obj" -o "$T/never7.mlf"
head -c 1000 "$S.pc2" >"$T/short.pc2"
expect_error "truncated pc2 fails naming the file" "short.pc2" \
    "$ML" encode "$T/short.pc2" --topology "$S.obj" -o "$T/never8.mlf"
expect_error "missing input fails naming it" "no_such_input" \
    "$ML" encode "$T/no_such_input" -o "$T/never9.mlf"
expect_error "compare with another vertex count fails" "other.pc2" \
    "$ML" compare "$S.pc2" "$T/other.pc2"
"$GEN" "$T/shorter" --frames 10 --grid 20 >/dev/null 2>&1
expect_error "compare with another frame count fails" "shorter.pc2" \
    "$ML" compare "$S.pc2" "$T/shorter.pc2"
if no_leftovers "$T" && [ ! -e "$T/never3.mlf" ] && [ ! -e "$T/never7.mlf" ]; then
    ok "failed encodes leave no output"
else
    bad "failed encodes leave no output" "$(ls -A "$T" | tr '\n' ' ')"
fi

# ---------------------------------------------------------------- bad flags
expect_rc 2 "--quality out of range" "$ML" encode "$F" -o "$T/x.mlf" --quality 101
expect_rc 2 "--quality not a number" "$ML" encode "$F" -o "$T/x.mlf" --quality high
expect_rc 2 "--levels out of range" "$ML" encode "$F" -o "$T/x.mlf" --levels 9
expect_rc 2 "--bits out of range" "$ML" encode "$F" -o "$T/x.mlf" --bits 3
expect_rc 2 "--filter unknown" "$ML" encode "$F" -o "$T/x.mlf" --filter 3,1
expect_rc 2 "--fps zero" "$ML" encode "$F" -o "$T/x.mlf" --fps 0
expect_rc 2 "--segment negative" "$ML" encode "$F" -o "$T/x.mlf" --segment -1
expect_rc 2 "--bounds malformed" "$ML" encode "$F" -o "$T/x.mlf" --bounds 1,2,3
expect_rc 2 "--quality with --lossless" "$ML" encode "$F" -o "$T/x.mlf" --quality 50 --lossless
expect_rc 2 "unknown option" "$ML" encode "$F" -o "$T/x.mlf" --fast
expect_rc 2 "missing -o" "$ML" encode "$F"
expect_rc 2 "option without its value" "$ML" encode "$F" -o
expect_rc 2 "two inputs to decode" "$ML" decode "$T/folder.mlf" "$T/pc2.mlf" -o "$T/x"
expect_rc 2 "compare needs two inputs" "$ML" compare "$S.pc2"
expect_rc 2 "decode cannot write frames to standard output" "$ML" decode "$T/folder.mlf" -o -
run "$ML" encode "$F" -o "$T/x.mlf" --levels 12
if grep -- '--levels' "$T/err" >/dev/null; then ok "usage error names the flag"; else bad "usage error names the flag" "$(errtext)"; fi
if [ ! -e "$T/x.mlf" ]; then ok "usage errors write nothing"; else bad "usage errors write nothing"; fi

# ---------------------------------------------------------------- overwriting
# a file that is not one of ours is refused without --force and left unchanged
echo "my notes" >"$T/keep.mlf"
cp "$T/keep.mlf" "$T/keep.orig"
expect_error "encode refuses an existing file that is not a stream" "keep.mlf" "$ML" encode "$F" -o "$T/keep.mlf"
check "refused output is unchanged" cmp "$T/keep.mlf" "$T/keep.orig"
expect_rc 0 "encode --force replaces an existing output" "$ML" encode "$F" -o "$T/keep.mlf" --force
check "replaced output is the new stream" cmp "$T/keep.mlf" "$T/folder.mlf"
# an earlier stream under the same name (a rerun) is replaced, and the tool says so
cp "$T/q30.mlf" "$T/rerun.mlf"
expect_rc 0 "encode replaces an earlier stream of the same name" "$ML" encode "$F" -o "$T/rerun.mlf"
if grep "replacing" "$T/err" >/dev/null; then ok "replacing an earlier stream is reported"; else bad "replacing an earlier stream is reported" "$(errtext)"; fi
check "the rerun wrote the new stream" cmp "$T/rerun.mlf" "$T/folder.mlf"
cp "$T/dec_folder/frame_000000.obj" "$T/first_frame.obj"
expect_error "decode refuses an existing folder" "dec_folder" "$ML" decode "$T/q30.mlf" -o "$T/dec_folder"
check "refused folder is unchanged" cmp "$T/dec_folder/frame_000000.obj" "$T/first_frame.obj"
expect_rc 0 "decode --force replaces a frame folder" "$ML" decode "$T/q30.mlf" -o "$T/dec_folder" --force
if ! cmp "$T/dec_folder/frame_000000.obj" "$T/first_frame.obj" >/dev/null 2>&1; then
    ok "replaced folder holds the new frames"
else
    bad "replaced folder holds the new frames"
fi
cp "$T/dec.pc2" "$T/keep.pc2"
expect_error "failed decode with --force keeps the old output" "truncated.mlf" \
    "$ML" decode "$T/truncated.mlf" -o "$T/keep.pc2" --force
check "old output survives a failed --force decode" cmp "$T/keep.pc2" "$T/dec.pc2"
mkdir "$T/precious"
echo "notes" >"$T/precious/notes.txt"
expect_error "--force never replaces a folder of other files" "precious" \
    "$ML" decode "$T/folder.mlf" -o "$T/precious" --force
check "the other files are still there" test -f "$T/precious/notes.txt"
check "nothing temporary is left behind" no_leftovers "$T"

# glTF (tests/gltf: a hand-written triangle fan with UVs, a material and a LINEAR
# translation keyed every 0.5 s; the same file with a POINTS primitive).
G=$(dirname "$0")/gltf
expect_rc 0 "encode takes a glTF file" "$ML" encode "$G/fan.gltf" -o "$T/fan.mlf" --lossless
if grep -F "3 frames, 5 vertices" "$T/out" >/dev/null; then ok "glTF bake: the key rate (2 fps), first and last key"; else bad "glTF bake: the key rate (2 fps), first and last key" "$(cat "$T/out")"; fi
run "$ML" info "$T/fan.mlf"
if grep -E '^ *gPRT ' "$T/out" >/dev/null && grep -E '^ *gATR ' "$T/out" >/dev/null && grep -E '^ *gMAT ' "$T/out" >/dev/null; then
    ok "the stream carries the glTF chunks"
else
    bad "the stream carries the glTF chunks" "$(head -c 400 "$T/out")"
fi
expect_rc 0 "encode --fps resamples a glTF animation" "$ML" encode "$G/fan.gltf" -o "$T/fan30.mlf" --fps 30
if grep -F "31 frames" "$T/out" >/dev/null; then ok "glTF at 30 fps: 31 frames over 1 s"; else bad "glTF at 30 fps: 31 frames over 1 s" "$(cat "$T/out")"; fi
expect_rc 0 "decode writes a .glb" "$ML" decode "$T/fan.mlf" -o "$T/fan.glb"
check "the .glb starts with the glTF magic" sh -c "head -c 4 '$T/fan.glb' | grep -q glTF"
expect_rc 0 "decode writes a .gltf" "$ML" decode "$T/fan.mlf" -o "$T/fan_out.gltf"
run "$ML" compare "$T/fan.mlf" "$T/fan.glb"
if [ "$rc" -eq 0 ] && less "$(kg "$T/out")" 0.00001; then ok "the exported .glb re-imports to the decoded frames"; else bad "the exported .glb re-imports to the decoded frames" "$(errtext) $(head -c 300 "$T/out")"; fi
run "$ML" compare "$G/fan.gltf" "$T/fan.mlf"
if [ "$rc" -eq 0 ] && less "$(kg "$T/out")" 0.01; then ok "lossless glTF round trip on the grid"; else bad "lossless glTF round trip on the grid" "$(errtext)"; fi
expect_rc 0 "a PC2 stream exports as one glTF mesh" "$ML" decode "$T/q30.mlf" -o "$T/plain.glb"
expect_error "a POINTS primitive is refused, naming it" "mesh 0 ('fan') primitive 0 has mode POINTS" \
    "$ML" encode "$G/points.gltf" -o "$T/points.mlf"
check "no stream is left for the refused glTF" test ! -e "$T/points.mlf"
expect_rc 2 "--reorder is refused for glTF input" "$ML" encode "$G/fan.gltf" -o "$T/r.mlf" --reorder
expect_rc 2 "--reorder-triangles is refused for glTF input (its parts table gives triangle ranges)" "$ML" encode "$G/fan.gltf" -o "$T/r.mlf" --reorder-triangles
expect_rc 2 "--animation is for glTF input only" "$ML" encode "$T/fan.mlf" -o "$T/r.mlf" --animation 0
expect_error "an unknown animation is named" "no such animation" \
    "$ML" encode "$G/fan.gltf" -o "$T/r.mlf" --animation walk

# ---------------------------------------------------------------- damaged streams
# A flipped byte in the 4th GOP chunk (segment 1 of 2-GOP segments): a plain decode
# names the chunk and its offset and writes nothing; --resilient writes every frame,
# reports the frames lost and exits 3.
"$GEN" "$T/long" --frames 200 --grid 12 >/dev/null 2>&1
"$ML" encode "$T/long.pc2" --topology "$T/long.obj" -o "$T/long.mlf" --mode lifting --segment 2 >/dev/null 2>&1
off=$("$ML" info "$T/long.mlf" | awk '/GOPD offset/ { n++; if (n == 4) print $3 }')
cp "$T/long.mlf" "$T/damaged.mlf"
printf '\377' | dd of="$T/damaged.mlf" bs=1 seek=$((off + 100)) conv=notrunc 2>/dev/null
expect_error "a CRC mismatch names the chunk and its byte offset" "CRC mismatch (damaged data) (the GOPD chunk at byte offset $off)" \
    "$ML" decode "$T/damaged.mlf" -o "$T/damaged.pc2"
check "no output is left for a damaged stream" test ! -e "$T/damaged.pc2"
expect_rc 3 "decode --resilient goes on past the damage (exit 3)" "$ML" decode "$T/damaged.mlf" -o "$T/damaged.pc2" --resilient
if grep -F "damaged data at byte $off (GOPD chunk" "$T/err" >/dev/null && grep -F "frames 33-63 lost" "$T/err" >/dev/null; then
    ok "--resilient reports the damaged chunk and the frames lost"
else
    bad "--resilient reports the damaged chunk and the frames lost" "$(errtext)"
fi
run "$ML" compare "$T/long.pc2" "$T/damaged.pc2"
if grep -F "frames: 200" "$T/out" >/dev/null; then ok "--resilient writes every frame"; else bad "--resilient writes every frame" "$(head -c 300 "$T/out")"; fi
expect_rc 0 "--resilient on an intact stream exits 0" "$ML" decode "$T/long.mlf" -o "$T/intact.pc2" --resilient
check "--resilient on an intact stream gives the plain decode" sh -c "'$ML' decode '$T/long.mlf' -o '$T/plain.pc2' >/dev/null 2>&1 && cmp '$T/intact.pc2' '$T/plain.pc2'"

# --frames A:B: the frames of the whole decode, entered by seeking (file) or not (pipe)
expect_rc 0 "decode --frames 70:129" "$ML" decode "$T/long.mlf" -o "$T/range.pc2" --frames 70:129
if grep -F "60 frames" "$T/out" >/dev/null; then ok "--frames gives the frames asked for"; else bad "--frames gives the frames asked for" "$(cat "$T/out")"; fi
"$ML" decode "$T/long.mlf" -o "$T/full.pc2" >/dev/null 2>&1
tail -c +$((32 + 70 * 144 * 12 + 1)) "$T/full.pc2" | head -c $((60 * 144 * 12)) > "$T/slice.bin"
tail -c +33 "$T/range.pc2" > "$T/range.bin"
check "--frames equals the same frames of a whole decode" cmp "$T/slice.bin" "$T/range.bin"
check "--frames from a pipe gives the same" sh -c "'$ML' decode - -o '$T/range_pipe.pc2' --frames 70:129 < '$T/long.mlf' >/dev/null 2>&1 && cmp '$T/range.pc2' '$T/range_pipe.pc2'"
expect_error "--frames past the end is an error" "the stream has 200 frames" "$ML" decode "$T/long.mlf" -o "$T/past.pc2" --frames 300:
expect_rc 2 "--frames B < A is a usage error" "$ML" decode "$T/long.mlf" -o "$T/bad.pc2" --frames 9:3

# the basis mode (format version 3)
expect_rc 0 "encode --mode basis" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/basis.mlf" --mode basis --quality 60
expect_rc 0 "decode a basis-mode stream" "$ML" decode "$T/basis.mlf" -o "$T/basis.pc2"
if "$ML" info "$T/basis.mlf" 2>/dev/null | grep -F "mode: basis" >/dev/null && \
   "$ML" info "$T/basis.mlf" 2>/dev/null | grep -F "latency: one segment" >/dev/null; then ok "info shows the basis mode and its latency"; else bad "info shows the basis mode and its latency" "$(errtext)"; fi
if "$ML" info "$T/basis.mlf" --json 2>/dev/null | grep -F '"mode": "basis"' >/dev/null; then ok "info --json shows the mode"; else bad "info --json shows the mode" "$(errtext)"; fi
expect_rc 2 "--mode basis with --lossless is a usage error" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/bl.mlf" --mode basis --lossless
expect_rc 2 "an unknown --mode is a usage error" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/bl.mlf" --mode wavelet
expect_rc 0 "encode --mode basis --kg-error (one pass)" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/basis_kg.mlf" --mode basis --kg-error 0.5
expect_rc 0 "encode --mode basis --kg-error --two-pass" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/basis_kg2.mlf" --mode basis --kg-error 0.5 --two-pass
"$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/basis_kg3.mlf" --mode basis --kg-error 0.5 >/dev/null 2>&1
check "--kg-error in the basis mode takes two passes by default on a file" cmp "$T/basis_kg2.mlf" "$T/basis_kg3.mlf"
"$ML" encode "$T/long.pc2" --topology "$T/long.obj" -o "$T/long_basis.mlf" --mode basis --quality 60 >/dev/null 2>&1
"$ML" decode "$T/long_basis.mlf" -o "$T/lb_full.pc2" >/dev/null 2>&1
"$ML" decode "$T/long_basis.mlf" -o "$T/lb_range.pc2" --frames 150: >/dev/null 2>&1
tail -c +$((32 + 150 * 144 * 12 + 1)) "$T/lb_full.pc2" > "$T/lb_slice.bin"
tail -c +33 "$T/lb_range.pc2" > "$T/lb_range.bin"
check "basis mode: --frames equals the same frames of a whole decode" cmp "$T/lb_slice.bin" "$T/lb_range.bin"

# the mixed mode (format version 5): each segment lifting or basis (the stream is
# version 7: it keeps the input order, with version 7's permutation part)
expect_rc 0 "encode --mode mixed" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/mixed.mlf" --mode mixed --quality 60
expect_rc 0 "decode a mixed-mode stream" "$ML" decode "$T/mixed.mlf" -o "$T/mixed.pc2"
if "$ML" info "$T/mixed.mlf" 2>/dev/null | grep -F "mode: mixed" >/dev/null && \
   "$ML" info "$T/mixed.mlf" 2>/dev/null | grep -F "latency: one segment" >/dev/null && \
   "$ML" info "$T/mixed.mlf" 2>/dev/null | grep "^segment 0: \(basis\|lifting\), from frame 0$" >/dev/null && \
   "$ML" info "$T/mixed.mlf" 2>/dev/null | grep -F "format version: 7" >/dev/null; then
    ok "info shows the mixed mode, its latency and each segment's kind"
else
    bad "info shows the mixed mode, its latency and each segment's kind" "$(errtext)"
fi
if "$ML" info "$T/mixed.mlf" --json 2>/dev/null | grep -F '"segment_mode": "' >/dev/null; then ok "info --json gives each segment's mode"; else bad "info --json gives each segment's mode" "$(errtext)"; fi
expect_rc 2 "--mode mixed with --lossless is a usage error" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/ml.mlf" --mode mixed --lossless
expect_rc 2 "--mode mixed with --segment 0 is a usage error" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/ml.mlf" --mode mixed --segment 0
expect_rc 2 "--mode mixed with segments over 1024 frames is a usage error" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/ml.mlf" --mode mixed --segment 65
# a clip of two characters: a shared wave, then every vertex's own random walk
"$GEN" "$T/two" --frames 128 --grid 12 --walk 0.03 >/dev/null 2>&1
expect_rc 0 "encode a two-character clip --mode mixed" "$ML" encode "$T/two.pc2" --topology "$T/two.obj" -o "$T/two.mlf" --mode mixed --segment 4 --quality 60
kinds=$("$ML" info "$T/two.mlf" 2>/dev/null | sed -n 's/^segment [0-9]*: \([a-z]*\),.*/\1/p' | tr '\n' ' ')
if [ "$kinds" = "basis lifting " ]; then ok "the two-character clip's segments choose basis, then lifting"; else bad "the two-character clip's segments choose basis, then lifting" "$kinds"; fi
"$ML" decode "$T/two.mlf" -o "$T/two_full.pc2" >/dev/null 2>&1
"$ML" decode "$T/two.mlf" -o "$T/two_range.pc2" --frames 70:100 >/dev/null 2>&1
tail -c +$((32 + 70 * 144 * 12 + 1)) "$T/two_full.pc2" | head -c $((31 * 144 * 12)) > "$T/two_slice.bin"
tail -c +33 "$T/two_range.pc2" > "$T/two_range.bin"
check "mixed mode: --frames equals the same frames of a whole decode" cmp "$T/two_slice.bin" "$T/two_range.bin"
"$ML" decode "$T/two.mlf" -o "$T/two_res.pc2" --resilient >/dev/null 2>&1
check "mixed mode: --resilient on an intact stream decodes the same" cmp "$T/two_full.pc2" "$T/two_res.pc2"
off=$("$ML" info "$T/two.mlf" | awk '/BSEG offset/ { print $3; exit }')
cp "$T/two.mlf" "$T/two_damaged.mlf"
printf '\377' | dd of="$T/two_damaged.mlf" bs=1 seek=$((off + 100)) conv=notrunc 2>/dev/null
expect_rc 3 "mixed mode: --resilient goes on past a damaged basis segment (exit 3)" "$ML" decode "$T/two_damaged.mlf" -o "$T/two_damaged.pc2" --resilient
if grep -F "damaged data at byte $off (BSEG chunk" "$T/err" >/dev/null && grep -F "frames 0-63 lost" "$T/err" >/dev/null; then
    ok "mixed mode: --resilient loses the basis segment's frames only"
else
    bad "mixed mode: --resilient loses the basis segment's frames only" "$(errtext)"
fi
tail -c +$((32 + 64 * 144 * 12 + 1)) "$T/two_full.pc2" > "$T/two_tail.bin"
tail -c +$((32 + 64 * 144 * 12 + 1)) "$T/two_damaged.pc2" > "$T/two_damaged_tail.bin"
check "mixed mode: the lifting segment after the damage decodes as in the intact stream" cmp "$T/two_tail.bin" "$T/two_damaged_tail.bin"
expect_rc 0 "encode --mode mixed --kg-error" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/mixed_kg.mlf" --mode mixed --kg-error 0.5
kg=$("$ML" compare "$S.pc2" "$T/mixed_kg.mlf" 2>/dev/null | sed -n 's/^KG error: *\([0-9.e+-]*\).*/\1/p')
if [ -n "$kg" ] && awk -v k="$kg" 'BEGIN { exit !(k >= 0.49 && k <= 0.51) }'; then ok "--mode mixed --kg-error 0.5 lands within 2% ($kg)"; else bad "--mode mixed --kg-error 0.5 lands within 2%" "$kg"; fi
expect_rc 0 "encode --mode mixed --rate" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/mixed_rate.mlf" --mode mixed --rate 2
rate=$(sed -n 's/.* \([0-9.]*\) bpvf$/\1/p' "$T/out" | head -1)
if [ -n "$rate" ] && awk -v r="$rate" 'BEGIN { exit !(r >= 1.96 && r <= 2.04) }'; then ok "--mode mixed --rate 2 lands within 2% ($rate)"; else bad "--mode mixed --rate 2 lands within 2%" "$rate"; fi
expect_rc 0 "encode --mode mixed --quality from standard input" sh -c "'$ML' encode - -o '$T/mixed_in.mlf' --mode mixed --quality 60 < '$T/mixed.mlf'"
expect_rc 0 "encode --mode mixed --kg-error from standard input (one pass: each segment its share)" sh -c "'$ML' encode - -o '$T/mixed_in2.mlf' --mode mixed --kg-error 0.5 < '$T/mixed.mlf'"
kg=$("$ML" compare "$T/mixed.mlf" "$T/mixed_in2.mlf" 2>/dev/null | sed -n 's/^KG error: *\([0-9.e+-]*\).*/\1/p')
if [ -n "$kg" ] && awk -v k="$kg" 'BEGIN { exit !(k >= 0.45 && k <= 0.55) }'; then ok "--mode mixed --kg-error 0.5 in one pass lands within 10% ($kg)"; else bad "--mode mixed --kg-error 0.5 in one pass lands within 10%" "$kg"; fi
expect_rc 0 "encode --mode mixed --rate above what it can spend" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/mixed_over.mlf" --mode mixed --rate 100
if grep -F "note: below the 100 bpvf asked for: a segment's basis way at its finest codes less" "$T/err" >/dev/null; then ok "a mixed-mode rate shortfall is noted"; else bad "a mixed-mode rate shortfall is noted" "$(errtext)"; fi

# --mode auto (the default for a file): every mode encoded, the one with fewer bits
# at equal error kept, byte for byte the stream that mode alone writes; the mixed
# mode only when the clip is longer than one of its segments (in one segment it is
# the better of the two others)
expect_rc 0 "encode --mode auto" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/auto.mlf" --mode auto --kg-error 0.5
kept=$(sed -n 's/^mode auto: kept \([a-z]*\) .*/\1/p' "$T/out")
if [ -n "$kept" ] && grep -F "lifting " "$T/out" >/dev/null && grep -F "basis " "$T/out" >/dev/null && \
   ! grep -F "mixed " "$T/out" >/dev/null; then
    ok "--mode auto says which mode it kept and what each measured (one segment: no mixed candidate)"
else
    bad "--mode auto says which mode it kept and what each measured (one segment: no mixed candidate)" "$(cat "$T/out")"
fi
expect_rc 0 "encode --mode auto, a clip of two mixed segments" "$ML" encode "$T/two.pc2" --topology "$T/two.obj" -o "$T/two_auto.mlf" --mode auto --segment 4 --quality 60
if grep -F "mixed " "$T/out" >/dev/null && grep -F "lifting " "$T/out" >/dev/null; then
    ok "--mode auto tries the mixed mode on a clip of more than one segment"
else
    bad "--mode auto tries the mixed mode on a clip of more than one segment" "$(cat "$T/out")"
fi
"$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/auto_${kept:-none}.mlf" --mode "${kept:-none}" --kg-error 0.5 >/dev/null 2>&1
check "--mode auto writes the kept mode's own stream" cmp "$T/auto.mlf" "$T/auto_${kept:-none}.mlf"
if "$ML" info "$T/auto.mlf" 2>/dev/null | grep -F "mode: $kept" >/dev/null; then ok "the stream is in the mode auto kept"; else bad "the stream is in the mode auto kept" "$(errtext)"; fi
"$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/auto_default.mlf" --kg-error 0.5 >/dev/null 2>&1
check "--mode auto is the default for a file" cmp "$T/auto.mlf" "$T/auto_default.mlf"
"$ML" encode "$S.pc2" --topology "$S.obj" -o - --kg-error 0.5 2>/dev/null > "$T/auto_stdout.mlf"
check "--mode auto to standard output writes the same stream" cmp "$T/auto.mlf" "$T/auto_stdout.mlf"
check "--mode auto leaves no temporary files" no_leftovers "$T"
expect_rc 2 "--mode auto from standard input is a usage error" sh -c "'$ML' encode - -o '$T/auto_in.mlf' --mode auto < '$S.pc2'"
expect_rc 2 "--mode auto with --lossless is a usage error" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/al.mlf" --mode auto --lossless
"$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/dl.mlf" --lossless >/dev/null 2>&1
if "$ML" info "$T/dl.mlf" 2>/dev/null | grep -F "mode: lifting" >/dev/null; then
    ok "a lossless encode is in the lifting mode"
else
    bad "a lossless encode is in the lifting mode" "$(errtext)"
fi

# a rate above what lossless coding takes: lossless, and a note that says so
expect_rc 0 "encode --rate above the lossless rate" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/over.mlf" --rate 100
if grep -F "note: below the 100 bpvf asked for" "$T/err" >/dev/null; then ok "a rate above lossless is noted"; else bad "a rate above lossless is noted" "$(errtext)"; fi
expect_rc 0 "encode --two-pass --rate above the lossless rate" "$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/over2.mlf" --rate 100 --two-pass --mode lifting
if grep -F "note: below the 100 bpvf asked for: the two-pass rate model" "$T/err" >/dev/null; then ok "a two-pass rate shortfall is noted"; else bad "a two-pass rate shortfall is noted" "$(errtext)"; fi
"$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/lossless.mlf" --lossless >/dev/null 2>&1
check "a rate above lossless codes losslessly" sh -c "'$ML' decode '$T/over.mlf' -o '$T/over.pc2' >/dev/null 2>&1 && '$ML' decode '$T/lossless.mlf' -o '$T/lossless.pc2' >/dev/null 2>&1 && cmp '$T/over.pc2' '$T/lossless.pc2'"

# ---------------------------------------------------------------- --mesh
# another clip of the sample's mesh names the sample stream's connectivity (CONN
# method 2, format version 9): smaller, decoded with --mesh to the frames of the
# clip coded alone, refused without it; the encoder refuses a mesh that is not the
# input's, or of another order setting, and leaves no output
"$GEN" "$T/clip2" --frames 24 --grid 20 --kind wave >/dev/null 2>&1
"$ML" encode "$S.pc2" --topology "$S.obj" -o "$T/mesh_a.mlf" >/dev/null 2>&1
run "$ML" encode "$T/clip2.pc2" --topology "$S.obj" --quality 60 -o "$T/alone.mlf"
run "$ML" encode "$T/clip2.pc2" --topology "$S.obj" --quality 60 --mesh "$T/mesh_a.mlf" -o "$T/named.mlf"
named_rc=$rc
run "$ML" info "$T/named.mlf" --mesh "$T/mesh_a.mlf" --json
if [ "$named_rc" -eq 0 ] && [ "$rc" -eq 0 ] && grep '"format_version": 9' "$T/out" >/dev/null &&
   grep '"external"' "$T/out" >/dev/null &&
   [ "$(wc -c <"$T/named.mlf")" -lt "$(wc -c <"$T/alone.mlf")" ]; then
    ok "encode --mesh names the mesh stream's connectivity (version 9, smaller)"
else
    bad "encode --mesh names the mesh stream's connectivity (version 9, smaller)" "$(cat "$T/out" | tr '\n' ' ') $(errtext)"
fi
"$ML" decode "$T/alone.mlf" -o "$T/alone.pc2" >/dev/null 2>&1
check "decode --mesh gives the frames of the clip coded alone" sh -c \
    "'$ML' decode '$T/named.mlf' --mesh '$T/mesh_a.mlf' -o '$T/named.pc2' >/dev/null 2>&1 && cmp '$T/named.pc2' '$T/alone.pc2'"
expect_error "decode of a named clip without --mesh says what it needs" "give that stream with --mesh" \
    "$ML" decode "$T/named.mlf" -o "$T/never_named.pc2"
# info prints each stream's connectivity name; a named clip's refusal carries the
# name of the stream it needs, so the user can find it
mesh_name=$("$ML" info "$T/mesh_a.mlf" 2>/dev/null | sed -n 's/^connectivity name: \([0-9]* bytes, FNV-1a hash [0-9a-f]*\) .*/\1/p')
if [ -n "$mesh_name" ]; then
    expect_error "info of a named clip without --mesh names the stream it needs" \
        "whose CONN payload is $(echo "$mesh_name" | sed 's/ bytes, / bytes with /')" "$ML" info "$T/named.mlf"
    expect_error "decode of a named clip from standard input names the stream it needs" \
        "whose CONN payload is $(echo "$mesh_name" | sed 's/ bytes, / bytes with /')" \
        sh -c "'$ML' decode - -o '$T/never_named7.pc2' < '$T/named.mlf'"
else
    bad "info of a named clip without --mesh names the stream it needs" "info prints no connectivity name"
fi
expect_error "decode --mesh with a named clip as the mesh says so" "itself another stream's" \
    "$ML" decode "$T/named.mlf" --mesh "$T/named.mlf" -o "$T/never_named2.pc2"
"$ML" encode "$T/other.pc2" --topology "$T/other.obj" -o "$T/mesh_other.mlf" >/dev/null 2>&1
expect_error "decode --mesh with another mesh says it is not the one named" "not the --mesh stream's" \
    "$ML" decode "$T/named.mlf" --mesh "$T/mesh_other.mlf" -o "$T/never_named3.pc2"
expect_error "encode --mesh of another mesh is refused" "its connectivity is not" \
    "$ML" encode "$T/clip2.pc2" --topology "$S.obj" --mesh "$T/mesh_other.mlf" -o "$T/never_named4.mlf"
expect_error "encode --mesh of another order setting is refused" "its connectivity is not" \
    "$ML" encode "$T/clip2.pc2" --topology "$S.obj" --reorder-triangles --mesh "$T/mesh_a.mlf" -o "$T/never_named5.mlf"
expect_error "encode --mesh of a missing file fails naming it" "no_such_mesh" \
    "$ML" encode "$T/clip2.pc2" --topology "$S.obj" --mesh "$T/no_such_mesh.mlf" -o "$T/never_named6.mlf"
if [ ! -e "$T/never_named4.mlf" ] && [ ! -e "$T/never_named5.mlf" ] && [ ! -e "$T/never_named6.mlf" ] &&
   [ ! -e "$T/never_named.pc2" ] && [ ! -e "$T/never_named7.pc2" ]; then
    ok "refused --mesh encodes and decodes leave no output"
else
    bad "refused --mesh encodes and decodes leave no output" "$(ls -A "$T" | tr '\n' ' ')"
fi

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
