#!/bin/sh
# glTF import -> encode -> decode to .glb -> re-import, on the glTF models of the
# shared data (Fox with its three clips, AnimatedMorphCube, MorphStressTest,
# SimpleMorph; each at its default sampling rate).
#
#   sh bench/gltf.sh [GLTF_DIR [BUILD]]     defaults: ../shared/data/gltf, build
#
# Per model and setting (lossless, --kg-error 0.3): frames, vertices, bpvf (every
# byte of the stream, the glTF chunks included), the chunks' bytes (gPRT + gATR +
# gMAT, with the base colour images), bpvf without them, KG error of the decoded
# stream against the baked frames (the bake written as a PC2: floats, exact), its
# largest vertex error (Euclidean) in grid steps (at most sqrt(3)/2 = 0.866 when
# lossless: every coordinate within half a step, i.e. exact on the grid), and
# the largest position error (over the bounding-box diagonal) of the exported .glb
# re-imported against the decoded stream. Then an independent evaluation of the
# bake (below).
set -e
DIR=${1:-../shared/data/gltf}
B=${2:-build}
ML=$B/meshlift
[ -x "$ML" ] || { echo "gltf.sh: $ML not built (make)" >&2; exit 2; }
[ -d "$DIR" ] || { echo "gltf.sh: no folder $DIR" >&2; exit 2; }
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT

printf '%-28s %-9s %6s %6s %9s %7s %9s %9s %9s %13s\n' model setting frames verts bpvf chunkB "geom bpvf" "KG %" "max/step" "reimport/diag"
row() {  # name file animation-option...
    name=$1; file=$2; shift 2
    "$ML" decode "$file" "$@" -o "$T/ref.pc2" --force >/dev/null
    for setting in lossless kg0.3; do
        if [ $setting = lossless ]; then opt=--lossless; else opt="--kg-error 0.3"; fi
        # shellcheck disable=SC2086
        "$ML" encode "$file" "$@" $opt -o "$T/s.mlf" --force > "$T/enc.txt"
        frames=$(sed -n 's/.*: \([0-9]*\) frames, \([0-9]*\) vertices, \([0-9]*\) bytes, \([0-9.]*\) bpvf/\1/p' "$T/enc.txt")
        verts=$(sed -n 's/.*: \([0-9]*\) frames, \([0-9]*\) vertices, \([0-9]*\) bytes, \([0-9.]*\) bpvf/\2/p' "$T/enc.txt")
        bpvf=$(sed -n 's/.*: \([0-9]*\) frames, \([0-9]*\) vertices, \([0-9]*\) bytes, \([0-9.]*\) bpvf/\4/p' "$T/enc.txt")
        bytes=$(sed -n 's/.*: \([0-9]*\) frames, \([0-9]*\) vertices, \([0-9]*\) bytes, \([0-9.]*\) bpvf/\3/p' "$T/enc.txt")
        "$ML" info "$T/s.mlf" > "$T/info.txt"
        chunks=$(awk '$1 ~ /^g(PRT|ATR|MAT)$/ { s += $7 } END { print s + 0 }' "$T/info.txt")
        step=$(sed -n 's/^grid step: //p' "$T/info.txt")
        geom=$(awk -v b="$bytes" -v c="$chunks" -v v="$verts" -v f="$frames" 'BEGIN { printf "%.4f", 8 * (b - c) / (v * f) }')
        "$ML" compare "$T/ref.pc2" "$T/s.mlf" > "$T/cmp.txt"
        kg=$(sed -n 's/^KG error: \([0-9.e+-]*\) %/\1/p' "$T/cmp.txt")
        maxstep=$(awk -v s="$step" '/^max error\/diag:/ { m = $3 } /^bounding box diagonal:/ { d = $4 } END { printf "%.3f", m * d / s }' "$T/cmp.txt")
        "$ML" decode "$T/s.mlf" -o "$T/s.glb" --force >/dev/null
        re=$("$ML" compare "$T/s.mlf" "$T/s.glb" | sed -n 's/^max error\/diag: //p')
        printf '%-28s %-9s %6s %6s %9s %7s %9s %9s %9s %13s\n' "$name" $setting "$frames" "$verts" "$bpvf" "$chunks" "$geom" "$kg" "$maxstep" "$re"
    done
}
row "Fox Survey" "$DIR/Fox/Fox.glb" --animation Survey
row "Fox Walk" "$DIR/Fox/Fox.glb" --animation Walk
row "Fox Run" "$DIR/Fox/Fox.glb" --animation Run
row "AnimatedMorphCube" "$DIR/AnimatedMorphCube/AnimatedMorphCube.gltf"
for a in Individuals TheWave Pulse; do
    row "MorphStressTest $a" "$DIR/MorphStressTest/MorphStressTest.gltf" --animation $a
done
row "SimpleMorph" "$DIR/SimpleMorph/SimpleMorph.gltf"

# An independent evaluation of the bake: the Python below (its own accessor reader,
# samplers, hierarchy and skinning, none of meshlift's code) computes 5 vertices
# of every part at 5 frames from the file's data, against the bake at 30 fps.
cat > "$T/ref.py" <<'PY'
# Independent evaluation (Python, its own code) of a handful of vertices of a glTF
# animation at a handful of frames, against meshlift's bake at 30 fps in a PC2.
import base64, json, math, os, struct, sys
path, anim_sel, pc2 = sys.argv[1], sys.argv[2], sys.argv[3]
raw = open(path, 'rb').read()
bins = []
if raw[:4] == b'glTF':
    jl = struct.unpack_from('<I', raw, 12)[0]
    doc = json.loads(raw[20:20 + jl])
    if 20 + jl < len(raw):
        bins.append(raw[20 + jl + 8:])
else:
    doc = json.loads(raw)
bufs = []
for i, b in enumerate(doc.get('buffers', [])):
    uri = b.get('uri')
    if uri is None: bufs.append(bins[0])
    elif uri.startswith('data:'): bufs.append(base64.b64decode(uri.split(',', 1)[1]))
    else: bufs.append(open(os.path.join(os.path.dirname(path), uri), 'rb').read())
NC = {'SCALAR': 1, 'VEC2': 2, 'VEC3': 3, 'VEC4': 4, 'MAT4': 16}
FMT = {5120: ('b', 1, 127.0), 5121: ('B', 1, 255.0), 5122: ('h', 2, 32767.0), 5123: ('H', 2, 65535.0), 5125: ('I', 4, None), 5126: ('f', 4, None)}
def acc(i):
    a = doc['accessors'][i]; n = NC[a['type']]; f, sz, div = FMT[a['componentType']]
    out = [[0.0] * n for _ in range(a['count'])]
    def rd(view, off, count, dst):
        bv = doc['bufferViews'][view]; data = bufs[bv['buffer']]
        stride = bv.get('byteStride', sz * n); base = bv.get('byteOffset', 0) + off
        for e in range(count):
            vals = struct.unpack_from('<%d%s' % (n, f), data, base + e * stride)
            if a.get('normalized'): vals = [max(v / div, -1.0) for v in vals]
            dst(e, [float(v) for v in vals])
    if 'bufferView' in a:
        rd(a['bufferView'], a.get('byteOffset', 0), a['count'], lambda e, v: out.__setitem__(e, v))
    if 'sparse' in a:
        s = a['sparse']; iv = doc['bufferViews'][s['indices']['bufferView']]; ifmt, isz, _ = FMT[s['indices']['componentType']]
        idx = struct.unpack_from('<%d%s' % (s['count'], ifmt), bufs[iv['buffer']], iv.get('byteOffset', 0) + s['indices'].get('byteOffset', 0))
        vals = []
        rd(s['values']['bufferView'], s['values'].get('byteOffset', 0), s['count'], lambda e, v: vals.append(v))
        for k, v in zip(idx, vals): out[k] = v
    return out
anims = doc.get('animations', [])
an = next((a for a in anims if a.get('name') == anim_sel), None) if not anim_sel.isdigit() else anims[int(anim_sel)]
chans = []
for c in an['channels']:
    s = an['samplers'][c['sampler']]
    chans.append((c['target']['node'], c['target']['path'], s.get('interpolation', 'LINEAR'), [t[0] for t in acc(s['input'])], acc(s['output'])))
t0 = min(c[3][0] for c in chans); t1 = max(c[3][-1] for c in chans)
def qmul_norm(q):
    l = math.sqrt(sum(x * x for x in q)); return [x / l for x in q]
def sample(path_, interp, ts, vs, t):
    # vs: list of element vectors; weights are scalars, grouped per key
    per = len(vs) // len(ts) // (3 if interp == 'CUBICSPLINE' else 1)
    def key(k, part=1):
        m = 3 if interp == 'CUBICSPLINE' else 1; p = part if m == 3 else 0
        return [x for e in vs[(k * m + p) * per:(k * m + p) * per + per] for x in e]
    if t <= ts[0] + 1e-6: return key(0)
    if t >= ts[-1] - 1e-6: return key(len(ts) - 1)
    k = max(i for i in range(len(ts)) if ts[i] <= t + 1e-6 * max(1, abs(t)))
    if k >= len(ts) - 1: return key(len(ts) - 1)
    td = ts[k + 1] - ts[k]; u = min(1.0, max(0.0, (t - ts[k]) / td))
    a, b = key(k), key(k + 1)
    if interp == 'STEP': return a
    if interp == 'LINEAR':
        if path_ == 'rotation':
            d = sum(x * y for x, y in zip(a, b))
            if d < 0: b = [-x for x in b]; d = -d
            if d > 0.9999995: return qmul_norm([x + u * (y - x) for x, y in zip(a, b)])
            th = math.acos(min(1.0, d))
            return qmul_norm([(math.sin((1 - u) * th) * x + math.sin(u * th) * y) / math.sin(th) for x, y in zip(a, b)])
        return [x + u * (y - x) for x, y in zip(a, b)]
    bo, ai = key(k, 2), key(k + 1, 0)
    r = [(2*u**3 - 3*u**2 + 1) * p0 + (u**3 - 2*u**2 + u) * td * m0 + (-2*u**3 + 3*u**2) * p1 + (u**3 - u**2) * td * m1 for p0, m0, p1, m1 in zip(a, bo, b, ai)]
    return qmul_norm(r) if path_ == 'rotation' else r
def mm(A, B): return [[sum(A[i][k] * B[k][j] for k in range(4)) for j in range(4)] for i in range(4)]
def local(n, st):
    node = doc['nodes'][n]
    if 'matrix' in node: m = node['matrix']; return [[m[c * 4 + r] for c in range(4)] for r in range(4)]
    t, (x, y, z, w), s = st[n]
    R = [[1 - 2*(y*y + z*z), 2*(x*y - z*w), 2*(x*z + y*w)], [2*(x*y + z*w), 1 - 2*(x*x + z*z), 2*(y*z - x*w)], [2*(x*z - y*w), 2*(y*z + x*w), 1 - 2*(x*x + y*y)]]
    return [[R[r][c] * s[c] for c in range(3)] + [t[r]] for r in range(3)] + [[0, 0, 0, 1]]
parent = {}
for i, nd in enumerate(doc['nodes']):
    for c in nd.get('children', []): parent[c] = i
def world(n, st):
    M = local(n, st)
    while n in parent: n = parent[n]; M = mm(local(n, st), M)
    return M
# the parts, in meshlift's order: scene roots depth first, primitives in order
scene = doc['scenes'][doc.get('scene', 0)]
order = []
def dfs(n):
    order.append(n)
    for c in doc['nodes'][n].get('children', []): dfs(c)
for r in scene['nodes']: dfs(r)
parts = [(n, p) for n in order if 'mesh' in doc['nodes'][n] for p in doc['meshes'][doc['nodes'][n]['mesh']]['primitives']]
hdr = open(pc2, 'rb').read()
_, _, npts, _, _, nsamp = struct.unpack_from('<12sIIffI', hdr, 0)
frames = sorted(set([0, nsamp // 4, nsamp // 2, (3 * nsamp) // 4, nsamp - 1]))
worst = 0.0; checked = 0
for k in frames:
    t = min(t0 + k / 30.0, t1) if k < nsamp - 1 else t1
    st = {}
    for i, nd in enumerate(doc['nodes']):
        st[i] = [nd.get('translation', [0, 0, 0]), nd.get('rotation', [0, 0, 0, 1]), nd.get('scale', [1, 1, 1])]
    wts = {}
    for n, pth, interp, ts, vs in chans:
        v = sample(pth, interp, ts, vs, t)
        if pth == 'weights': wts[n] = v
        else: st[n][{'translation': 0, 'rotation': 1, 'scale': 2}[pth]] = v
    base = 0
    for n, p in parts:
        node = doc['nodes'][n]; mesh = doc['meshes'][node['mesh']]
        pos = acc(p['attributes']['POSITION']); cnt = len(pos)
        w = wts.get(n, node.get('weights', mesh.get('weights', [0.0] * len(p.get('targets', [])))))
        targets = [acc(tg['POSITION']) if 'POSITION' in tg else None for tg in p.get('targets', [])]
        if 'skin' in node:
            sk = doc['skins'][node['skin']]
            ibm = acc(sk['inverseBindMatrices']) if 'inverseBindMatrices' in sk else [[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1]] * len(sk['joints'])
            J = [mm(world(j, st), [[m[c * 4 + r] for c in range(4)] for r in range(4)]) for j, m in zip(sk['joints'], ibm)]
            sets = [(acc(p['attributes']['JOINTS_%d' % s]), acc(p['attributes']['WEIGHTS_%d' % s])) for s in range(4) if 'JOINTS_%d' % s in p['attributes']]
        else:
            Mw = world(n, st)
        for v in sorted(set([0, cnt // 4, cnt // 2, (3 * cnt) // 4, cnt - 1])):
            q = list(pos[v])
            for wi, tg in zip(w, targets):
                if tg: q = [a + wi * b for a, b in zip(q, tg[v])]
            if 'skin' in node:
                infl = [(int(j), wv) for js, ws in sets for j, wv in zip(js[v], ws[v]) if wv != 0]
                tot = sum(wv for _, wv in infl)
                M = [[sum(wv / tot * J[j][r][c] for j, wv in infl) for c in range(4)] for r in range(4)]
            else:
                M = Mw
            e = [sum(M[r][c] * q[c] for c in range(3)) + M[r][3] for r in range(3)]
            got = struct.unpack_from('<3f', hdr, 32 + 12 * (k * npts + base + v))
            worst = max(worst, max(abs(a - b) for a, b in zip(e, got))); checked += 1
        base += cnt
print('%d vertex-frames, largest difference %.3g' % (checked, worst))
PY
echo
echo "independent evaluation (bench/gltf.sh's Python) against the bake at 30 fps:"
ref() {  # name file animation
    if [ "$3" = 0 ]; then set -- "$1" "$2" 0; "$ML" decode "$2" --fps 30 -o "$T/ref30.pc2" --force >/dev/null
    else "$ML" decode "$2" --animation "$3" --fps 30 -o "$T/ref30.pc2" --force >/dev/null; fi
    printf '%-28s %s\n' "$1" "$(python3 "$T/ref.py" "$2" "$3" "$T/ref30.pc2")"
}
ref "Fox Survey" "$DIR/Fox/Fox.glb" Survey
ref "Fox Walk" "$DIR/Fox/Fox.glb" Walk
ref "Fox Run" "$DIR/Fox/Fox.glb" Run
ref "AnimatedMorphCube" "$DIR/AnimatedMorphCube/AnimatedMorphCube.gltf" 0
for a in Individuals TheWave Pulse; do
    ref "MorphStressTest $a" "$DIR/MorphStressTest/MorphStressTest.gltf" $a
done
ref "SimpleMorph" "$DIR/SimpleMorph/SimpleMorph.gltf" 0
