"""The summary's pictures, drawn with Debian's matplotlib (Agg, no display): one
rate-distortion plot per sequence with every codec's lower envelope, and one of
meshlift's filters and level counts."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import rd  # noqa: E402

STYLE = {
    "meshlift-auto": dict(color="black", lw=2.6, marker="o", ms=5, zorder=11),
    "meshlift": dict(color="gray", lw=1.8, marker="o", ms=4, zorder=10),
    "meshlift-basis": dict(color="tab:orange", lw=1.4, marker="*", ms=5, ls="--", zorder=9),
    "meshlift-auto-vo": dict(color="black", lw=1.2, marker="o", ms=3, ls=":", mfc="none", zorder=10),
    "draco-cl10": dict(color="tab:red", marker="s"),
    "draco-cl7": dict(color="tab:red", marker="s", ls="--", mfc="none"),
    "meshopt-frame": dict(color="tab:blue", marker="^", ls=":"),
    "meshopt-frame+zstd": dict(color="tab:blue", marker="^", ls="--", mfc="none"),
    "meshopt-delta": dict(color="tab:cyan", marker="v", ls=":"),
    "meshopt-delta+zstd": dict(color="tab:blue", marker="v"),
    "zstd-delta": dict(color="tab:olive", marker="D", ms=4),
    "xz-delta": dict(color="tab:brown", marker="D", ms=4),
    "pca-am": dict(color="tab:green", marker="x", ls="--"),
    "pca-kg": dict(color="tab:purple", marker="+", ls="--"),
    "pca-am+conn": dict(color="tab:green", marker="x"),
    "pca-kg+conn": dict(color="tab:purple", marker="+"),
}


def _finish(ax, title, path):
    ax.set_xlabel("bits per vertex per frame (bpvf)")
    ax.set_ylabel("KG error (%), log scale")
    ax.set_yscale("log")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    for y in (1.0, 0.3, 0.1):
        ax.axhline(y, color="gray", lw=0.8, ls="-.", alpha=0.6)
    ax.legend(fontsize=8, loc="upper right")
    ax.figure.tight_layout()
    ax.figure.savefig(path, dpi=110)
    plt.close(ax.figure)


def rd_plot(path, seq, curves, labels, order):
    fig, ax = plt.subplots(figsize=(10, 6.5))
    xmax = 0
    for key in order:
        if key not in curves:
            continue
        env = rd.envelope(curves[key])
        if not env:
            continue
        xs, ys = zip(*env)
        # the view stops where meshlift and the strongest peers have long passed 0.03%
        ax.plot(xs, ys, label=labels.get(key, key), **STYLE.get(key, {}))
        xmax = max(xmax, max(b for b, k in env if k >= 0.02) if any(k >= 0.02 for b, k in env) else 0)
    ax.set_xlim(0, min(xmax, 40) * 1.02 if xmax else None)
    ax.set_ylim(0.01, 12)
    _finish(ax, "%s: rate-distortion (lower envelope of each codec)" % seq, path)


def config_plot(path, seq, rows):
    ml = [r for r in rows if r["codec"] == "meshlift" and not r["p"].get("lossless")]
    if not ml:
        return
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 5.5), sharey=True)
    for f, c in (("2,0", "tab:red"), ("2,2", "tab:orange"), ("4,2", "black"), ("6,2", "tab:blue")):
        env = rd.envelope([r for r in ml if r["p"].get("filter") == f and r["p"].get("levels") == "4"])
        if env:
            a1.plot(*zip(*env), marker="o", ms=4, color=c, label="[%s], 4 levels" % f)
    cmap = plt.get_cmap("viridis")
    for l in range(1, 8):
        env = rd.envelope([r for r in ml if r["p"].get("filter") == "4,2" and r["p"].get("levels") == str(l)])
        if env:
            a2.plot(*zip(*env), marker="o", ms=4, color=cmap((l - 1) / 6), label="[4,2], %d levels" % l)
    for ax, t in ((a1, "filters"), (a2, "level counts")):
        ax.set_xlabel("bpvf")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title("%s: meshlift %s" % (seq, t))
    a1.set_ylabel("KG error (%), log scale")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
