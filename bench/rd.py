"""Rate-distortion helpers of the summary: a codec's lower envelope and the rate it
needs for a KG target (log-log interpolation between envelope points)."""
import math


def envelope(rows):
    """The points no cheaper point beats: sorted by rate, KG error strictly falling."""
    pts = sorted((r["bpvf"], r["kg_percent"]) for r in rows if r["kg_percent"] > 0 and r["bpvf"] > 0)
    out = []
    for b, k in pts:
        if not out or k < out[-1][1]:
            out.append((b, k))
    return out


def rate_at(env, target):
    """('at', bpvf) interpolated, ('le', bpvf of the cheapest point) when that point
    already meets the target, ('gt', largest bpvf) when none does, (None, 0) when
    there are no points."""
    if not env:
        return (None, 0.0)
    for i, (b, k) in enumerate(env):
        if k <= target:
            if i == 0:
                return ("le", b)
            b0, k0 = env[i - 1]
            if k == target:
                return ("at", b)
            f = (math.log(target) - math.log(k0)) / (math.log(k) - math.log(k0))
            return ("at", math.exp(math.log(b0) + f * (math.log(b) - math.log(b0))))
    return ("gt", env[-1][0])
