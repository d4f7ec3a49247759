#!/usr/bin/env python3
"""Turns the benchmark's CSVs into bench/results/summary.md and one rate-distortion
plot per sequence (PNG, matplotlib).

usage: summarize.py --results DIR [--seconds S] [--streaming streaming.csv] [--replay replay.csv] [--mesh mesh.csv] SEQ...

Reads DIR/SEQ.csv (the columns of bench/mlbench.c) for each sequence. Each codec's
curve is reduced to its lower envelope (the points that no cheaper point beats), and
the rate needed for a KG error target is interpolated in log-log between the two
envelope points around it: "<=x" when the cheapest point already meets it, ">x"
when no point reaches it (x the largest rate measured)."""
import argparse
import csv
import math
import os
import platform
import statistics
import struct
import subprocess
import sys

import rd
import plots

TARGETS = (1.0, 0.3, 0.1)

# Curves shown, in table order: key -> (label, all bytes counted?)
CURVES = [
    ("meshlift-auto", "meshlift --mode auto, the CLI's default for files (all bytes)", True),
    ("meshlift", "meshlift --mode lifting [4,2], 4 levels (all bytes)", True),
    ("meshlift-basis", "meshlift --mode basis (all bytes)", True),
    ("meshlift-auto-vo", "meshlift --mode auto --reorder-triangles: triangles in the coder's order (all bytes)", True),
    ("draco-cl10", "Draco per frame, cl 10 = speed 0 (all bytes)", True),
    ("draco-cl7", "Draco per frame, cl 7 = speed 3 (all bytes)", True),
    ("meshopt-frame", "meshoptimizer per frame (all bytes)", True),
    ("meshopt-frame+zstd", "meshoptimizer per frame + zstd -19 (all bytes)", True),
    ("meshopt-delta", "meshoptimizer on frame deltas (all bytes)", True),
    ("meshopt-delta+zstd", "meshoptimizer on frame deltas + zstd -19 (all bytes)", True),
    ("zstd-delta", "zstd -19 on quantized deltas (all bytes)", True),
    ("xz-delta", "xz -9 on quantized deltas (all bytes)", True),
    ("pca-am+conn", "PCA Alexa & Mueller + connectivity (deflated)", True),
    ("pca-kg+conn", "PCA + LPC Karni & Gotsman + connectivity (deflated)", True),
    ("pca-am", "PCA Alexa & Mueller (geometry only)", False),
    ("pca-kg", "PCA + LPC Karni & Gotsman (geometry only)", False),
]
LABEL = {k: l for k, l, _ in CURVES}
FULL = {k for k, _, f in CURVES if f}


def read_rows(path):
    rows = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            for k in ("bytes", "bpvf", "kg_percent", "rmse_over_diag", "max_over_diag", "enc_s", "dec_s",
                      "enc_mvfps", "dec_mvfps", "memcpy_mvfps", "enc_peak_bytes", "dec_peak_bytes",
                      "enc_latency_frames", "dec_latency_frames"):
                r[k] = float(r[k])
            r["p"] = parse_params(r["params"])
            rows.append(r)
    return rows


def read_inputs(path):
    """NAME -> (vertices, frames), from the inputs file run.sh writes."""
    out = {}
    with open(path) as f:
        for line in f:
            parts = line.rstrip("\n").split("|")
            if len(parts) == 3:
                out[parts[0]] = seq_shape(parts[1])
    return out


def seq_shape(path):
    """(V, F) of a .pc2 (its header) or a folder of OBJ frames (file count, and the
    'v' lines of the first); (0, 0) for anything else."""
    try:
        if path.endswith(".pc2"):
            with open(path, "rb") as f:
                h = f.read(32)
            return struct.unpack("<i", h[16:20])[0], struct.unpack("<i", h[28:32])[0]
        if os.path.isdir(path):
            objs = sorted(n for n in os.listdir(path) if n.lower().endswith(".obj"))
            with open(os.path.join(path, objs[0])) as f:
                V = sum(1 for line in f if line.startswith("v "))
            return V, len(objs)
    except (OSError, IndexError, struct.error):
        pass
    return 0, 0


def parse_params(s):
    """'filter=4,2 levels=4 segment=8 q=50' -> dict; bare words map to True."""
    out = {}
    for w in s.split():
        if "=" in w:
            k, v = w.split("=", 1)
            out[k] = v
        else:
            out[w] = True
    return out


def curve_key(r):
    """The curve a row belongs to, or None for rows outside every curve."""
    c, p = r["codec"], r["p"]
    if c == "meshlift":
        if p.get("lossless"):
            return None
        return "meshlift" if p.get("filter") == "4,2" and p.get("levels") == "4" else None
    if c in ("meshlift-basis", "meshlift-auto", "meshlift-auto-vo"):
        return None if p.get("lossless") else c
    if c == "draco":
        return "draco-cl" + p.get("cl", "?")
    return c


def curves_of(rows):
    cur = {}
    for r in rows:
        k = curve_key(r)
        if k:
            cur.setdefault(k, []).append(r)
    return cur


def fmt_rate(v):
    kind, x = v
    if kind is None:
        return "–"
    if kind == "le":
        return "≤%.2f" % x
    if kind == "gt":
        return ">%.1f" % x
    return "%.2f" % x


def ratio_text(ml, peer):
    """meshlift's rate over the best peer's, with the direction of any bound."""
    (mk, mx), (pk, px) = ml, peer
    if mk is None or pk is None:
        return "–"
    if mk == "at" and pk == "at":
        return "%.2f" % (mx / px)
    if mk in ("at", "le") and pk == "gt":
        return "<%.2f" % (mx / px)
    if mk == "gt" and pk in ("at", "le"):
        return ">%.2f" % (mx / px)
    if mk == "le" and pk == "at":
        return "≤%.2f" % (mx / px)
    if mk == "at" and pk == "le":
        return "≥%.2f" % (mx / px)
    return "?"


def best_peer(curves, target):
    """(rate, key) of the cheapest all-bytes peer at target, preferring interpolated
    values over bounds."""
    best = None
    for k, rows in curves.items():
        if k.startswith("meshlift") or k not in FULL:
            continue
        v = rd.rate_at(rd.envelope(rows), target)
        if v[0] is None:
            continue
        rank = (0 if v[0] in ("at", "le") else 1, v[1])
        if best is None or rank < best[0]:
            best = (rank, v, k)
    return (best[1], best[2]) if best else ((None, 0), None)


def speed_stats(rows):
    """Median decode and encode throughput, and decode / memcpy of the same process."""
    dec = [r["dec_mvfps"] for r in rows if r["dec_mvfps"] > 0]
    enc = [r["enc_mvfps"] for r in rows if r["enc_mvfps"] > 0]
    rel = [r["dec_mvfps"] / r["memcpy_mvfps"] for r in rows if r["dec_mvfps"] > 0 and r["memcpy_mvfps"] > 0]
    med = lambda v: statistics.median(v) if v else float("nan")
    return med(dec), med(enc), med(rel), (min(rel) if rel else float("nan")), (max(rel) if rel else float("nan"))


def machine_line():
    cpu = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return "%s, %d cores, %s" % (cpu or platform.processor(), os.cpu_count() or 0, platform.platform())


def source_version():
    """The commit measured, and whether the work tree differed from it (the results
    this run writes into bench/results are not a difference)."""
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
        changed = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                                  ":(exclude)bench/results"], capture_output=True, text=True).stdout.strip()
        return (rev + ("-dirty" if changed else "")) if rev else "?"
    except OSError:
        return "?"


def package_versions():
    out = []
    for p in ("libdraco-dev", "libmeshoptimizer-dev", "libzstd-dev", "liblzma-dev", "zlib1g-dev", "gcc", "g++"):
        try:
            v = subprocess.run(["dpkg-query", "-W", "-f=${Version}", p], capture_output=True, text=True).stdout
        except OSError:
            v = ""
        out.append("%s %s" % (p, v or "?"))
    return ", ".join(out)


def section_rates(md, seqs, data):
    md.append("## bpvf needed for KG error 1% / 0.3% / 0.1%\n")
    md.append("Lower envelope of each codec's measured points, interpolated log-log. "
              "\"≤x\": the cheapest point measured already meets the target (at x bpvf); "
              "\">x\": no point reaches it (x: the largest rate measured).\n")
    head = "| codec | " + " | ".join("%s (%d v, %d f)" % (s, data[s]["V"], data[s]["F"]) if data[s]["V"] else s
                                      for s in seqs) + " |"
    md.append(head)
    md.append("|---|" + "---|" * len(seqs))
    for key, label, _ in CURVES:
        if not any(key in data[s]["curves"] for s in seqs):
            continue
        cells = []
        for s in seqs:
            rows = data[s]["curves"].get(key)
            if not rows:
                cells.append("–")
                continue
            env = rd.envelope(rows)
            cells.append(" / ".join(fmt_rate(rd.rate_at(env, t)) for t in TARGETS))
        md.append("| %s | %s |" % (label, " | ".join(cells)))
    md.append("")
    md.append("### meshlift against the best peer (all bytes counted on both sides)\n")
    md.append("| sequence | KG | best peer | its bpvf | meshlift --mode auto | / best peer | --mode lifting | / best peer |")
    md.append("|---|---|---|---|---|---|---|---|")
    for s in seqs:
        cur = data[s]["curves"]
        if "meshlift" not in cur:
            continue
        envs = [rd.envelope(cur[k]) if k in cur else None for k in ("meshlift-auto", "meshlift")]
        for t in TARGETS:
            pv, pk = best_peer(cur, t)
            cells = []
            for env in envs:
                ml = rd.rate_at(env, t) if env else (None, 0)
                cells += [fmt_rate(ml), ratio_text(ml, pv)]
            md.append("| %s | %g%% | %s | %s | %s |" % (s, t, LABEL.get(pk, "–"), fmt_rate(pv), " | ".join(cells)))
    md.append("")
    md.append("Below 1 meshlift needs fewer bits than every peer that counts all its bytes. "
              "The PCA coders are compared with their connectivity added (the triangle list delta-coded "
              "and deflated: %s); geometry-only PCA rows are in the first table.\n" %
              ", ".join("%s %.3f bpvf" % (s, data[s]["conn_bpvf"]) for s in seqs if data[s]["conn_bpvf"] is not None))


# Rows of ../shared/baselines/README.md's first table -> the curve they correspond to.
BASELINE_KEYS = (("Draco", "draco-cl10"), ("meshoptimizer", "meshopt-delta+zstd"), ("xz", "xz-delta"),
                 ("Alexa", "pca-am"), ("Karni", "pca-kg"))


def read_baselines(path):
    """{curve key: {sequence: 'a / b / c'}} from the baseline README's first table."""
    out, seqs = {}, None
    with open(path) as f:
        for line in f:
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not line.startswith("|"):
                if seqs:
                    break
                continue
            if cells[0] == "codec":
                seqs = [c.split(" ")[0] for c in cells[1:]]
                continue
            if not seqs or set(cells[0]) <= set("-"):
                continue
            for word, key in BASELINE_KEYS:
                if word in cells[0] and key not in out:
                    out[key] = dict(zip(seqs, cells[1:]))
    return out


def section_baselines(md, seqs, data, path):
    base = read_baselines(path)
    if not base:
        return
    md.append("### Sanity check against earlier peer measurements\n")
    md.append("This run's figures (bpvf at KG 1 / 0.3 / 0.1%%) next to those in `%s`, measured earlier "
              "on the same data with the same definitions.\n" % path)
    md.append("| codec | " + " | ".join("%s: this run ← earlier" % s for s in seqs) + " |")
    md.append("|---|" + "---|" * len(seqs))
    for word, key in BASELINE_KEYS:
        if key not in base:
            continue
        cells = []
        for s in seqs:
            rows = data[s]["curves"].get(key)
            ours = " / ".join(fmt_rate(rd.rate_at(rd.envelope(rows), t)) for t in TARGETS) if rows else "–"
            cells.append("%s ← %s" % (ours, base[key].get(s, "–")))
        md.append("| %s | %s |" % (LABEL[key], " | ".join(cells)))
    md.append("")


def section_speed(md, seqs, data):
    md.append("## Speed, one thread, inside each process\n")
    md.append("Decode throughput in million vertex-frames per second (float32 xyz out), median over a codec's "
              "points, and as a fraction of a memcpy of the decoded size timed in the same process (the "
              "machine is shared and noisy, so the ratios are what compare across processes). "
              "\"vs meshopt\": meshlift's decode/memcpy ratio over meshoptimizer's (per-frame decoder, no zstd; "
              "and with frame deltas + zstd).\n")
    md.append("| sequence | codec | decode Mvf/s | decode / memcpy (median, range) | encode Mvf/s |")
    md.append("|---|---|---|---|---|")
    for s in seqs:
        cur = data[s]["curves"]
        for key, label, _ in CURVES:
            if key not in cur or key.endswith("+conn"):
                continue
            d, e, rel, lo, hi = speed_stats(cur[key])
            md.append("| %s | %s | %.1f | %.4f (%.4f–%.4f) | %.2f |" % (s, label, d, rel, lo, hi, e))
    md.append("")
    md.append("| sequence | mode | memcpy Mvf/s (median over all rows) | meshlift decode / memcpy | vs meshopt per frame | vs meshopt deltas + zstd | vs Draco |")
    md.append("|---|---|---|---|---|---|---|")
    for s in seqs:
        cur = data[s]["curves"]
        allrows = [r for rows in cur.values() for r in rows]
        mem = statistics.median([r["memcpy_mvfps"] for r in allrows]) if allrows else float("nan")
        for key, mode in (("meshlift", "lifting"), ("meshlift-basis", "basis")):
            if key not in cur:
                continue
            ml = speed_stats(cur[key])[2]
            cells = []
            for k in ("meshopt-frame", "meshopt-delta+zstd", "draco-cl10"):
                cells.append("%.3f" % (ml / speed_stats(cur[k])[2]) if k in cur else "–")
            md.append("| %s | %s | %.0f | %.4f | %s |" % (s, mode, mem, ml, " | ".join(cells)))
    md.append("")


def section_filters(md, seqs, data):
    md.append("## Temporal filters (4 levels) and level counts (filter [4,2])\n")
    md.append("bpvf at equal KG error, from each configuration's own lower envelope.\n")
    for s in seqs:
        rows = [r for r in data[s]["rows"] if r["codec"] == "meshlift" and not r["p"].get("lossless")]
        if not rows:
            continue
        md.append("### %s\n" % s)
        md.append("| filter | KG 1% | KG 0.3% | KG 0.1% |")
        md.append("|---|---|---|---|")
        rates = {}
        for f in ("2,0", "2,2", "4,2", "6,2"):
            fr = [r for r in rows if r["p"].get("filter") == f and r["p"].get("levels") == "4"]
            if not fr:
                continue
            env = rd.envelope(fr)
            rates[f] = [rd.rate_at(env, t) for t in TARGETS]
            md.append("| [%s] | %s |" % (f, " | ".join(fmt_rate(v) for v in rates[f])))
        md.append("")
        md.append(filter_verdict(rates))
        md.append("")
        md.append("| levels (GOP frames) | KG 1% | KG 0.3% | KG 0.1% |")
        md.append("|---|---|---|---|")
        for l in range(1, 8):
            lr = [r for r in rows if r["p"].get("filter") == "4,2" and r["p"].get("levels") == str(l)]
            if not lr:
                continue
            env = rd.envelope(lr)
            md.append("| %d (%d) | %s |" % (l, 2 ** l, " | ".join(fmt_rate(rd.rate_at(env, t)) for t in TARGETS)))
        md.append("")


def filter_verdict(rates):
    """Plain words on the ranking at each target, and on the paper's finding."""
    if len(rates) < 4:
        return "(not every filter was measured)"
    lines = []
    worst20 = best4262 = 0
    n = 0
    for i, t in enumerate(TARGETS):
        vals = {f: v[i][1] for f, v in rates.items() if v[i][0] == "at"}
        if len(vals) < 4:
            lines.append("KG %g%%: not every filter reaches it inside the measured range." % t)
            continue
        n += 1
        order = sorted(vals, key=vals.get)
        best, worst = order[0], order[-1]
        gap = abs(vals["4,2"] - vals["6,2"]) / min(vals["4,2"], vals["6,2"])
        worst20 += worst == "2,0"
        best4262 += set(order[:2]) == {"4,2", "6,2"}
        lines.append("KG %g%%: best [%s] (%.2f bpvf), worst [%s] (%.2f bpvf, +%.1f%%); [4,2] and [6,2] differ by %.1f%%."
                     % (t, best, vals[best], worst, vals[worst], 100 * (vals[worst] / vals[best] - 1), 100 * gap))
    if n:
        lines.append("The paper's finding ([2,0] worst, [4,2] ≈ [6,2] best): [2,0] is worst at %d of %d targets, "
                     "[4,2] and [6,2] are the two best at %d of %d." % (worst20, n, best4262, n))
    return "\n".join("- " + l for l in lines)


def section_latency(md, seqs, data):
    md.append("## Latency (frames)\n")
    md.append("From mlbench: frames pushed before the encoder wrote its first GOP chunk, and frames of input "
              "(by bytes) the decoder needed before it returned frame 0; range over the qualities measured.\n")
    md.append("| sequence | configuration | encoder latency | decoder latency | encoder peak heap | decoder peak heap |")
    md.append("|---|---|---|---|---|---|")
    rng = lambda v: ("%d" % min(v)) if min(v) == max(v) else "%d–%d" % (min(v), max(v))
    mib = lambda v: "%.1f MiB" % (max(v) / 2 ** 20)
    for s in seqs:
        rows = [r for r in data[s]["rows"] if r["codec"] == "meshlift" and not r["p"].get("lossless")]
        confs = [("[%s], 4 levels" % f, lambda r, f=f: r["codec"] == "meshlift" and r["p"].get("filter") == f
                  and r["p"].get("levels") == "4")
                 for f in ("2,0", "2,2", "4,2", "6,2")]
        confs += [("[4,2], %d levels" % l, lambda r, l=l: r["codec"] == "meshlift" and r["p"].get("filter") == "4,2"
                   and r["p"].get("levels") == str(l))
                  for l in (1, 2, 3, 5, 6, 7)]
        # the basis mode and the CLI's default (auto) beside them: one segment's
        # latency, and their decoders' memory
        for codec, name in (("meshlift-basis", "--mode basis"), ("meshlift-auto", "--mode auto")):
            confs.append((name, lambda r, codec=codec: r["codec"] == codec))
        rows += [r for r in data[s]["rows"] if r["codec"] in ("meshlift-basis", "meshlift-auto")]
        for name, sel in confs:
            c = [r for r in rows if sel(r)]
            if not c:
                continue
            md.append("| %s | %s | %s | %s | %s | %s |" % (
                s, name, rng([int(r["enc_latency_frames"]) for r in c]), rng([int(r["dec_latency_frames"]) for r in c]),
                mib([r["enc_peak_bytes"] for r in c]), mib([r["dec_peak_bytes"] for r in c])))
    md.append("")


def section_streaming(md, path):
    md.append("## Streaming memory of the CLI\n")
    md.append("`meshlift encode` and `meshlift decode` (default settings) of cow played back and forth, "
              "peak resident set size from GNU time -v. It must not grow with the frame count.\n")
    md.append("| frames | step | seconds | peak RSS | input | output |")
    md.append("|---|---|---|---|---|---|")
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            md.append("| %s | %s | %s | %.1f MiB | %.1f MB | %.1f MB |" % (
                r["frames"], r["step"], r["seconds"], int(r["peak_rss_kib"]) / 1024.0,
                int(r["input_bytes"]) / 1e6, int(r["output_bytes"]) / 1e6))
    md.append("")


def section_replay(md, path):
    md.append("## Looping a basis clip\n")
    md.append("`ml_decoder_seek_frame` moves inside the basis segment the decoder holds, also after its last "
              "frame: a player looping a clip of one segment pays the whole decode once, then the "
              "reconstruction alone. `meshlift encode IN --kg-error 0.3` (the default, triangles in the input's "
              "order) and with `--reorder-triangles`, each timed by `build/bench/decbench STREAM --reuse --replay "
              "--repeat 11` (bench/replay.sh): whole decodes by fresh decoders alternated in one process with "
              "replays of the held segment, thread CPU time, medians; the replayed frames are checked against "
              "the first decode's.\n")
    md.append("| sequence | stream | bytes | frames replayed | replay Mvf/s | whole decode Mvf/s | replay / decode |")
    md.append("|---|---|---|---|---|---|---|")
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            if not r["replay_mvfps"]:
                md.append("| %s | %s | %s | lifting: nothing held | | | |" % (r["sequence"], r["stream"], r["bytes"]))
                continue
            md.append("| %s | %s | %s | %s | %.1f | %.1f | %.2fx |" % (
                r["sequence"], r["stream"], r["bytes"], r["frames_replayed"], float(r["replay_mvfps"]),
                float(r["decode_mvfps"]), float(r["ratio"])))
    md.append("")


def section_mesh(md, path):
    md.append("## Another clip of a known mesh\n")
    md.append("A character's clips carry the same `CONN` chunk: `ml_mesh_create` decodes it once and "
              "`ml_decoder_config.mesh` gives it to each clip's decoder, which then skips the stream setup. "
              "`meshlift encode IN --kg-error 0.3` (the default, `--mode auto`) and with `--mode lifting`, each "
              "timed by `build/bench/decbench STREAM --reuse --mesh --repeat 11` (bench/mesh_share.sh): whole "
              "decodes by fresh decoders given the mesh alternated in one process with decodes of their own, "
              "thread CPU time, medians, every frame compared. \"Named\": the same input encoded with "
              "`--mesh` naming that stream's connectivity (`CONN` method 2, 13 bytes; decoded with "
              "`decode --mesh` to the same frames, compared), the bytes each further clip of the mesh "
              "takes.\n")
    md.append("| sequence | stream | bytes | named (--mesh) | mesh bytes | ml_mesh_create ms | with the mesh Mvf/s | "
              "own connectivity Mvf/s | with / without | decoder peak with / without (MB) |")
    md.append("|---|---|---|---|---|---|---|---|---|---|")
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            named = r.get("named_bytes") or ""
            if named:
                named = "%s (%.0f%%)" % (named, 100.0 * int(named) / int(r["bytes"]))
            else:
                named = "failed"
            if not r["shared_mvfps"]:
                md.append("| %s | %s | %s | %s | failed | | | | | |" % (r["sequence"], r["stream"], r["bytes"], named))
                continue
            md.append("| %s | %s | %s | %s | %s | %.2f | %.1f | %.1f | %.2fx | %.2f / %.2f |" % (
                r["sequence"], r["stream"], r["bytes"], named, r["mesh_bytes"], float(r["create_ms"]),
                float(r["shared_mvfps"]), float(r["own_mvfps"]), float(r["ratio"]),
                int(r["peak_shared"]) / 1e6, int(r["peak_own"]) / 1e6))
    md.append("")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--results", required=True)
    ap.add_argument("--seconds", type=float, default=0)
    ap.add_argument("--streaming")
    ap.add_argument("--replay")
    ap.add_argument("--mesh")
    ap.add_argument("--baselines", help="../shared/baselines/README.md, for a sanity check")
    ap.add_argument("--inputs", help="NAME|PATH|TOPOLOGY lines, for the vertex and frame counts")
    ap.add_argument("seqs", nargs="+")
    a = ap.parse_args()
    inputs = read_inputs(a.inputs) if a.inputs else {}
    data = {}
    for s in a.seqs:
        path = os.path.join(a.results, s + ".csv")
        if not os.path.exists(path):
            print("summarize: %s is missing; skipped" % path, file=sys.stderr)
            continue
        rows = read_rows(path)
        cur = curves_of(rows)
        conn = None
        if "pca-am" in cur and "pca-am+conn" in cur:
            conn = cur["pca-am+conn"][0]["bpvf"] - cur["pca-am"][0]["bpvf"]
        V, F = inputs.get(s, (0, 0))
        data[s] = {"rows": rows, "curves": cur, "conn_bpvf": conn, "V": V, "F": F}
        plots.rd_plot(os.path.join(a.results, s + ".png"), s, cur, LABEL, [k for k, _, _ in CURVES])
        plots.config_plot(os.path.join(a.results, s + "-meshlift.png"), s, rows)
    seqs = [s for s in a.seqs if s in data]
    md = ["# meshlift benchmark\n"]
    md.append("Generated by `make bench` (bench/run.sh, bench/summarize.py) from meshlift `%s` (\"-dirty\": the "
              "work tree had changes not yet committed). Run time of bench/run.sh: %s. Machine: %s. Packages: %s.\n" % (
                  source_version(), "%d min %02d s" % divmod(int(a.seconds), 60) if a.seconds else "?",
                  machine_line(), package_versions()))
    md.append("Every codec is measured on its own decoded output with cli/metrics.c (KG error as in Karni & "
              "Gotsman, per-frame vertex mean). bpvf = 8 × bytes / (vertices × frames). Plots: " +
              ", ".join("[%s](%s.png)" % (s, s) for s in seqs) + "; meshlift's filters and levels: " +
              ", ".join("[%s](%s-meshlift.png)" % (s, s) for s in seqs) + ".\n")
    section_rates(md, seqs, data)
    if a.baselines and os.path.exists(a.baselines):
        section_baselines(md, seqs, data, a.baselines)
    section_speed(md, seqs, data)
    section_filters(md, seqs, data)
    section_latency(md, seqs, data)
    if a.replay and os.path.exists(a.replay):
        section_replay(md, a.replay)
    if a.mesh:
        section_mesh(md, a.mesh)
    if a.streaming and os.path.exists(a.streaming):
        section_streaming(md, a.streaming)
    with open(os.path.join(a.results, "summary.md"), "w") as f:
        f.write("\n".join(md) + "\n")


if __name__ == "__main__":
    main()
