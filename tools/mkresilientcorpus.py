#!/usr/bin/env python3
"""Seeds of the resilient fuzz target (fuzz/fuzz_resilient.c) made from the decode
corpus's real encodes: each stream intact, with a flipped byte in a GOP chunk's
payload (a CRC mismatch), with a GOP chunk's length field damaged, and with a piece
cut out across two GOP chunks (a lost packet). Usage: tools/mkresilientcorpus.py
[fuzz/corpus]. Writes only files that are missing."""
import os
import struct
import sys

root = sys.argv[1] if len(sys.argv) > 1 else "fuzz/corpus"
src, dst = os.path.join(root, "decode"), os.path.join(root, "resilient")
os.makedirs(dst, exist_ok=True)


def chunks(b):
    pos, out = 8, []
    while pos + 12 <= len(b):
        n = struct.unpack_from("<I", b, pos)[0]
        out.append((pos, n, b[pos + 4:pos + 8]))
        pos += 12 + n
    return out


def put(name, prefix, body):
    path = os.path.join(dst, name)
    if not os.path.exists(path):
        with open(path, "wb") as f:
            f.write(bytes(prefix) + bytes(body))


for name in sorted(os.listdir(src)):
    if not name.startswith("seed-"):
        continue
    b = bytearray(open(os.path.join(src, name), "rb").read())
    gops = [c for c in chunks(b) if c[2] == b"GOPD"]
    put(name + "-intact", [0x12, 40, 200], b)          # pieces of 41 and 201 bytes, CRCs repaired
    if len(gops) < 2:
        continue
    pos, n, _ = gops[1]
    flipped = bytearray(b)
    flipped[pos + 8 + n // 2] ^= 0x20
    put(name + "-crc", [0x03, 0, 6, 90], flipped)     # CRC kept: a mismatch
    lengthy = bytearray(b)
    struct.pack_into("<I", lengthy, pos, n + 977)
    put(name + "-length", [0x01, 17], lengthy)
    if len(gops) >= 3:
        cut_from, cut_to = gops[1][0] + 20, gops[2][0] + 9
        put(name + "-gap", [0x02, 3, 255], b[:cut_from] + b[cut_to:])
