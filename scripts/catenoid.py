#!/usr/bin/env python3
"""The paper's bridge profile against the minimal surface it approximates (docs/bond.md):
for one bridge between two coaxial circles of radius R at distance 2h, the catenoid
r = a cosh(z / a) through them (the stable, larger-neck solution of R = a cosh(h / a))
and the paper's profile (eq. 14, three subdivisions) with its middle control point at
f R; neck radius and area for the paper's first factor f = 0.5 and for the f that
matches the catenoid's neck. Prints a Markdown table, writes docs/figures/catenoid.png.

    /usr/bin/python3 scripts/catenoid.py
"""

from __future__ import annotations

import math
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "addon"))

from vitrify import native  # noqa: E402


def catenoid_neck(R: float, h: float) -> float:
    """The larger a with R = a cosh(h / a): bisection on the stable branch."""
    # g(a) = a cosh(h/a) - R has its minimum at a* = h / x0 (x0 tanh x0 = 1); the stable
    # solution lies in (a*, R].
    x0 = 1.19967864025773
    lo, hi = h / x0, R
    if lo * math.cosh(h / lo) > R:
        raise ValueError("no catenoid: the circles are too far apart")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid * math.cosh(h / mid) > R:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def catenoid_area(a: float, h: float) -> float:
    return math.pi * a * (2 * h + a * math.sinh(2 * h / a))


def paper_profile(R: float, h: float, f: float):
    nat = native.load()
    return nat.subdivide([(-h, R), (0.0, f * R), (h, R)], 3)


def polyline_area(points) -> float:
    area = 0.0
    for (z1, r1), (z2, r2) in zip(points, points[1:]):
        area += math.pi * (r1 + r2) * math.hypot(z2 - z1, r2 - r1)
    return area


def matching_factor(R: float, h: float, neck: float) -> float:
    lo, hi = 0.0, 1.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if min(r for _, r in paper_profile(R, h, mid)) < neck:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def main() -> int:
    R = 1.0
    rows = []
    for h in (0.2, 0.4, 0.6):
        a = catenoid_neck(R, h)
        A = catenoid_area(a, h)
        p05 = paper_profile(R, h, 0.5)
        f_match = matching_factor(R, h, a)
        pm = paper_profile(R, h, f_match)
        # Largest radial deviation of the matched profile from the catenoid.
        dev = max(abs(r - a * math.cosh(z / a)) for z, r in pm)
        rows.append((h, a, A, min(r for _, r in p05), polyline_area(p05), f_match, polyline_area(pm), dev))
    print("| half distance h/R | catenoid neck a/R | catenoid area | paper, f = 0.5: neck | area | f matching the neck | area at that f | largest radial deviation |")
    print("|---|---|---|---|---|---|---|---|")
    for h, a, A, n05, a05, fm, am, dev in rows:
        print(f"| {h:.1f} | {a:.4f} | {A:.4f} | {n05:.4f} ({100 * (n05 - a) / a:+.1f} %) | {a05:.4f} ({100 * (a05 - A) / A:+.1f} %) "
              f"| {fm:.3f} | {am:.4f} ({100 * (am - A) / A:+.2f} %) | {dev:.4f} |")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4), sharey=True)
    for ax, (h, a, *_rest) in zip(axes, rows):
        zs = [-h + 2 * h * k / 200 for k in range(201)]
        ax.plot(zs, [a * math.cosh(z / a) for z in zs], "k-", lw=2, label="catenoid")
        for f, style in ((0.5, "C0--"), (_rest[3], "C1-.")):
            p = paper_profile(R, h, f)
            ax.plot([z for z, _ in p], [r for _, r in p], style, marker=".", ms=4, label=f"paper, f = {f:.3f}")
        ax.set_title(f"circles of radius R at distance 2h, h = {h:g} R", fontsize=9)
        ax.set_xlabel("z / R")
        ax.set_ylim(0, 1.05)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("r / R")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    out = os.path.join(ROOT, "docs", "figures", "catenoid.png")
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
