#!/usr/bin/env python3
"""Writes the glTF import harness's seeds, fuzz/corpus/gltf/seed-* (fuzz/fuzz_gltf.c).

Each seed is one byte (bit 0: the harness names the file .glb, else .gltf; bits 1-2:
which further frame it bakes) and a small glTF 2.0 asset whose buffer is embedded
(a data URI, or the .glb's BIN chunk), made here from the specification's layout:
  morph       two triangles, one dense morph target, a LINEAR weights animation
  sparse      the same target as a sparse accessor (no buffer view), STEP keys
  skin        two joints in a hierarchy, u8 JOINTS_0 and float WEIGHTS_0, inverse
              bind matrices, rotation (LINEAR), translation (STEP) and scale
              (CUBICSPLINE) channels
  strip       a TRIANGLE_STRIP with u8 indices, normalized u16 TEXCOORD_0, a
              material, a node matrix, no animation
and the .glb of morph and skin. Usage: tools/mkgltfcorpus.py [repository root].
Deterministic (the same bytes on every run)."""
import base64
import json
import os
import struct
import sys

F32, U8, U16 = 5126, 5121, 5123


class Asset:
    def __init__(self):
        self.bin = bytearray()
        self.views, self.accessors = [], []

    def view(self, data, target=None):
        while len(self.bin) % 4:
            self.bin.append(0)
        v = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if target:
            v["target"] = target
        self.bin += data
        self.views.append(v)
        return len(self.views) - 1

    def accessor(self, fmt, ctype, kind, values, per, **extra):
        data = struct.pack("<" + fmt * len(values), *values)
        a = {"bufferView": self.view(data), "componentType": ctype, "count": len(values) // per, "type": kind}
        a.update(extra)
        self.accessors.append(a)
        return len(self.accessors) - 1

    def floats(self, kind, values, per, **extra):
        return self.accessor("f", F32, kind, values, per, **extra)

    def gltf(self, body, embed=True):
        body = dict(body)
        body["asset"] = {"version": "2.0", "generator": "meshlift mkgltfcorpus"}
        body["bufferViews"] = self.views
        body["accessors"] = self.accessors
        buf = {"byteLength": len(self.bin)}
        if embed:
            buf["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(self.bin)).decode()
        body["buffers"] = [buf]
        return json.dumps(body, separators=(",", ":"), sort_keys=True).encode()

    def glb(self, body):
        js = self.gltf(body, embed=False)
        js += b" " * (-len(js) % 4)
        bn = bytes(self.bin) + b"\0" * (-len(self.bin) % 4)
        total = 12 + 8 + len(js) + 8 + len(bn)
        return (struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<I4s", len(js), b"JSON") + js +
                struct.pack("<I4s", len(bn), b"BIN\0") + bn)


QUAD = [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]


def morph(sparse):
    a = Asset()
    pos = a.floats("VEC3", QUAD, 3, min=[0, 0, 0], max=[1, 1, 0])
    idx = a.accessor("H", U16, "SCALAR", [0, 1, 2, 0, 2, 3], 1)
    if sparse:
        ind = a.view(struct.pack("<BB", 2, 3))
        val = a.view(struct.pack("<6f", 0, 0, 0.5, 0, 0, 0.25))
        a.accessors.append({"componentType": F32, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0.5],
                            "sparse": {"count": 2, "indices": {"bufferView": ind, "componentType": U8},
                                       "values": {"bufferView": val}}})
        tgt = len(a.accessors) - 1
    else:
        tgt = a.floats("VEC3", [0, 0, 0, 0, 0, 0.1, 0, 0, 0.5, 0, 0, 0.25], 3, min=[0, 0, 0], max=[0, 0, 0.5])
    times = a.floats("SCALAR", [0.0, 0.5, 1.0], 1, min=[0.0], max=[1.0])
    weights = a.floats("SCALAR", [0.0, 1.0, 0.25], 1)
    body = {"scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0, "name": "quad"}],
            "meshes": [{"name": "quad", "weights": [0.0],
                        "primitives": [{"attributes": {"POSITION": pos}, "indices": idx, "mode": 4,
                                        "targets": [{"POSITION": tgt}]}]}],
            "animations": [{"name": "wave", "samplers": [{"input": times, "output": weights,
                                                          "interpolation": "STEP" if sparse else "LINEAR"}],
                            "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}]}
    return a, body


def skin():
    a = Asset()
    pos = a.floats("VEC3", QUAD + [0, 2, 0, 1, 2, 0], 3, min=[0, 0, 0], max=[1, 2, 0])
    idx = a.accessor("H", U16, "SCALAR", [0, 1, 2, 0, 2, 3, 3, 2, 5, 3, 5, 4], 1)
    joints = a.accessor("B", U8, "VEC4", [0, 0, 0, 0] * 2 + [0, 1, 0, 0] * 2 + [1, 0, 0, 0] * 2, 4)
    weights = a.floats("VEC4", [1, 0, 0, 0] * 2 + [0.5, 0.5, 0, 0] * 2 + [1, 0, 0, 0] * 2, 4)
    ibm = a.floats("MAT4", [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1,
                            1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1], 16)
    t = a.floats("SCALAR", [0.0, 1.0], 1, min=[0.0], max=[1.0])
    rot = a.floats("VEC4", [0, 0, 0, 1, 0, 0, 0.7071068, 0.7071068], 4)
    tr = a.floats("VEC3", [0, 1, 0, 0, 1.5, 0], 3)
    # CUBICSPLINE: in-tangent, value, out-tangent per key
    sc = a.floats("VEC3", [0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0, 0, 2, 2, 2, 0, 0, 0], 3)
    body = {"scene": 0, "scenes": [{"nodes": [0, 1]}],
            "nodes": [{"mesh": 0, "skin": 0, "name": "body"}, {"name": "root", "children": [2]},
                      {"name": "arm", "translation": [0, 1, 0]}],
            "skins": [{"joints": [1, 2], "inverseBindMatrices": ibm, "skeleton": 1}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": pos, "JOINTS_0": joints, "WEIGHTS_0": weights},
                                        "indices": idx}]}],
            "animations": [{"name": "bend",
                            "samplers": [{"input": t, "output": rot}, {"input": t, "output": tr, "interpolation": "STEP"},
                                         {"input": t, "output": sc, "interpolation": "CUBICSPLINE"}],
                            "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}},
                                         {"sampler": 1, "target": {"node": 2, "path": "translation"}},
                                         {"sampler": 2, "target": {"node": 1, "path": "scale"}}]}]}
    return a, body


def strip():
    a = Asset()
    pos = a.floats("VEC3", QUAD, 3, min=[0, 0, 0], max=[1, 1, 0])
    idx = a.accessor("B", U8, "SCALAR", [0, 1, 3, 2], 1)
    uv = a.accessor("H", U16, "VEC2", [0, 0, 65535, 0, 65535, 65535, 0, 65535], 2, normalized=True)
    body = {"scene": 0, "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0, "matrix": [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 1, 0, 0, 1]}],
            "materials": [{"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1]}}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": pos, "TEXCOORD_0": uv}, "indices": idx,
                                        "mode": 5, "material": 0}]}]}
    return a, body


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "."
    out = os.path.join(root, "fuzz", "corpus", "gltf")
    os.makedirs(out, exist_ok=True)
    seeds = []
    for name, (a, body), sel in (("morph", morph(False), 2), ("sparse", morph(True), 6),
                                 ("skin", skin(), 4), ("strip", strip(), 0)):
        seeds.append((name, bytes([sel]) + a.gltf(body)))
    for name, (a, body), sel in (("morph-glb", morph(False), 3), ("skin-glb", skin(), 7)):
        seeds.append((name, bytes([sel]) + a.glb(body)))
    for name, data in seeds:
        with open(os.path.join(out, "seed-" + name), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
