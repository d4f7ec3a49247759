#!/usr/bin/env python3
"""Educational decoder for the meshlift bitstream, format versions 1 to 9.

Written from spec/format.md alone (plus the conformance vectors in spec/vectors/),
section by section, to check that the written specification is complete.  Each
function names the section of format.md it implements.  It is meant to be clear,
not fast: every segment is decoded whole (no streaming), every coordinate is
transformed on its own.

Usage:
    python3 spec/reference_decoder.py FILE.mlf [--mesh MESH.mlf] [--grid OUT.grid] [--positions OUT.f32]
    python3 spec/reference_decoder.py --check-vectors spec/vectors
    python3 spec/reference_decoder.py --check-invalid tests/vectors/invalid

--mesh MESH.mlf gives the CONN payload of the stream MESH.mlf to a stream whose CONN
is method 2 (version 9, section 4.5: it names another stream's CONN payload by its
size and hash); without it such a stream stops at CONN (it needs its mesh).  In
--check-vectors, a vector NAME.mlf with a file NAME.mesh (holding the name of
another vector, e.g. "v31_v7_perm_first_use") is decoded with that vector's CONN
payload, and must stop at CONN without it.

Exit status 0 on success, 1 on an invalid/unsupported stream (the message gives the
byte offset in the file and the rule violated) or on a vector mismatch, 2 on usage
errors.

Standard library only.

Points where format.md (draft of 2026-12-12) is ambiguous or seems wrong, and
what this decoder assumes (all 10 vectors pass with these choices):
  - 8, normalize: a single "if range < 2^24" step, as written.  With 15-bit
    probabilities (p in [31, 32737]) one step can leave range < 2^24 and range
    can then collapse to 0; a "while" loop is probably meant.  The vectors never
    let range fall below 2^24, so they pass either way (NORMALIZE_LOOP).
  - 8: the first byte of the coded data is shifted out of code and ignored;
    nothing requires it to be 0 (an LZMA-style encoder always writes 0).
  - 1: non-minimal varints are accepted (not forbidden).
  - 4: a CONN method other than 0 (or 1 from version 2, or 2 from version 9) is
    reported as unsupported.
  - 4.2 - 4.4 (method 1, added later): active lists are plain Python lists and the
    ranks of 4.4 are counted by scanning, O(n) per step instead of the O(log n) the
    text suggests; the part's first byte must be 0, as 4.2 says; reading past a
    part's end stops decoding at once.
  - 5/7: with K > 0, a segment may end before local index K-1 (the flag is only
    required at K-1); with K = 0, a last-of-segment flag on an earlier GOP is
    accepted as a segment boundary.
  - 11: a clamped sample is used clamped by the later steps and levels.
  - 12: the binary64 product is exact only for |g| < 2^29, not for every
    |g| < 2^31; separate multiply and add (no FMA) are used.
  - 13: on an error, the frames of every complete segment are delivered.
  - 4.4 (version 4's candidate and near lists, added from the section's text):
    both lists are built afresh for every triangle by scanning, O(cache + valence).
  - 14 (version 3, the basis mode; added from the section's text): the
    reconstruction sums in Python's unbounded integers and reduces modulo 2^64
    once, which the text allows (the order of the terms does not matter).
  - 14.6 (version 5, the mixed mode; added from the section's text): a lifting
    segment is "open" while this decoder holds GOPs of it (seg_local > 0); the
    segment-start flag must be set exactly when none is open.
  - 14.3.1 (version 6, the 16-bit form 1; added from the section's text): the
    sums are taken in Python's unbounded integers and reduced modulo 2^32 once
    (the text allows any order).  G is checked right after the vector table (it
    needs only E, u and h), every |W| once the basis is decoded, before the
    coefficients; an invalid segment is refused whichever rule it breaks first.
  - 4.4 (version 7's vertex lists, next_new's successor and the rotation's rank
    context; added from the section's text): the lists are built by scanning,
    with Python lists' membership tests (O(64) per entry).
  - 4.5 (version 9's method 2; added from the section's text): the text gives no
    order for its rules and no offset for an error inside the named payload (which
    is another stream's bytes).  This decoder refuses method 2 before version 9
    (unsupported), then a payload of another size than 13 (invalid), then a
    missing payload or one of another size or hash (needs its mesh); it reports
    every error at this stream's CONN payload offset, one inside the named payload
    with its offset there in the message.  The text says the payload "should"
    come from a stream with this stream's V, T and HEAD flags; this decoder is
    given the bytes alone, so it cannot tell: it decodes them by this stream's V,
    T and flags, and a payload that does not fit them is invalid (the C decoder,
    given a mesh of other V, T or flags, reports that the stream needs its mesh).
"""

import os
import struct
import sys
import zlib


# ---------------------------------------------------------------------------
# Errors (section 13: "A decoder must detect and report ... never guess")
# ---------------------------------------------------------------------------

class StreamError(Exception):
    """An invalid stream.  offset: byte offset in the file; section: spec section."""

    kind = "invalid stream"

    def __init__(self, offset, section, rule):
        Exception.__init__(self, rule)
        self.offset = offset
        self.section = section
        self.rule = rule

    def __str__(self):
        return "offset %d: %s (format.md section %s): %s" % (
            self.offset, self.kind, self.section, self.rule)


class Unsupported(StreamError):
    """A stream this decoder may not decode (unknown critical chunk, newer
    version, beyond this decoder's limits)."""

    kind = "unsupported"


class Truncated(StreamError):
    """The stream ends inside a chunk or before TAIL."""

    kind = "truncated stream"


class NeedMesh(StreamError):
    """A stream whose CONN names another stream's payload (method 2, section 4.5)
    and that was not given that payload (the C decoder's ML_ERR_NEED_MESH)."""

    kind = "stream needs its mesh"


# ---------------------------------------------------------------------------
# Section 1. Introduction and conventions
# ---------------------------------------------------------------------------

def u8(buf, pos):
    return buf[pos]


def u16(buf, pos):
    return struct.unpack_from("<H", buf, pos)[0]


def u32(buf, pos):
    return struct.unpack_from("<I", buf, pos)[0]


def u64(buf, pos):
    return struct.unpack_from("<Q", buf, pos)[0]


def f32(buf, pos):
    """f32: an IEEE 754 binary32 stored as its u32 bit pattern (returned as a
    Python float, i.e. exactly widened to binary64)."""
    return struct.unpack_from("<f", buf, pos)[0]


def f32_is_finite(buf, pos):
    bits = u32(buf, pos)
    return (bits >> 23) & 0xFF != 0xFF


def read_varint(buf, pos, end, file_offset, section, what):
    """Section 1: unsigned LEB128, at most 5 bytes, value below 2^32 (in a 5th
    byte, bits 4..6 must be 0).  buf[pos:end] is the readable region;
    file_offset is the file offset of buf[0].  Returns (value, new_pos).

    Note: the spec does not forbid non-minimal ("overlong") encodings such as
    80 00 for 0; they are accepted here."""
    value = 0
    start = pos
    for i in range(5):
        if pos >= end:
            raise StreamError(file_offset + start, section,
                              "%s: varint runs past the end of its data" % what)
        byte = buf[pos]
        pos += 1
        if i == 4:
            if byte & 0x80:
                raise StreamError(file_offset + start, section,
                                  "%s: varint longer than 5 bytes" % what)
            if byte & 0x70:
                raise StreamError(file_offset + start, section,
                                  "%s: varint value not below 2^32 "
                                  "(bits 4..6 of the 5th byte must be 0)" % what)
        value |= (byte & 0x7F) << (7 * i)
        if not byte & 0x80:
            return value, pos
    raise AssertionError("unreachable")


def floor_shift(a, s):
    """floor(a / 2^s), mathematical floor also for negative a."""
    return a >> s


# ---------------------------------------------------------------------------
# Section 2. Stream structure: signature and chunks
# ---------------------------------------------------------------------------

SIGNATURE = b"\x8aMLF\r\n\x1a\n"
CRITICAL_V1 = (b"HEAD", b"CONN", b"GOPD", b"TAIL")


def is_type_byte(c):
    return (0x30 <= c <= 0x39) or (0x41 <= c <= 0x5A) or (0x61 <= c <= 0x7A)


def show_type(ctype):
    """A chunk type for messages (it may hold bytes that are not letters or digits)."""
    return "".join(chr(c) if is_type_byte(c) else "\\x%02X" % c for c in ctype)


def is_critical(ctype):
    return 0x41 <= ctype[0] <= 0x5A


def check_signature(data):
    """Section 2: the 8-byte signature."""
    if len(data) < 8:
        if data == SIGNATURE[:len(data)]:
            raise Truncated(len(data), "2", "stream ends inside the signature")
        raise StreamError(0, "2", "bad signature")
    if data[:8] != SIGNATURE:
        for i in range(8):
            if data[i] != SIGNATURE[i]:
                raise StreamError(i, "2", "bad signature (byte %d is 0x%02X, expected 0x%02X)"
                                  % (i, data[i], SIGNATURE[i]))


def read_chunks(data, limits):
    """Section 2: split the stream after the signature into chunks.

    Yields (offset, type, payload_offset, payload) for each chunk with a valid
    CRC and valid type bytes, in file order.  Truncation, CRC and type-byte
    errors are raised as they are met, so the caller has processed all earlier
    chunks by then."""
    pos = 8
    n = len(data)
    while pos < n:
        if n - pos < 8:
            raise Truncated(pos, "2", "stream ends inside a chunk header")
        length = u32(data, pos)
        ctype = bytes(data[pos + 4:pos + 8])
        if length > limits.max_payload:
            # Section 13: refuse before allocating memory for it.
            raise Unsupported(pos, "13", "chunk payload of %d bytes exceeds this "
                              "decoder's limit of %d" % (length, limits.max_payload))
        if n - (pos + 8) < length + 4:
            raise Truncated(pos, "2", "stream ends inside chunk %s (payload %d bytes)"
                            % (show_type(ctype), length))
        payload_off = pos + 8
        payload = data[payload_off:payload_off + length]
        crc = u32(data, payload_off + length)
        for i in range(4):
            if not is_type_byte(ctype[i]):
                raise StreamError(pos + 4 + i, "2",
                                  "chunk type byte 0x%02X is not an ASCII letter or digit"
                                  % ctype[i])
        computed = zlib.crc32(ctype + payload) & 0xFFFFFFFF
        if computed != crc:
            raise StreamError(payload_off + length, "2",
                              "CRC mismatch in chunk %s (stored 0x%08X, computed 0x%08X)"
                              % (show_type(ctype), crc, computed))
        yield pos, ctype, payload_off, payload
        pos = payload_off + length + 4


# ---------------------------------------------------------------------------
# Section 3. Chunk HEAD (48 bytes)
# ---------------------------------------------------------------------------

FILTER_NAMES = {0: "[2,0]", 1: "[2,2]", 2: "[4,2]", 3: "[6,2]"}


class Head(object):
    pass


def parse_head(payload, off, limits):
    """Section 3."""
    if len(payload) < 2:
        raise StreamError(off, "3", "HEAD payload too short for format_version")
    h = Head()
    h.format_version = u16(payload, 0)
    if h.format_version > 9:
        raise Unsupported(off, "3", "format_version %d is newer than 9" % h.format_version)
    if h.format_version < 1:
        raise StreamError(off, "3", "format_version must be 1 to 9 (is %d)" % h.format_version)
    if len(payload) != 48:
        raise StreamError(off - 8, "3", "HEAD payload must be 48 bytes (is %d)" % len(payload))
    h.flags = u16(payload, 2)
    h.V = u32(payload, 4)
    h.T = u32(payload, 8)
    h.fps_num = u32(payload, 12)
    h.fps_den = u32(payload, 16)
    h.frame_count = u32(payload, 20)
    h.filter = u8(payload, 24)
    h.N = u8(payload, 25)
    h.grid_bits = u8(payload, 26)
    h.reserved = u8(payload, 27)
    h.K = u32(payload, 28)
    h.origin = (f32(payload, 32), f32(payload, 36), f32(payload, 40))
    h.step = f32(payload, 44)

    def bad(field_off, rule):
        raise StreamError(off + field_off, "3", rule)

    if h.flags & ~3 or (h.format_version < 2 and h.flags != 0):
        bad(2, "HEAD flags: only bits 0 (from version 2) and 1 (from version 8) are defined (flags %d)" % h.flags)
    if h.flags & 2 and (h.format_version < 8 or h.flags & 1):
        bad(2, "HEAD flag bit 1 is defined from version 8, with bit 0 clear (flags %d, version %d)"
            % (h.flags, h.format_version))
    if h.V < 1:
        bad(4, "vertex_count must be >= 1")
    if h.fps_num < 1:
        bad(12, "fps_num must be >= 1")
    if h.fps_den < 1:
        bad(16, "fps_den must be >= 1")
    if h.filter > 3:
        bad(24, "filter must be 0..3 (is %d)" % h.filter)
    if h.N > 8:
        bad(25, "levels must be 0..8 (is %d)" % h.N)
    if not 4 <= h.grid_bits <= 20:
        bad(26, "grid_bits must be 4..20 (is %d)" % h.grid_bits)
    if h.format_version < 3 and h.reserved != 0:
        bad(27, "HEAD reserved byte must be 0 before version 3 (is %d)" % h.reserved)
    if h.reserved > (2 if h.format_version >= 5 else 1):
        raise Unsupported(off + 27, "3", "HEAD mode %d (0 lifting, 1 basis, from version 5 2 mixed "
                          "are defined)" % h.reserved)
    h.mode = h.reserved
    for i in range(3):
        if not f32_is_finite(payload, 32 + 4 * i):
            bad(32 + 4 * i, "origin %s must be finite" % "xyz"[i])
    if not f32_is_finite(payload, 44):
        bad(44, "step must be finite")
    if not h.step > 0:
        bad(44, "step must be > 0 (is %r)" % h.step)
    # Section 13: limits of this decoder (>= the minimum every decoder supports).
    if h.V > limits.max_vertices:
        raise Unsupported(off + 4, "13", "vertex_count %d exceeds this decoder's limit %d"
                          % (h.V, limits.max_vertices))
    if h.T > limits.max_triangles:
        raise Unsupported(off + 8, "13", "triangle_count %d exceeds this decoder's limit %d"
                          % (h.T, limits.max_triangles))
    # Section 14.6: the mixed mode's lifting segments have K GOPs.
    if h.mode == 2 and h.K == 0:
        bad(28, "segment_gops K must be >= 1 in the mixed mode")
    h.G = 1 << h.N
    return h


# ---------------------------------------------------------------------------
# Section 4. Chunk CONN
# ---------------------------------------------------------------------------

def parse_conn(payload, off, head, mesh_conn=None):
    """Section 4.  Returns (coded triangles, output triangles, perm or None): the
    coded list is what the geometry uses (section 9), the output list what a user
    gets; perm maps coded vertices to output vertices.  mesh_conn: the CONN
    payload the application gives for a method 2 CONN (section 4.5), or None."""
    T, V = head.T, head.V
    if len(payload) < 1:
        raise StreamError(off, "4", "CONN payload empty")
    if len(payload) < 5 and payload[0] not in (1, 2):
        raise StreamError(off, "4", "CONN payload too short for method and raw_size")
    method = u8(payload, 0)
    if method == 1 and head.format_version >= 2:
        return parse_conn_valence(payload, off, head)
    if method == 2 and head.format_version >= 9:
        return parse_conn_named(payload, off, head, mesh_conn)
    if method != 0:
        raise Unsupported(off, "4", "CONN method %d (0, 1 from version 2 and 2 from version 9 "
                          "are defined; this stream is version %d)" % (method, head.format_version))
    if head.flags & 3:
        raise StreamError(off, "4.1", "HEAD flag bit %d is set with CONN method 0" % (0 if head.flags & 1 else 1))
    raw_size = u32(payload, 1)
    if not 3 * T <= raw_size <= 15 * T:
        raise StreamError(off + 1, "4", "raw_size %d not in [3T, 15T] = [%d, %d]"
                          % (raw_size, 3 * T, 15 * T))
    # zlib stream (RFC 1950) inflating to exactly raw_size bytes, ending exactly
    # at the payload's end.
    d = zlib.decompressobj()
    try:
        raw = d.decompress(bytes(payload[5:]), raw_size + 1)
        if len(raw) <= raw_size and not d.eof:
            raw += d.flush()
    except zlib.error as e:
        raise StreamError(off + 5, "4", "CONN data is not a valid zlib stream (%s)" % e)
    if len(raw) != raw_size:
        raise StreamError(off + 5, "4", "CONN data inflates to %s bytes, raw_size is %d"
                          % ("more than %d" % raw_size if len(raw) > raw_size else len(raw),
                             raw_size))
    if not d.eof:
        raise StreamError(off + 5, "4", "CONN zlib stream is incomplete")
    if d.unused_data:
        raise StreamError(off + len(payload) - len(d.unused_data), "4",
                          "CONN zlib stream ends before the payload's end")
    # 3T zigzag-coded delta varints filling raw_size exactly.  Offsets inside the
    # inflated data cannot be given as file offsets; the CONN data offset is used.
    indices = []
    pos = 0
    prev = 0
    for i in range(3 * T):
        try:
            z, pos = read_varint(raw, pos, len(raw), 0, "4", "CONN index %d" % i)
        except StreamError as e:
            raise StreamError(off + 5, "4", "%s (at inflated byte %d)" % (e.rule, e.offset))
        delta = -(z >> 1) - 1 if (z & 1) else (z >> 1)
        index = prev + delta
        if not 0 <= index < V:
            raise StreamError(off + 5, "4", "triangle index %d (= %d) not in [0, V=%d) "
                              "(at inflated byte %d)" % (i, index, V, pos))
        indices.append(index)
        prev = index
    if pos != raw_size:
        raise StreamError(off + 5, "4", "the 3T varints fill %d of raw_size %d bytes"
                          % (pos, raw_size))
    tris = [tuple(indices[3 * t:3 * t + 3]) for t in range(T)]
    return tris, tris, None


# ---------------------------------------------------------------------------
# Section 4.5. CONN method 2: another stream's connectivity (version 9)
# ---------------------------------------------------------------------------

CONN_NAMED_SIZE = 13


def fnv1a64(data):
    """Section 4.5: FNV-1a, 64 bits, of the named payload's bytes."""
    h = 0xcbf29ce484222325
    for b in bytearray(data):
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def parse_conn_named(payload, off, head, mesh_conn):
    """Section 4.5.  The payload names a CONN payload of method 0 or 1 by its size
    and hash; the stream decodes as if its CONN payload were the named one (given
    by the application as mesh_conn), by this stream's V, T, HEAD flags and
    version (9, whose method 1 is version 8's).  Every error is reported at this
    CONN's payload offset; one inside the named payload gives its offset there."""
    if len(payload) != CONN_NAMED_SIZE:
        raise StreamError(off, "4.5", "a method 2 CONN payload must be exactly %d bytes (is %d)"
                          % (CONN_NAMED_SIZE, len(payload)))
    size = u32(payload, 1)
    hash_ = u64(payload, 5)
    if mesh_conn is None:
        raise NeedMesh(off, "4.5", "CONN method 2 names another stream's CONN payload (%d bytes, "
                       "FNV-1a 0x%016X) and none was given (--mesh MESH.mlf)" % (size, hash_))
    got_hash = fnv1a64(mesh_conn)
    if len(mesh_conn) != size or got_hash != hash_:
        raise NeedMesh(off, "4.5", "the CONN payload given (%d bytes, FNV-1a 0x%016X) is not the "
                       "one CONN method 2 names (%d bytes, FNV-1a 0x%016X)"
                       % (len(mesh_conn), got_hash, size, hash_))
    if len(mesh_conn) >= 1 and mesh_conn[0] == 2:
        raise StreamError(off, "4.5", "the named CONN payload is of method 2 (it must be 0 or 1)")
    try:
        return parse_conn(mesh_conn, 0, head)
    except StreamError as e:
        raise type(e)(off, e.section, "in the named CONN payload (its byte %d): %s"
                      % (e.offset, e.rule))


# ---------------------------------------------------------------------------
# Section 4.2 - 4.4. CONN method 1: valence coding and the permutation
# ---------------------------------------------------------------------------

class CState(object):
    """Section 4.2: an adaptive bit of CONN (probability p of a 0, count n)."""
    __slots__ = ("p", "n")

    def __init__(self):
        self.p = 16384
        self.n = 0


def cstates(count):
    return [CState() for _ in range(count)]


class ConnPart(object):
    """One range-coded part of a method 1 CONN (section 4.2)."""

    def __init__(self, data, file_offset, what):
        if len(data) < 1 or data[0] != 0:
            raise StreamError(file_offset, "4.2", "the %s part must start with a 0 byte" % what)
        self.rc = RangeDecoder(data, file_offset)
        self.what = what
        self.file_offset = file_offset

    def invalid(self, rule):
        raise StreamError(self.rc.offset(), "4", "CONN %s part: %s" % (self.what, rule))

    def past_end(self):
        if self.rc.pos > len(self.rc.data):
            self.invalid("read past the end of the part")

    def cbit(self, s):
        rc = self.rc
        bound = (rc.range >> 15) * s.p
        if rc.code < bound:
            rc.range = bound
            bit = 0
        else:
            rc.code -= bound
            rc.range -= bound
            bit = 1
        rc.normalize()
        self.past_end()
        shift = min(7, (s.n + 1).bit_length())      # 1 + floor(log2(n + 1))
        if bit == 0:
            s.p += (32768 - s.p) >> shift
        else:
            s.p -= s.p >> shift
        s.p = min(max(s.p, 32), 32736)
        if s.n < 63:
            s.n += 1
        return bit

    def eg(self, P, mx):
        k = 0
        while self.cbit(P[min(k, 23)]) == 1:
            k += 1
            if k > 31:
                self.invalid("Exp-Golomb prefix longer than 31")
        v = ((1 << k) | self.rc.decode_bypass_bits(k)) - 1
        self.past_end()
        if v > mx:
            self.invalid("value %d above its maximum %d" % (v, mx))
        return v

    def signed(self, Z, S, M, lo, hi):
        if hi >= 0:
            if lo == 0 and hi == 0:
                return 0
            if self.cbit(Z) == 0:
                return 0
        if lo < 0 and hi > 0:
            neg = self.cbit(S)
        else:
            neg = 1 if lo < 0 else 0
        m = self.eg(M, -lo - 1 if neg else hi - 1) + 1
        return -m if neg else m

    def finish(self):
        self.rc.finish()


class Occ(object):
    """Section 4.3: an occurrence of vertex v with `free` unconquered edges."""
    __slots__ = ("v", "free", "alive")

    def __init__(self, v, free):
        self.v = v
        self.free = free
        self.alive = True


class AList(object):
    """A cyclic active list (a Python list in cyclic order) and its focus."""

    def __init__(self, occs, focus):
        self.occ = occs
        self.focus = focus

    def idx(self, o):
        for i, x in enumerate(self.occ):
            if x is o:
                return i
        raise AssertionError("occurrence not on its list")

    def next(self, o, steps=1):
        return self.occ[(self.idx(o) + steps) % len(self.occ)]

    def prev(self, o):
        return self.occ[(self.idx(o) - 1) % len(self.occ)]


def decode_valence_part(part, V, T):
    """Section 4.3.  Returns (coded triangle list, number of real vertices)."""
    ADD, SPLIT, MERGE = 0, 1, 2
    st = dict(more=CState(), op=CState(), merge=CState(), dummy=CState(),
              val=[cstates(12) for _ in range(10)], val_esc=cstates(24), dval=cstates(24),
              off=cstates(24), side=CState(), fa=cstates(24), stack=cstates(24), pos=cstates(24))
    out = []
    valence = {}           # vertex -> valence; real vertices are ints, dummies ("d", k)
    counts = dict(R=0, D=0, Td=0)
    stack = []             # lists, the top last

    def is_dummy(x):
        return isinstance(x, tuple)

    def new_real(val):
        if counts["R"] == V:
            part.invalid("more than V = %d real vertices" % V)
        x = counts["R"]
        counts["R"] += 1
        valence[x] = val
        return x

    def new_dummy(val):
        if counts["D"] >= V // 3:
            part.invalid("more than floor(V / 3) dummy vertices")
        x = ("d", counts["D"])
        counts["D"] += 1
        valence[x] = val
        return x

    def emit(a, b, c):
        if a == b or b == c or a == c:
            part.invalid("a triangle repeats a vertex")
        if is_dummy(a) or is_dummy(b) or is_dummy(c):
            counts["Td"] += 1
            if counts["Td"] > V:
                part.invalid("more than V dummy triangles")
        else:
            if len(out) == T:
                part.invalid("more than T = %d triangles" % T)
            out.append((a, b, c))

    def ctx(a, b):
        return min(max(a + b, 8), 16) - 8

    def gate_ctx(f, n):
        if is_dummy(f.v) or is_dummy(n.v):
            return 9
        return ctx(valence[f.v], valence[n.v])

    def valence_symbol(c):
        k = 0
        while k < 12 and part.cbit(st["val"][c][k]) == 1:
            k += 1
        if k == 12:
            k = 12 + part.eg(st["val_esc"], max(T - 13, 0))
        if T == 0 or k > T - 1:
            part.invalid("valence %d above T + 2" % (k + 3))
        return k + 3

    def resolve(L, C):
        W = list(reversed(C))          # C[0] on top (the end of the Python list)
        while W:
            o = W.pop()
            if not o.alive or o.free != 0:
                continue
            p = L.prev(o)
            n = L.next(o)
            if len(L.occ) == 3:
                if p.free != 0 or n.free != 0:
                    part.invalid("a list of three with a full and a non-full occurrence")
                emit(o.v, n.v, p.v)
                for x in L.occ:
                    x.alive = False
                L.occ = []
                return
            if p.free == 0 or n.free == 0:
                part.invalid("two neighbouring full occurrences")
            emit(o.v, n.v, p.v)
            L.occ.remove(o)
            o.alive = False
            p.free -= 1
            n.free -= 1
            if L.focus is o:
                L.focus = n if n.free < p.free else p
            W.append(n)
            W.append(p)

    cur = [None]

    def next_list():
        if cur[0] is not None and not cur[0].occ:
            cur[0] = stack.pop() if stack else None

    def free_symbol(w):
        if w.free < 2:
            part.invalid("the third vertex's occurrence has fewer than 2 free edges")
        return 0 if w.free == 2 else part.eg(st["fa"], w.free - 2)

    while part.cbit(st["more"]) == 1:
        d0 = valence_symbol(ctx(6, 6))
        d1 = valence_symbol(ctx(d0, 6))
        d2 = valence_symbol(ctx(d0, d1))
        a, b, c = new_real(d0), new_real(d1), new_real(d2)
        emit(a, b, c)
        oa, ob, oc = Occ(a, d0 - 2), Occ(b, d1 - 2), Occ(c, d2 - 2)
        cur[0] = AList([oa, oc, ob], oa)
        while cur[0] is not None:
            L = cur[0]
            f = L.focus
            n = L.next(f)
            can_split = len(L.occ) >= 5
            can_merge = len(stack) > 0
            op = ADD
            if (can_split or can_merge) and part.cbit(st["op"]) == 1:
                if can_split and can_merge:
                    op = MERGE if part.cbit(st["merge"]) == 1 else SPLIT
                else:
                    op = MERGE if can_merge else SPLIT
            if op == ADD:
                if part.cbit(st["dummy"]) == 1:
                    w = new_dummy(part.eg(st["dval"], max(V - 3, 0)) + 3)
                else:
                    w = new_real(valence_symbol(gate_ctx(f, n)))
                emit(f.v, n.v, w)
                L.occ.insert(L.idx(f) + 1, Occ(w, valence[w] - 2))
                f.free -= 1
                n.free -= 1
                resolve(L, [f, n])
                next_list()
                continue
            if op == SPLIT:
                M = len(L.occ) - 4
                m = part.eg(st["off"], (M - 1) // 2)
                s = part.cbit(st["side"]) if 2 * m + 1 != M else 0
                u = M - 1 - m if s == 1 else m
                w = L.next(n, u + 2)
                K = None
            else:
                h = 0 if len(stack) == 1 else part.eg(st["stack"], len(stack) - 1)
                K = stack[len(stack) - 1 - h]
                p = part.eg(st["pos"], len(K.occ) - 1)
                w = K.next(K.focus, p)
            fa = free_symbol(w)
            owner = L if K is None else K
            x = owner.prev(w)
            mw = w.free
            emit(f.v, n.v, w.v)
            wb = Occ(w.v, mw - 2 - fa)
            w.free = fa
            if K is None:
                # L = (... p f n ... x w y ...) -> A = (f w y ... p), B = (n ... x wb)
                i_f = L.idx(f)
                seq = L.occ[i_f:] + L.occ[:i_f]          # f n ... x w y ... p
                i_w = seq.index(w)
                A = AList([f] + seq[i_w:], f)
                B = AList(seq[1:i_w] + [wb], n)
                f.free -= 1
                n.free -= 1
                resolve(A, [f, w])
                resolve(B, [n, wb])
                if A.occ and B.occ:
                    if len(B.occ) < len(A.occ):
                        cur[0] = B
                        stack.append(A)
                    else:
                        cur[0] = A
                        stack.append(B)
                else:
                    cur[0] = A if A.occ else B
                next_list()
            else:
                # L = (... p f n ...), K = (... x w y ...) -> (... p f w y ... x wb n ...)
                i_f = L.idx(f)
                seqL = L.occ[i_f + 1:] + L.occ[:i_f + 1]   # n ... p f
                i_w = K.idx(w)
                seqK = K.occ[i_w:] + K.occ[:i_w]           # w y ... x
                L.occ = seqL + seqK + [wb]
                stack.remove(K)
                f.free -= 1
                n.free -= 1
                resolve(L, [f, w, wb, n])
                next_list()
    if len(out) != T:
        part.invalid("%d triangles decoded, T = %d" % (len(out), T))
    return out, counts["R"]


def decode_permutation_part(part, V, T, D, version, triangles=True):
    """Section 4.4.  Returns (perm, output triangle list); without triangles (HEAD
    flag bit 1) the part ends after the vertices and the list is D renumbered."""
    st = dict(vmodel=CState(), isn=cstates(4), idx=[cstates(24) for _ in range(8)],
              vz=CState(), vs=CState(), vm=cstates(24), adj=cstates(4), e2=cstates(4),
              e1=cstates(4), r0=cstates(3), r2=cstates(3), newv=CState(), tz=CState(),
              ts=CState(), tm=cstates(24), ci=[cstates(24) for _ in range(6)],
              # version 4: the candidate and near lists
              chit=cstates(4), cpre=cstates(7), csuf=[cstates(64) for _ in range(7)],
              nhit=cstates(4), npre=cstates(7), nsuf=[cstates(64) for _ in range(7)],
              cslot=[[cstates(24) for _ in range(6)] for _ in range(4)],
              cr0=[[cstates(3) for _ in range(4)] for _ in range(4)],
              cr2=[[cstates(3) for _ in range(4)] for _ in range(4)],
              # version 7: the vertex lists, next_new's successor
              whit=CState(), wpre=cstates(7), wsuf=[cstates(64) for _ in range(7)], succ=CState())
    nbr = [set() for _ in range(V)]
    for (a, b, c) in D:
        for x, y in ((a, b), (b, c), (c, a)):
            nbr[x].add(y)
            nbr[y].add(x)
    nbr = [sorted(s) for s in nbr]

    def position(pre, suf, mx):
        # Exp-Golomb: prefix cut at floor(log2(mx + 1)) ones, adaptive suffix
        kmax = (mx + 1).bit_length() - 1
        k = 0
        while k < kmax and part.cbit(pre[k]) == 1:
            k += 1
        n = 1
        for _ in range(k):
            n = 2 * n + part.cbit(suf[k][n])
        if n - 1 > mx:
            part.invalid("list position %d above its maximum %d" % (n - 1, mx))
        return n - 1
    perm = [None] * V
    if part.cbit(st["vmodel"]) == 0:
        taken = [False] * V
        Q = []
        for i in range(V):
            ref = 0
            if i > 0:
                u = Q[i - 1]
                C = [x for x in nbr[u] if not taken[x]]
                if C and part.cbit(st["isn"][min(len(C), 4) - 1]) == 1:
                    q = C[part.eg(st["idx"][min(len(C), 8) - 1], len(C) - 1)]
                    Q.append(q)
                    taken[q] = True
                    continue
                R = []                      # version 7: the recent list
                for b in range(2, min(17, i) + 1) if version >= 7 else ():
                    for x in nbr[Q[i - b]]:
                        if not taken[x] and x not in R and len(R) < 64:
                            R.append(x)
                if R and part.cbit(st["whit"]) == 1:
                    j = position(st["wpre"], st["wsuf"], 63)
                    if j >= len(R):
                        part.invalid("recent-list position %d past the list's %d entries" % (j, len(R)))
                    q = R[j]
                    Q.append(q)
                    taken[q] = True
                    continue
                ref = sum(1 for x in range(u) if not taken[x])
            r = ref + part.signed(st["vz"], st["vs"], st["vm"], -ref, V - i - 1 - ref)
            free = [x for x in range(V) if not taken[x]]
            q = free[r]
            Q.append(q)
            taken[q] = True
        for i, q in enumerate(Q):
            perm[q] = i
    else:
        used = [False] * V
        prev = 0
        for t in range(V):
            N = []                          # version 7: the near list
            for u in reversed(nbr[t]) if version >= 7 else ():
                if u >= t:
                    continue
                for w in (perm[u] + 1, perm[u] - 1):
                    if 0 <= w < V and not used[w] and w not in N and len(N) < 64:
                        N.append(w)
            if N and part.cbit(st["whit"]) == 1:
                j = position(st["wpre"], st["wsuf"], 63)
                if j >= len(N):
                    part.invalid("near-list position %d past the list's %d entries" % (j, len(N)))
                perm[t] = N[j]
                used[perm[t]] = True
                prev = perm[t]
                continue
            ref = sum(1 for x in range(prev) if not used[x])
            r = ref + part.signed(st["vz"], st["vs"], st["vm"], -ref, V - t - 1 - ref)
            free = [x for x in range(V) if not used[x]]
            perm[t] = free[r]
            used[perm[t]] = True
            prev = perm[t]
    E = [(perm[a], perm[b], perm[c]) for (a, b, c) in D]
    if not triangles:
        return perm, E
    slots = {}
    for k, tri in enumerate(E):
        for c in range(3):
            slots.setdefault(tri[c], []).append((tri[(c + 1) % 3], 3 * k + c))
    for a in slots:
        slots[a].sort()
    unused = [True] * T

    def find(y, x):
        for (nxt, kc) in slots.get(y, []):
            if nxt == x:
                return kc
        return None

    def has_unused(v):
        return any(unused[kc // 3] for (nxt, kc) in slots.get(v, []))

    out = []
    seen = [False] * V
    prev_e, prev_a, next_new = 3, 0, 0
    path = 2            # 0 neighbour, 1 candidate list, 2 first corner, 3 near list
    cache = []          # version 4: recent vertices with unused triangles, the latest first
    recent = []         # version 4: the corners of the last 4 output triangles, the latest first
    for i in range(T):
        chosen = None
        e = 3
        prev_path, path = path, 2
        if i > 0:
            q = out[i - 1]
            s = []
            for j in range(3):
                kc = find(q[(j + 1) % 3], q[j])
                s.append(kc if kc is not None and unused[kc // 3] else None)
            if any(x is not None for x in s) and part.cbit(st["adj"][prev_e]) == 1:
                e = 2 if part.cbit(st["e2"][prev_e]) == 1 else part.cbit(st["e1"][prev_e])
                if s[e] is None:
                    part.invalid("no unused neighbour across edge %d" % e)
                k, c = s[e] // 3, s[e] % 3
                rot = 0 if part.cbit(st["r0"][e]) == 0 else (2 if part.cbit(st["r2"][e]) == 1 else 1)
                chosen = (k, (c + rot) % 3)
                path = 0
        if chosen is None and version >= 4:
            nn = next_new < V and not seen[next_new]
            L = ([next_new] if nn else []) + cache
            N, considered = [], set()
            for r in recent:
                for d in (1, -1, 2, -2):
                    w = r + d
                    if 0 <= w < V and w not in considered:
                        considered.add(w)
                        if has_unused(w):
                            N.append(w)
            u = None
            if L and part.cbit(st["chit"][prev_path]) == 1:
                j = position(st["cpre"], st["csuf"], len(L) - 1)
                u, path = L[j], 1
                kind = 0 if nn and j == 0 else (1 if j == (1 if nn else 0) else 2)
            elif N and part.cbit(st["nhit"][prev_path]) == 1:
                j = position(st["npre"], st["nsuf"], len(N) - 1)
                u, path, kind = N[j], 3, 3
            if u is not None:
                U = [kc for (nxt, kc) in slots.get(u, []) if unused[kc // 3]]
                if not U:
                    part.invalid("vertex %d has no unused triangle" % u)
                kc = None
                if version >= 7 and kind == 0 and u + 1 < V:
                    x = find(u, u + 1)      # next_new's triangle towards next_new + 1
                    if x is not None and unused[x // 3] and part.cbit(st["succ"]) == 1:
                        kc = x
                if kc is None:
                    kc = U[part.eg(st["cslot"][kind][min(len(U), 6) - 1], len(U) - 1)]
                k, c = kc // 3, kc % 3
                sctx = int(seen[E[k][(c + 1) % 3]]) + 2 * int(seen[E[k][(c + 2) % 3]])
                g = 0
                if version >= 7:            # the anchor's rank among the corners
                    g = int(E[k][c] > E[k][(c + 1) % 3]) + int(E[k][c] > E[k][(c + 2) % 3])
                if part.cbit(st["cr0"][kind][sctx][g]) == 0:
                    rot = 0
                else:
                    rot = 2 if part.cbit(st["cr2"][kind][sctx][g]) == 1 else 1
                chosen = (k, (c + rot) % 3)
        if chosen is None:
            e = 3
            if version <= 3 and next_new < V and part.cbit(st["newv"]) == 1:
                a = next_new
            else:
                a = prev_a + part.signed(st["tz"], st["ts"], st["tm"], -prev_a, V - 1 - prev_a)
            U = [kc for (nxt, kc) in slots.get(a, []) if unused[kc // 3]]
            if not U:
                part.invalid("vertex %d has no unused triangle" % a)
            kc = U[part.eg(st["ci"][min(len(U), 6) - 1], len(U) - 1)]
            chosen = (kc // 3, kc % 3)
        k, c = chosen
        tri = (E[k][c], E[k][(c + 1) % 3], E[k][(c + 2) % 3])
        unused[k] = False
        out.append(tri)
        for v in tri:
            if not seen[v]:
                seen[v] = True
                next_new = v + 1
        prev_e, prev_a = e, tri[0]
        if version >= 4:
            for v in (tri[2], tri[1], tri[0]):
                if v in cache:
                    cache.remove(v)
                if has_unused(v):
                    cache.insert(0, v)
                    del cache[64:]
            recent = list(tri) + recent[:9]
    return perm, out


def parse_conn_valence(payload, off, head):
    """Section 4.2.  Returns (coded triangles, output triangles, perm or None)."""
    V, T = head.V, head.T
    conn_size, pos = read_varint(payload, 1, len(payload), off, "4.2", "CONN conn_size")
    if conn_size > len(payload) - pos:
        raise StreamError(off + 1, "4.2", "conn_size %d is more than the %d bytes that follow"
                          % (conn_size, len(payload) - pos))
    part = ConnPart(payload[pos:pos + conn_size], off + pos, "connectivity")
    coded, _ = decode_valence_part(part, V, T)
    part.finish()
    rest = payload[pos + conn_size:]
    rest_off = off + pos + conn_size
    if head.flags & 1:
        if len(rest) != 0:
            raise StreamError(rest_off, "4.2", "HEAD flag bit 0 is set but a permutation part follows")
        return coded, coded, None
    part = ConnPart(rest, rest_off, "permutation")
    perm, output = decode_permutation_part(part, V, T, coded, head.format_version,
                                           triangles=not head.flags & 2)
    part.finish()
    return coded, output, perm


# ---------------------------------------------------------------------------
# Section 5. Chunk GOPD
# ---------------------------------------------------------------------------

class GopHeader(object):
    pass


def band_order(N):
    """Section 5: LF, then HF_N, HF_{N-1}, ..., HF_1.  LF is encoded as 0, HF_j as j."""
    return [0] + list(range(N, 0, -1))


def parse_gopd_header(payload, off, head, expected_index):
    """Section 5: the fields before the coded data."""
    g = GopHeader()
    if len(payload) < 8:
        raise StreamError(off, "5", "GOPD payload too short (%d bytes)" % len(payload))
    mixed = head.mode == 2
    g.gop_index = u32(payload, 0)
    g.flags = u8(payload, 4)
    g.reserved = u8(payload, 5)
    g.n = u16(payload, 6)
    if mixed and len(payload) < 12:
        raise StreamError(off, "14.6", "mixed-mode GOPD payload too short for first_frame")
    # Section 14.6: the mixed mode's GOPD carries first_frame after frame_count.
    g.first_frame = u32(payload, 8) if mixed else None
    if g.gop_index != expected_index:
        raise StreamError(off, "5", "gop_index %d, expected %d (0 for the first GOPD, "
                          "+1 for each next one; mixed mode: for each GOPD or BSEG)"
                          % (g.gop_index, expected_index))
    allowed = 0x1F if mixed else 0x0F if head.format_version >= 3 else 0x01
    if g.flags & ~allowed & 0xFF:
        raise StreamError(off + 4, "5", "GOPD flags bits %s must be 0 (flags 0x%02X)"
                          % ("5..7" if mixed else "4..7" if head.format_version >= 3 else "1..7", g.flags))
    g.start = bool(g.flags & 16)     # section 14.6: first GOP of its segment
    g.last = bool(g.flags & 1)
    g.temporal = [bool(g.flags & (2 << a)) for a in range(3)]   # version 3: LF modes
    if g.reserved != 0:
        raise StreamError(off + 5, "5", "GOPD reserved byte must be 0 (is %d)" % g.reserved)
    if not 1 <= g.n <= head.G:
        raise StreamError(off + 6, "5", "frame_count %d not in 1..G=%d" % (g.n, head.G))
    if g.n != head.G and not g.last:
        raise StreamError(off + 6, "5", "frame_count %d must equal G=%d unless the "
                          "last-of-segment flag is set" % (g.n, head.G))
    # Step table: for each band in band order, for each axis: varint step, u8 bias.
    g.step = {}
    g.bias = {}
    pos = 12 if mixed else 8
    for b in band_order(head.N):
        for a in range(3):
            name = "step[%s][%s]" % ("LF" if b == 0 else "HF_%d" % b, "xyz"[a])
            s, npos = read_varint(payload, pos, len(payload), off, "5", name)
            if not 1 <= s <= 1 << 24:
                raise StreamError(off + pos, "5", "%s = %d not in 1..2^24" % (name, s))
            pos = npos
            if pos >= len(payload):
                raise StreamError(off + pos, "5", "GOPD payload ends inside the step table")
            bias = payload[pos]
            if bias > 15:
                raise StreamError(off + pos, "5", "bias of %s = %d not in 0..15" % (name, bias))
            pos += 1
            g.step[b, a] = s
            g.bias[b, a] = bias
    g.coded_off = off + pos
    g.coded = bytes(payload[pos:])
    return g


# ---------------------------------------------------------------------------
# Section 6. Chunk TAIL (8 bytes)
# ---------------------------------------------------------------------------

def parse_tail(payload, off, state):
    """Section 6."""
    if len(payload) != 8:
        raise StreamError(off - 8, "6", "TAIL payload must be 8 bytes (is %d)" % len(payload))
    frame_count = u32(payload, 0)
    gop_count = u32(payload, 4)
    # section 14.4: the basis mode counts BSEG chunks; 14.6: the mixed mode both
    seg = {0: "GOPD", 1: "BSEG", 2: "GOPD and BSEG"}[state.head.mode]
    if frame_count != state.total_frames:
        raise StreamError(off, "6", "TAIL frame_count %d != sum of %s frame counts %d"
                          % (frame_count, seg, state.total_frames))
    if state.head.frame_count != 0 and frame_count != state.head.frame_count:
        raise StreamError(off, "6", "TAIL frame_count %d != HEAD frame_count %d"
                          % (frame_count, state.head.frame_count))
    if gop_count != state.gop_count:
        raise StreamError(off + 4, "6", "TAIL gop_count %d != number of %s chunks %d"
                          % (gop_count, seg, state.gop_count))
    if state.head.mode == 0 and state.gop_count > 0 and not state.last_gop_was_last_of_segment:
        raise StreamError(off, "6", "the last GOPD does not have the last-of-segment flag set")
    if state.head.mode == 2 and state.seg_local > 0:
        raise StreamError(off, "14.6", "TAIL while a lifting segment is open (its last GOPD "
                          "lacks the last-of-segment flag)")


# ---------------------------------------------------------------------------
# Section 7. Time structure: frames, GOPs, segments
# ---------------------------------------------------------------------------

def band_lengths(L, N):
    """Section 7: len_j (j = 0..N) and nd_j (j = 1..N; nd[0] unused)."""
    length = [L]
    nd = [0]
    for j in range(1, N + 1):
        nd.append(length[j - 1] // 2)
        length.append(length[j - 1] - length[j - 1] // 2)
    return length, nd


def gop_high_sample_counts(head, g, last, n_g):
    """Section 7: how many high samples of each level j GOP g (local) holds.

    For a GOP that is not its segment's last: 2^(N-j).  For the last one,
    L = g * G + n_g is known and the bound nd_j applies.  Returns a dict j -> count."""
    N = head.N
    counts = {}
    if last:
        L = g * head.G + n_g
        _, nd = band_lengths(L, N)
    for j in range(1, N + 1):
        lo = g << (N - j)
        hi = (g + 1) << (N - j)
        if last:
            hi = min(hi, nd[j])
        counts[j] = hi - lo
        assert counts[j] >= 0
    return counts


# ---------------------------------------------------------------------------
# Section 8. Range decoder
# ---------------------------------------------------------------------------

PROB_INIT = 16384

# Section 8: normalize is a loop ("while range < 2^24"): with 15-bit
# probabilities one decision can shrink range by about 2^10.  (The first draft
# said "if"; this decoder found that; False reproduces the old reading.)
NORMALIZE_LOOP = True


class RangeDecoder(object):
    """Section 8."""

    def __init__(self, data, file_offset):
        self.data = data
        self.file_offset = file_offset
        self.pos = 0
        self.range = 0xFFFFFFFF
        self.code = 0
        for _ in range(5):
            self.code = ((self.code << 8) | self.next_byte()) & 0xFFFFFFFF

    def next_byte(self):
        # Reading past the end of the coded data yields 0 bytes.
        b = self.data[self.pos] if self.pos < len(self.data) else 0
        self.pos += 1
        return b

    def normalize(self):
        if NORMALIZE_LOOP:
            while self.range < (1 << 24):
                self.range = (self.range << 8) & 0xFFFFFFFF
                self.code = ((self.code << 8) | self.next_byte()) & 0xFFFFFFFF
        elif self.range < (1 << 24):
            self.range = (self.range << 8) & 0xFFFFFFFF
            self.code = ((self.code << 8) | self.next_byte()) & 0xFFFFFFFF

    def decode_bit(self, probs, idx):
        """An adaptive bit; probs[idx] is the state p (probability of a 0 is p/32768)."""
        p = probs[idx]
        bound = (self.range >> 15) * p
        if self.code < bound:
            self.range = bound
            probs[idx] = p + ((32768 - p) >> 5)
            bit = 0
        else:
            self.code -= bound
            self.range -= bound
            probs[idx] = p - (p >> 5)
            bit = 1
        self.normalize()
        return bit

    def decode_bypass(self):
        self.range >>= 1
        if self.code >= self.range:
            self.code -= self.range
            bit = 1
        else:
            bit = 0
        self.normalize()
        return bit

    def decode_bypass_bits(self, n):
        """n bypass bits, most significant first."""
        v = 0
        for _ in range(n):
            v = (v << 1) | self.decode_bypass()
        return v

    def offset(self):
        """File offset of the next byte to read (for error messages)."""
        return self.file_offset + min(self.pos, len(self.data))

    def finish(self):
        """After the last coefficient: exactly all bytes read, nothing past."""
        if self.pos != len(self.data):
            if self.pos > len(self.data):
                msg = "range decoder read %d byte(s) past the end of the coded data" % (
                    self.pos - len(self.data))
            else:
                msg = "%d byte(s) of coded data left unread" % (len(self.data) - self.pos)
            raise StreamError(self.file_offset + min(self.pos, len(self.data)), "8",
                              "coded data not consumed exactly: " + msg)


# ---------------------------------------------------------------------------
# Section 9. Coefficient arrays
# ---------------------------------------------------------------------------

class Model(object):
    """Section 9: the adaptive bits of one (band, axis)."""

    def __init__(self):
        self.all_zero = [PROB_INIT]
        self.zero = [PROB_INIT] * 6
        self.sign = [PROB_INIT] * 3
        self.gt1 = [PROB_INIT] * 6
        self.prefix = [[PROB_INIT] * 32 for _ in range(3)]


def context_class(s):
    if s < 3:
        return s
    if s < 5:
        return 3
    if s < 9:
        return 4
    return 5


def class_group(c):
    if c <= 2:
        return 0
    if c <= 4:
        return 1
    return 2


def sign_ctx(prev):
    if prev == 0:
        return 0
    return 1 if prev > 0 else 2


def decode_array(rc, model, n):
    """Section 9: one axis of one coefficient frame, n = V values."""
    if rc.decode_bit(model.all_zero, 0) == 0:
        return [0] * n
    out = [0] * n
    a = 0
    b = 0
    prev = 0
    for i in range(n):
        c = context_class(a + b)
        v = 0
        m = 0
        if rc.decode_bit(model.zero, c) == 1:
            neg = rc.decode_bit(model.sign, sign_ctx(prev))
            m = 1
            if rc.decode_bit(model.gt1, c) == 1:
                L = 0
                prefix = model.prefix[class_group(c)]
                while rc.decode_bit(prefix, L) == 1:
                    L += 1
                    if L >= 30:
                        raise StreamError(rc.offset(), "9", "magnitude prefix length "
                                          "reaches 30 (value %d of the array)" % i)
                m = ((1 << L) | rc.decode_bypass_bits(L)) + 1
                if m >= 1 << 30:
                    raise StreamError(rc.offset(), "9", "magnitude %d >= 2^30" % m)
            v = -m if neg else m
        out[i] = v
        b = a
        a = min(m, 65535)
        prev = v
    return out


# ---------------------------------------------------------------------------
# Section 10. Dequantization
# ---------------------------------------------------------------------------

def dequantize(q, s, bias, err_offset):
    """Section 10: quantized value q of a band/axis with step s and bias."""
    offset = (s * bias) // 16
    if abs(q) > (((1 << 30) - offset) // s):
        raise StreamError(err_offset, "10", "quantized value %d too large for step %d, "
                          "bias %d (|q| > floor((2^30 - offset) / s))" % (q, s, bias))
    if q == 0:
        return 0
    sign = 1 if q > 0 else -1
    return sign * (abs(q) * s + offset)


def earlier_neighbours(V, triangles):
    """Section 9 (version 2): for each vertex v, its mesh neighbours u < v, each once."""
    lists = [set() for _ in range(V)]
    for t in triangles:
        for c in range(3):
            p, q = t[c], t[(c + 1) % 3]
            if p != q:
                lists[max(p, q)].add(min(p, q))
    return [sorted(x) for x in lists]


def predict(earlier, values, v, chain):
    """Section 9 (version 2): the mean of the earlier neighbours' values (by R(n));
    with none, the previous vertex's value for the low band (chain), else 0."""
    nb = earlier[v]
    if not nb:
        return values[v - 1] if chain and v > 0 else 0
    n = len(nb)
    r = (65536 + n // 2) // n                                 # R(n)
    return (sum(values[u] for u in nb) * r + 32768) // 65536   # Python // is floor division


def undo_prediction(earlier, e, chain, offset):
    q = [0] * len(e)
    for v in range(len(e)):
        q[v] = e[v] + predict(earlier, q, v, chain)
        if abs(q[v]) > 1 << 30:
            raise StreamError(offset, "9", "reconstructed |q_%d| = %d exceeds 2^30" % (v, abs(q[v])))
    return q


def lf_temporal(P, s):
    """Section 9 (version 3): the previous GOP's dequantized value P at step s,
    floor((P + floor(s / 2)) / s)."""
    return (P + s // 2) // s


def decode_gop_coefficients(head, gh, local_g, earlier=None, prev_lf=None):
    """Sections 8, 9, 10: decode the coded data of one GOPD.  prev_lf: the
    previous GOP's dequantized LF frame in the segment (None in its first GOP).

    Returns (lf, hf) where lf is one coefficient frame (3V ints, vertex-major)
    and hf[j] is the list of this GOP's coefficient frames of HF_j, in
    increasing k."""
    V, N = head.V, head.N
    # Section 8: the first byte of the coded data must be 0.
    if len(gh.coded) < 1 or gh.coded[0] != 0:
        raise StreamError(gh.coded_off, "8", "the first byte of the coded data must be 0")
    rc = RangeDecoder(gh.coded, gh.coded_off)
    models = {}
    for b in band_order(N):
        for a in range(3):
            models[b, a] = Model()

    # 1. LF. Version 1: differences along the vertex index (running sums);
    #    version 2: residuals of the spatial prediction.
    lf = [0] * (3 * V)
    for a in range(3):
        e = decode_array(rc, models[0, a], V)
        if earlier is not None and gh.temporal[a]:
            # version 3: the spatial prediction gives d_v, then q_v = d_v + t_v
            ds = undo_prediction(earlier, e, True, rc.offset())
            s = gh.step[0, a]
            off_ = s * gh.bias[0, a] // 16
            limit = ((1 << 30) - off_) // s
            qs = []
            for i in range(V):
                q = ds[i] + lf_temporal(prev_lf[3 * i + a], s)
                if abs(q) > limit:
                    raise StreamError(rc.offset(), "10", "LF |q_%d| = %d above floor((2^30 - offset) / step) "
                                      "after the temporal prediction (axis %s)" % (i, abs(q), "xyz"[a]))
                qs.append(q)
        elif earlier is not None:
            qs = undo_prediction(earlier, e, True, rc.offset())
        else:
            qs, q = [], 0
            for i in range(V):
                q += e[i]
                if abs(q) > 1 << 30:
                    raise StreamError(rc.offset(), "9", "LF running sum |q_%d| = %d exceeds 2^30 "
                                      "(axis %s)" % (i, abs(q), "xyz"[a]))
                qs.append(q)
        for i in range(V):
            lf[3 * i + a] = dequantize(qs[i], gh.step[0, a], gh.bias[0, a], rc.offset())

    # 2. High bands in band order, samples in increasing k, axes x, y, z.
    counts = gop_high_sample_counts(head, local_g, gh.last, gh.n)
    hf = {}
    for j in band_order(N)[1:]:
        hf[j] = []
        for _ in range(counts[j]):
            frame = [0] * (3 * V)
            for a in range(3):
                qs = decode_array(rc, models[j, a], V)
                if earlier is not None:
                    qs = undo_prediction(earlier, qs, False, rc.offset())
                s, bias = gh.step[j, a], gh.bias[j, a]
                for i in range(V):
                    frame[3 * i + a] = dequantize(qs[i], s, bias, rc.offset())
            hf[j].append(frame)
    rc.finish()
    return lf, hf


# ---------------------------------------------------------------------------
# Section 11. Inverse temporal lifting
# ---------------------------------------------------------------------------

# filter -> (coefficients c_0..c_{P-1}, sh, update)
FILTERS = {
    0: ((1,), 1, False),            # [2,0]
    1: ((1,), 1, True),             # [2,2]
    2: ((9, -1), 4, True),          # [4,2]
    3: ((150, -25, 3), 8, True),    # [6,2]
}

INT32_MIN = -(1 << 31)
INT32_MAX = (1 << 31) - 1


def clamp32(v):
    return INT32_MIN if v < INT32_MIN else INT32_MAX if v > INT32_MAX else v


def reflect(u, n):
    """Whole-sample symmetric extension of index u into a signal of length n."""
    if n == 1:
        return 0
    p = 2 * (n - 1)
    u = u % p
    if u >= n:
        u = p - u
    return u


def synthesize_level(low, high, m, filt):
    """Section 11, "Synthesis of one level": x[0..m) from s' (low) and d (high)."""
    coeffs, sh, update = FILTERS[filt]
    assert len(low) == m - m // 2 and len(high) == m // 2
    x = [0] * m
    # Undo the update.
    for k in range((m + 1) // 2):
        if update and m > 1:
            l = reflect(2 * k - 1, m)
            r = reflect(2 * k + 1, m)
            x[2 * k] = clamp32(low[k] - ((high[(l - 1) // 2] + high[(r - 1) // 2] + 2) // 4))
        else:
            x[2 * k] = clamp32(low[k])
    # Undo the prediction.
    for k in range(m // 2):
        t = 2 * k + 1
        acc = 1 << (sh - 1)
        for i, c in enumerate(coeffs):
            acc += c * (x[reflect(t - 1 - 2 * i, m)] + x[reflect(t + 1 + 2 * i, m)])
        x[t] = clamp32(high[k] + floor_shift(acc, sh))
    return x


def inverse_transform_segment(head, lf_frames, hf_frames, L):
    """Section 11, "A segment": lf_frames is the list of the segment's LF
    coefficient frames (len_N of them), hf_frames[j] the list of its HF_j frames
    (nd_j of them).  Returns the L frames of grid coordinates (3V ints each)."""
    N = head.N
    length, nd = band_lengths(L, N)
    assert len(lf_frames) == length[N]
    for j in range(1, N + 1):
        assert len(hf_frames[j]) == nd[j]
    out = [[0] * (3 * head.V) for _ in range(L)]
    for c in range(3 * head.V):   # every coordinate independently
        signal = [f[c] for f in lf_frames]
        for j in range(N, 0, -1):
            high = [f[c] for f in hf_frames[j]]
            signal = synthesize_level(signal, high, length[j - 1], head.filter)
        for t in range(L):
            out[t][c] = signal[t]
    return out


# ---------------------------------------------------------------------------
# Section 12. From grid to positions
# ---------------------------------------------------------------------------

def grid_to_positions(head, frame):
    """Section 12: binary64 multiply-add, rounded once to binary32.  Returns the
    packed little-endian f32 bytes of one frame."""
    out = bytearray()
    for i, g in enumerate(frame):
        x = head.origin[i % 3] + float(g) * head.step   # exact product in binary64
        try:
            out += struct.pack("<f", x)                 # round to nearest even
        except OverflowError:
            # Not covered by the spec: a binary64 value beyond the binary32 range.
            # IEEE round-to-nearest gives an infinity.
            out += struct.pack("<f", float("inf") if x > 0 else float("-inf"))
    return bytes(out)


# ---------------------------------------------------------------------------
# Section 13. Decoder requirements and limits; the decoding driver
# ---------------------------------------------------------------------------

class Limits(object):
    """This decoder's limits: the reference decoder's defaults, which are above
    the minimum every decoder must support (V <= 2^20, T <= 2^21, payloads of
    2^26 bytes, N <= 8)."""
    max_vertices = 1 << 22
    max_triangles = 1 << 23
    max_payload = 1 << 28


class DecodeState(object):
    def __init__(self):
        self.head = None
        self.triangles = None
        self.coded_triangles = None
        self.perm = None
        self.earlier = None
        self.seen_conn = False
        self.seen_tail = False
        self.gop_count = 0
        self.total_frames = 0
        self.last_gop_was_last_of_segment = False
        self.segment_ended_early = False
        # the current segment
        self.seg_local = 0
        self.seg_lf = []
        self.seg_hf = {}
        self.frames = []       # every reconstructed frame, in order


def decode_stream(data, limits=None, mesh_conn=None):
    """Decode and validate a whole stream (sections 2..11).

    mesh_conn: the CONN payload (bytes) that a CONN of method 2 names (section
    4.5), given by the application; without it such a stream raises NeedMesh.
    Returns the DecodeState (state.frames holds the grid frames).  On an error,
    raises StreamError with state.frames attached as exc.frames: the frames
    reconstructed before the error (section 13: deliver every frame it could
    reconstruct before reporting a truncation)."""
    if limits is None:
        limits = Limits()
    state = DecodeState()
    try:
        _decode_stream(data, limits, state, mesh_conn)
    except StreamError as e:
        e.frames = state.frames
        e.state = state
        raise
    return state


def _decode_stream(data, limits, state, mesh_conn):
    check_signature(data)
    chunks = read_chunks(data, limits)
    # Section 13, work bound: bytes of the ancillary chunks since the last critical one.
    state.lead_bytes = 0
    # Section 2, order: HEAD first.
    for off, ctype, poff, payload in chunks:
        lead = state.lead_bytes
        state.lead_bytes = 0 if is_critical(ctype) else lead + 12 + len(payload)
        if state.seen_tail:
            # Cannot happen: read_chunks is stopped after TAIL below.
            raise AssertionError
        if state.head is None:
            if ctype != b"HEAD":
                raise StreamError(off, "2", "the first chunk must be HEAD (found %s)"
                                  % ctype.decode("ascii"))
            state.head = parse_head(payload, poff, limits)
            continue
        if ctype == b"HEAD":
            raise StreamError(off, "2", "HEAD repeated")
        elif ctype == b"CONN":
            if state.seen_conn:
                raise StreamError(off, "2", "CONN repeated (exactly one)")
            conn = parse_conn(payload, poff, state.head, mesh_conn)
            state.coded_triangles, state.triangles, state.perm = conn
            state.seen_conn = True
        elif ctype == b"GOPD":
            if not state.seen_conn:
                raise StreamError(off, "2", "GOPD before CONN")
            if state.head.mode == 1:
                raise StreamError(off, "3", "GOPD in a basis-mode stream")
            if state.head.mode == 2 and state.head.format_version < 5:
                raise AssertionError   # parse_head refuses mode 2 before version 5
            decode_gopd(payload, poff, state, 12 + len(payload) + lead)
        elif ctype == b"BSEG" and state.head.format_version >= 3:
            if not state.seen_conn:
                raise StreamError(off, "2", "BSEG before CONN")
            if state.head.mode == 0:
                raise StreamError(off, "3", "BSEG in a lifting-mode stream")
            if state.head.mode == 2 and state.seg_local > 0:
                raise StreamError(off, "14.6", "BSEG inside an open lifting segment")
            if state.segment_ended_early:
                raise StreamError(off, "14.6", "a BSEG follows a lifting segment that ended early "
                                  "(only the stream's last segment may)")
            decode_bseg(payload, poff, state, 12 + len(payload) + lead)
        elif ctype == b"TAIL":
            if not state.seen_conn:
                raise StreamError(off, "2", "TAIL before CONN (CONN missing)")
            parse_tail(payload, poff, state)
            state.seen_tail = True
            end = poff + len(payload) + 4
            if end != len(data):
                raise StreamError(end, "2", "%d byte(s) after TAIL" % (len(data) - end))
            return
        elif is_critical(ctype):
            raise Unsupported(off, "2", "unknown critical chunk %s" % ctype.decode("ascii"))
        else:
            pass   # unknown ancillary chunk: skipped (its CRC was checked)
    # End of data before TAIL.
    if state.head is None:
        raise Truncated(len(data), "2", "stream ends before HEAD")
    if not state.seen_conn:
        raise Truncated(len(data), "2", "stream ends before CONN")
    raise Truncated(len(data), "2", "stream ends before TAIL")


def output_order(frame, perm):
    """Section 4: coded vertex i is output vertex perm[i]."""
    out = [0] * len(frame)
    for i, o in enumerate(perm):
        out[3 * o:3 * o + 3] = frame[3 * i:3 * i + 3]
    return out


def decode_gopd(payload, poff, state, span):
    """Sections 5, 7: one GOPD in its segment; at a segment's last GOP, the
    segment is transformed (section 11) and its frames delivered.  span: the
    chunk's bytes and those of the ancillary chunks just before it (section 13)."""
    head = state.head
    gh = parse_gopd_header(payload, poff, head, state.gop_count)
    # Section 13, work bound.
    if gh.n * (head.V + head.T) > 8192 * span:
        raise StreamError(poff - 8, "13", "GOPD work bound: n_g * (V + T) = %d > 8192 * %d bytes"
                          % (gh.n * (head.V + head.T), span))
    g = state.seg_local
    if head.mode == 2:
        # Section 14.6: the GOP's place, and the segment-start flag exactly when
        # no lifting segment is open.
        if gh.first_frame != state.total_frames:
            raise StreamError(poff + 8, "14.6", "GOPD first_frame %d, expected %d (the frames before it)"
                              % (gh.first_frame, state.total_frames))
        if gh.start != (g == 0):
            raise StreamError(poff + 4, "14.6", "GOPD segment-start flag %s where %s"
                              % ("set" if gh.start else "clear",
                                 "a lifting segment is open" if g else "none is open"))
    # Section 5: if K > 0, the GOP with local index K-1 must have the last flag.
    if head.K > 0 and g == head.K - 1 and not gh.last:
        raise StreamError(poff + 4, "5", "GOP with local index K-1 = %d in its segment "
                          "lacks the last-of-segment flag" % g)
    # Section 5: a segment may end early (before local index K-1, or at all
    # when K = 0) only at the stream's last GOP: after such a GOP only TAIL.
    if state.segment_ended_early:
        raise StreamError(poff, "5", "a GOPD follows a GOP that ended its segment early "
                          "(only the stream's last GOP may)")
    # Section 5 (version 3): the LF temporal modes never in a segment's first GOP.
    if any(gh.temporal) and g == 0:
        raise StreamError(poff + 4, "5", "LF temporal prediction flagged in the first GOP of a segment")
    if head.format_version >= 2 and state.earlier is None:
        state.earlier = earlier_neighbours(head.V, state.coded_triangles)
    lf, hf = decode_gop_coefficients(head, gh, g, state.earlier if head.format_version >= 2 else None,
                                     state.seg_lf[-1] if state.seg_lf else None)
    state.seg_lf.append(lf)
    for j, frames in hf.items():
        state.seg_hf.setdefault(j, []).extend(frames)
    state.gop_count += 1
    state.total_frames += gh.n
    state.last_gop_was_last_of_segment = gh.last
    state.segment_ended_early = gh.last and (head.K == 0 or g + 1 < head.K)
    if gh.last:
        L = g * head.G + gh.n
        for j in range(1, head.N + 1):
            state.seg_hf.setdefault(j, [])
        frames = inverse_transform_segment(head, state.seg_lf, state.seg_hf, L)
        if state.perm is not None:
            frames = [output_order(f, state.perm) for f in frames]
        state.frames.extend(frames)
        state.seg_local = 0
        state.seg_lf = []
        state.seg_hf = {}
    else:
        state.seg_local = g + 1


# ---------------------------------------------------------------------------
# Section 14. Chunk BSEG: basis segments (version 3; form 1 from version 6)
# ---------------------------------------------------------------------------

INT16_MAX = 32767      # 14.3.1: every operand of form 1 fits a signed 16-bit integer


def parse_bseg_form(payload, version, bad):
    """Section 14.1: form and form_shifts, payload bytes 12 and 13 from version 6
    (absent before, where the form is 0).  Returns (form, h, u, table_pos)."""
    if version < 6:
        return 0, 0, 0, 12
    form, shifts = payload[12], payload[13]
    if form > 1:
        bad(12, "14.1", "form %d (0 exact, 1 16-bit are defined)" % form)
    if form == 0 and shifts != 0:
        bad(13, "14.1", "form_shifts must be 0 with form 0 (is %d)" % shifts)
    h, u = shifts & 31, shifts >> 5
    if u > 4:
        bad(13, "14.1", "form 1: u = %d (form_shifts bits 5..7) > 4" % u)
    return form, h, u, 14


def bseg_quantizer(form, u, step, bias):
    """Section 14.2, step 3: (unit, offset, limit) of one vector's coefficients,
    c = sign(q) * (unit * |q| + offset) for q != 0 with |q| <= limit.  Form 0
    dequantizes as section 10 with the step; form 1 counts in units of U = 2^u
    (the step is in the basis, 14.3.1), its limit keeping |c| <= 32767."""
    if form == 0:
        offset = (step * bias) // 16
        return step, offset, ((1 << 30) - offset) // step
    U = 1 << u
    offset = (bias * U) // 16
    return U, offset, (INT16_MAX - offset) // U


def form16_weights(scaled, steps, h, err_offset):
    """Section 14.3.1: W_j[i] = floor((step_j * B'_j[i] + floor(2^h / 2)) / 2^h),
    each |W_j[i]| <= 32767.  Python's integers make the product exact."""
    half = (1 << h) // 2
    weights = []
    for j, row in enumerate(scaled):
        w = [(steps[j] * b + half) >> h for b in row]      # >> on Python ints is the floor
        for i, x in enumerate(w):
            if abs(x) > INT16_MAX:
                raise StreamError(err_offset, "14.3.1", "form 1: |W_%d[%d]| = %d > 32767 "
                                  "(step %d, h %d)" % (j, i, abs(x), steps[j], h))
        weights.append(w)
    return weights


def exact_rounding(E):
    """Section 14.3: r from the sum acc of c_j[v] * B'_j[i] (form 0): the sum plus
    floor(2^E / 2) modulo 2^64, read as signed, over 2^E (floor)."""
    half = (1 << E) // 2

    def r(acc):
        A = (acc + half) % (1 << 64)
        if A >= 1 << 63:
            A -= 1 << 64
        return A >> E
    return r


def form16_rounding(G):
    """Section 14.3.1: r from the sum acc of c_j[v] * W_j[i] (form 1): the sum
    modulo 2^32, read as signed, then floor((A + 2^(G-1)) / 2^G).  The sum of A and
    2^(G-1) is exact here (Python), as the text's "without overflow" asks."""
    def r(acc):
        A = acc % (1 << 32)
        if A >= 1 << 31:
            A -= 1 << 32
        return (A + (1 << (G - 1))) >> G
    return r


def reconstruct_bseg(V, S, mean, coef, basis, rounding):
    """Sections 14.3 and 14.3.1: the segment's S grid frames (coded vertex order).
    basis: B' (form 0) or W (form 1); rounding maps the exact sum over j of
    c_j[v] * basis_j[i] to r (the sum is reduced once, which the text allows: the
    order of the terms does not matter)."""
    k = len(coef)
    gmax = (1 << 24) - 1
    frames = []
    for t in range(S):
        frame = [0] * (3 * V)
        for v in range(V):
            cv = [coef[j][v] for j in range(k)]
            for a in range(3):
                i = a * S + t
                acc = 0
                for j in range(k):
                    acc += cv[j] * basis[j][i]
                g = mean[i] + rounding(acc)
                frame[3 * v + a] = max(-gmax, min(gmax, g))
        frames.append(frame)
    return frames


def decode_bseg(payload, poff, state, span):
    """Section 14: one basis segment, decoded and reconstructed whole."""
    head = state.head
    V = head.V
    size = len(payload)

    def bad(at, section, rule):
        raise StreamError(poff + at, section, rule)

    fixed = 14 if head.format_version >= 6 else 12      # 14.1: form fields from version 6
    if size < fixed:
        bad(0, "14.1", "BSEG payload shorter than its %d fixed bytes" % fixed)
    gop_index = u32(payload, 0)
    first_frame = u32(payload, 4)
    S = u16(payload, 8)
    k = u16(payload, 10)
    if gop_index != state.gop_count:
        bad(0, "14.1", "gop_index %d, expected %d" % (gop_index, state.gop_count))
    if first_frame != state.total_frames:
        bad(4, "14.1", "first_frame %d, expected %d" % (first_frame, state.total_frames))
    if not 1 <= S <= 1024:
        bad(8, "14.1", "frame_count S must be 1..1024 (is %d)" % S)
    if k > 3 * S:
        bad(10, "14.1", "vector_count %d > 3S = %d" % (k, 3 * S))
    form, h, u, pos = parse_bseg_form(payload, head.format_version, bad)
    table = pos
    # 14.4: the work bound
    work = S * (V + head.T) + k * S * V
    if work > 8192 * span:
        bad(-8, "14.4", "BSEG work bound: S(V+T) + kSV = %d > 8192 * %d bytes" % (work, span))
    n = 3 * S
    bits, exps, steps, quant = [], [], [], []
    for j in range(k):
        if pos + 2 > size:
            bad(pos, "14.1", "vector table runs past the payload")
        packed = u16(payload, pos)
        if packed >> 9:
            bad(pos, "14.1", "vector %d: bits 9..15 of packed must be 0" % j)
        b = (packed & 15) + 4
        e = (packed >> 4) & 31
        if b > 16:
            bad(pos, "14.1", "vector %d: b_j = %d > 16" % (j, b))
        step, pos = read_varint(payload, pos + 2, size, poff, "14.1", "step of vector %d" % j)
        if not 1 <= step <= 1 << 24:
            bad(pos, "14.1", "vector %d: step %d outside 1..2^24" % (j, step))
        if pos >= size:
            bad(pos, "14.1", "vector table runs past the payload")
        bias = payload[pos]
        pos += 1
        if bias > 15:
            bad(pos - 1, "14.1", "vector %d: bias %d > 15" % (j, bias))
        bits.append(b)
        exps.append(e)
        steps.append(step)
        quant.append(bseg_quantizer(form, u, step, bias))
    E = max(exps) if k else 0
    for j in range(k):
        if bits[j] + E - exps[j] > 31:
            bad(table, "14.1", "vector %d: b_j + E - e_j = %d > 31" % (j, bits[j] + E - exps[j]))
    G = E + u - h
    if form == 1 and not 1 <= G <= 31:
        bad(13, "14.3.1", "form 1: G = E + u - h = %d + %d - %d = %d outside 1..31" % (E, u, h, G))
    coded = payload[pos:]
    if len(coded) < 1 or coded[0] != 0:
        bad(pos, "14.2", "the first byte of the coded data must be 0")
    rc = RangeDecoder(coded, poff + pos)
    # 14.2.1 the mean trajectory
    mean = [0] * n
    for a in range(3):
        d = decode_array(rc, Model(), S)
        acc = 0
        for t in range(S):
            acc += d[t]
            if abs(acc) > (1 << 24) - 1:
                raise StreamError(rc.offset(), "14.2", "|mean[%d]| > 2^24 - 1" % (a * S + t))
            mean[a * S + t] = acc
    # 14.2.2 the basis
    beta = []
    for j in range(k):
        d = decode_array(rc, Model(), n)
        lim = (1 << (bits[j] - 1)) - 1
        row = [0] * n
        acc = 0
        for i in range(n):
            acc = (0 if i % S == 0 else acc) + d[i]
            if abs(acc) > lim:
                raise StreamError(rc.offset(), "14.2", "|beta_%d[%d]| > 2^(b_j-1) - 1" % (j, i))
            row[i] = acc
        beta.append(row)
    # 14.3: B'; with form 1 the step is folded in (14.3.1), checked before the
    # coefficients are decoded (the rule needs only the basis and the table).
    basis = [[x << (E - exps[j]) for x in beta[j]] for j in range(k)]
    if form == 1:
        basis = form16_weights(basis, steps, h, rc.offset())
    # 14.2.3 the coefficients
    if k and state.earlier is None:
        state.earlier = earlier_neighbours(V, state.coded_triangles)
    coef = []
    for j in range(k):
        e = decode_array(rc, Model(), V)
        unit, offset, lim = quant[j]
        q = [0] * V
        for v in range(V):
            q[v] = e[v] + predict(state.earlier, q, v, j == 0)
            if abs(q[v]) > lim:
                raise StreamError(rc.offset(), "14.2", "vector %d: |q_%d| = %d > %d (form %d)"
                                  % (j, v, abs(q[v]), lim, form))
        coef.append([0 if x == 0 else (1 if x > 0 else -1) * (abs(x) * unit + offset) for x in q])
    rc.finish()
    # 14.3 / 14.3.1 the reconstruction
    frames = reconstruct_bseg(V, S, mean, coef, basis,
                              form16_rounding(G) if form == 1 else exact_rounding(E))
    if state.perm is not None:
        frames = [output_order(f, state.perm) for f in frames]
    state.frames.extend(frames)
    state.gop_count += 1
    state.total_frames += S


# ---------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------

def frames_to_grid_bytes(frames):
    out = bytearray()
    for f in frames:
        out += struct.pack("<%di" % len(f), *f)
    return bytes(out)


def conn_payload_of(data):
    """The CONN payload of a stream (section 2's chunks after the signature): what
    a method 2 CONN of another stream names (section 4.5).  Raises StreamError if
    the stream has none before an invalid chunk or its end."""
    check_signature(data)
    for off, ctype, poff, payload in read_chunks(data, Limits()):
        if ctype == b"CONN":
            return bytes(payload)
    raise StreamError(len(data), "4.5", "the mesh stream has no CONN chunk")


def read_mesh_conn(path):
    """--mesh MESH.mlf: the CONN payload of the stream in that file."""
    with open(path, "rb") as fh:
        data = fh.read()
    return conn_payload_of(data)


def check_vectors(directory):
    """Every NAME.mlf must decode to NAME.grid.  A NAME.mesh file (version 9)
    holds the name of another vector whose CONN payload NAME.mlf's CONN method 2
    names (section 4.5): NAME.mlf is decoded with it, and must stop with NeedMesh
    without it."""
    names = sorted(f[:-4] for f in os.listdir(directory) if f.endswith(".mlf"))
    passed = failed = 0
    for name in names:
        with open(os.path.join(directory, name + ".mlf"), "rb") as fh:
            data = fh.read()
        mesh_conn = None
        mesh_path = os.path.join(directory, name + ".mesh")
        if os.path.exists(mesh_path):
            try:
                with open(mesh_path) as fh:
                    mesh_name = fh.read().strip()
                mesh_conn = read_mesh_conn(os.path.join(directory, mesh_name + ".mlf"))
            except (IOError, StreamError) as e:
                print("%s: MISMATCH (cannot take the CONN payload its .mesh file names: %s)"
                      % (name, e))
                failed += 1
                continue
            try:
                decode_stream(data)
                got = None
            except StreamError as e:
                got = e
            if type(got) is not NeedMesh:
                print("%s: MISMATCH (decoded without %s's CONN payload, expected %s (section 4.5), "
                      "got %s)" % (name, mesh_name, NeedMesh.kind,
                                   "no error" if got is None else got))
                failed += 1
                continue
        grid_path = os.path.join(directory, name + ".grid")
        try:
            with open(grid_path, "rb") as fh:
                expected = fh.read()
        except IOError as e:
            print("%s: MISMATCH (cannot read expected grid: %s)" % (name, e))
            failed += 1
            continue
        try:
            state = decode_stream(data, mesh_conn=mesh_conn)
        except StreamError as e:
            print("%s: MISMATCH (decode error: %s)" % (name, e))
            failed += 1
            continue
        V = state.head.V
        got = frames_to_grid_bytes(state.frames)
        if got == expected:
            print("%s: ok (%d frames%s)" % (name, len(state.frames),
                                            "" if mesh_conn is None else ", with %s's CONN" % mesh_name))
            passed += 1
            continue
        failed += 1
        n_exp = len(expected) // 4
        exp_vals = struct.unpack("<%di" % n_exp, expected[:4 * n_exp])
        got_vals = [v for f in state.frames for v in f]
        for idx in range(min(len(got_vals), len(exp_vals))):
            if got_vals[idx] != exp_vals[idx]:
                print("%s: MISMATCH at frame %d, vertex %d, axis %s (got %d, expected %d)"
                      % (name, idx // (3 * V), (idx // 3) % V, "xyz"[idx % 3],
                         got_vals[idx], exp_vals[idx]))
                break
        else:
            print("%s: MISMATCH in length: decoded %d frames, expected %s"
                  % (name, len(state.frames),
                     "%d frames" % (n_exp // (3 * V)) if n_exp % (3 * V) == 0
                     else "%d bytes" % len(expected)))
    print("%d passed, %d failed" % (passed, failed))
    return 0 if failed == 0 else 1


# Invalid streams (tests/vectors/invalid/MANIFEST): each must fail, as the kind
# of error the C decoder's status names.
INVALID_KIND = {
    "ML_ERR_TRUNCATED": Truncated,
    "ML_ERR_UNSUPPORTED": Unsupported,
    "ML_ERR_LIMIT": Unsupported,
    "ML_ERR_NEED_MESH": NeedMesh,
}


def check_invalid(directory):
    passed = failed = 0
    with open(os.path.join(directory, "MANIFEST")) as fh:
        lines = [l.split() for l in fh if l.strip() and not l.startswith("#")]
    for fields in lines:
        name, status = fields[0], fields[1]
        with open(os.path.join(directory, name + ".mlf"), "rb") as fh:
            data = fh.read()
        want = INVALID_KIND.get(status, StreamError)
        try:
            decode_stream(data)
            got = None
        except StreamError as e:
            got = e
        ok = got is not None and type(got) is want
        if ok:
            passed += 1
        else:
            failed += 1
            print("%s: expected %s (%s), got %s" % (name, want.kind, status,
                                                  "no error" if got is None else got))
    print("invalid vectors: %d passed, %d failed" % (passed, failed))
    return 0 if failed == 0 else 1


def usage():
    sys.stderr.write("usage: %s FILE.mlf [--mesh MESH.mlf] [--grid OUT.grid] [--positions OUT.f32]\n"
                     "       %s --check-vectors DIR\n"
                     "       %s --check-invalid DIR\n" % (sys.argv[0], sys.argv[0], sys.argv[0]))
    return 2


def main(argv):
    if len(argv) == 2 and argv[0] == "--check-vectors":
        return check_vectors(argv[1])
    if len(argv) == 2 and argv[0] == "--check-invalid":
        return check_invalid(argv[1])
    path = None
    grid_out = None
    pos_out = None
    mesh_path = None
    i = 0
    while i < len(argv):
        if argv[i] == "--mesh" and i + 1 < len(argv):
            mesh_path = argv[i + 1]
            i += 2
        elif argv[i] == "--grid" and i + 1 < len(argv):
            grid_out = argv[i + 1]
            i += 2
        elif argv[i] == "--positions" and i + 1 < len(argv):
            pos_out = argv[i + 1]
            i += 2
        elif path is None and not argv[i].startswith("--"):
            path = argv[i]
            i += 1
        else:
            return usage()
    if path is None:
        return usage()
    with open(path, "rb") as fh:
        data = fh.read()
    mesh_conn = None
    if mesh_path is not None:
        try:
            mesh_conn = read_mesh_conn(mesh_path)
        except StreamError as e:
            sys.stderr.write("%s: %s\n" % (mesh_path, e))
            return 1
    error = None
    try:
        state = decode_stream(data, mesh_conn=mesh_conn)
        frames = state.frames
    except StreamError as e:
        error = e
        frames = e.frames
        state = e.state
    # Deliver every frame reconstructed (also before an error, section 13).
    if grid_out is not None:
        with open(grid_out, "wb") as fh:
            fh.write(frames_to_grid_bytes(frames))
    if pos_out is not None and state.head is not None:
        with open(pos_out, "wb") as fh:
            for f in frames:
                fh.write(grid_to_positions(state.head, f))
    if error is not None:
        sys.stderr.write("%s: %s\n" % (path, error))
        if frames:
            sys.stderr.write("%s: %d frame(s) decoded before the error\n" % (path, len(frames)))
        return 1
    h = state.head
    sys.stderr.write("%s: ok: V=%d T=%d frames=%d filter=%s levels=%d K=%d GOPs=%d\n"
                     % (path, h.V, h.T, len(frames), FILTER_NAMES[h.filter], h.N, h.K,
                        state.gop_count))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
