#!/usr/bin/env python3
"""Writes a long PC2 by playing a PC2 back and forth (0, 1, ..., F-1, F-2, ..., 1, 0, 1,
...) until it has N frames: a long animation of real motion for the streaming-memory
test, without keeping a large file anywhere but a temporary folder.

usage: pingpong.py IN.pc2 N OUT.pc2"""
import struct
import sys


def main():
    src, count, dst = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    with open(src, "rb") as f:
        head = f.read(32)
        magic, version, points, start, rate, frames = struct.unpack("<12siiffi", head)
        if magic != b"POINTCACHE2\0" or frames < 1:
            sys.exit("pingpong: %s is not a PC2 with frames" % src)
        size = points * 12
        data = f.read(size * frames)
    # the bounce never repeats the turning frame, so the motion stays continuous
    period = max(1, 2 * frames - 2)
    with open(dst, "wb") as out:
        out.write(struct.pack("<12siiffi", magic, version, points, start, rate, count))
        for i in range(count):
            j = i % period
            if j >= frames:
                j = period - j
            out.write(data[j * size:(j + 1) * size])


if __name__ == "__main__":
    main()
