#!/usr/bin/env python3
"""gltf_to_obj.py IN.(gltf|glb) OUT_PREFIX: writes OUT_PREFIX.N.obj, one OBJ per
triangle primitive (mode 4) of the first mesh that has one, with its POSITION values
and index list as stored (a non-indexed primitive: vertices 3t, 3t+1, 3t+2): no welding, so the vertex count is what an engine sends
(vertices split at UV and normal seams stay split). Standard library only."""
import json, os, struct, sys

COMP = {5120: ("b", 1), 5121: ("B", 1), 5122: ("h", 2), 5123: ("H", 2), 5125: ("I", 4), 5126: ("f", 4)}
NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def load(path):
    data = open(path, "rb").read()
    if data[:4] == b"glTF":
        length = struct.unpack_from("<I", data, 8)[0]
        pos, doc, bin_chunk = 12, None, None
        while pos < length:
            clen, ctype = struct.unpack_from("<II", data, pos)
            chunk = data[pos + 8:pos + 8 + clen]
            if ctype == 0x4E4F534A:
                doc = json.loads(chunk.decode("utf-8"))
            elif ctype == 0x004E4942:
                bin_chunk = chunk
            pos += 8 + clen
        buffers = [bin_chunk]
    else:
        doc = json.loads(data.decode("utf-8"))
        base = os.path.dirname(path)
        buffers = [open(os.path.join(base, b["uri"]), "rb").read() for b in doc["buffers"]]
    return doc, buffers


def accessor(doc, buffers, index):
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    fmt, size = COMP[acc["componentType"]]
    n = NCOMP[acc["type"]]
    stride = view.get("byteStride", size * n)
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    buf = buffers[view.get("buffer", 0)]
    return [struct.unpack_from("<%d%s" % (n, fmt), buf, start + i * stride) for i in range(acc["count"])]


def main():
    doc, buffers = load(sys.argv[1])
    written = 0
    for mesh in doc.get("meshes", []):
        for prim in mesh["primitives"]:
            if prim.get("mode", 4) != 4:
                continue
            pos = accessor(doc, buffers, prim["attributes"]["POSITION"])
            if "indices" in prim:
                idx = [i[0] for i in accessor(doc, buffers, prim["indices"])]
            else:
                idx = list(range(len(pos)))      # non-indexed: every three vertices a triangle
            out = "%s.%d.obj" % (sys.argv[2], written)
            with open(out, "w") as fh:
                for p in pos:
                    fh.write("v %.9g %.9g %.9g\n" % p)
                for t in range(len(idx) // 3):
                    fh.write("f %d %d %d\n" % (idx[3 * t] + 1, idx[3 * t + 1] + 1, idx[3 * t + 2] + 1))
            print(out)
            written += 1
        if written:
            break


if __name__ == "__main__":
    main()
