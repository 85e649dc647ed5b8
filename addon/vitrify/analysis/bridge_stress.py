"""Stresses in the bond bridges under a uniaxial load, from the cell stresses of the
elasticity solution (``elasticity.effective_stiffness(..., stress_axis=...)``): per
bridge, the largest principal stress of its mean stress tensor, a high percentile of
its cells' largest principal stress, and its peak; their distribution over the
bridges; and the fields for stress.vtu.

Stresses are per unit applied mean stress (a concentration factor): linear
elasticity scales them with the load. Under a uniaxial tension of 1 the tensile
stress in a cell is its largest principal stress s1; under the same compression it is
-s3 (the smallest, sign flipped), reported beside it, since a wheel's bond is loaded
in compression at the grains and fails in tension.

The peak is the largest cell value. It sits at re-entrant corners of the grain-bond
junction, where linear elasticity is singular, so it grows as the mesh is refined;
the mean and the percentile do not, and are what to compare.
"""

from __future__ import annotations

import numpy as np

from .elasticity import VOIGT

PERCENTILE = 95.0


def tensors(voigt: np.ndarray) -> np.ndarray:
    """(M, 6) Voigt stresses (11, 22, 33, 23, 13, 12) as (M, 3, 3)."""
    out = np.empty((len(voigt), 3, 3))
    for r, (i, j) in enumerate(VOIGT):
        out[:, i, j] = out[:, j, i] = voigt[:, r]
    return out


def principal(voigt: np.ndarray) -> np.ndarray:
    """Principal stresses (M, 3), largest first; NaN rows stay NaN."""
    voigt = np.asarray(voigt, dtype=float)
    out = np.full((len(voigt), 3), np.nan)
    ok = np.all(np.isfinite(voigt), axis=1)
    if ok.any():
        out[ok] = np.linalg.eigvalsh(tensors(voigt[ok]))[:, ::-1]
    return out


def von_mises(voigt: np.ndarray) -> np.ndarray:
    s = np.asarray(voigt, dtype=float)
    return np.sqrt(0.5 * ((s[:, 0] - s[:, 1]) ** 2 + (s[:, 1] - s[:, 2]) ** 2 + (s[:, 2] - s[:, 0]) ** 2)
                   + 3 * (s[:, 3] ** 2 + s[:, 4] ** 2 + s[:, 5] ** 2))


def tet_volumes(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    p = points[tets]
    return np.abs(np.einsum("ij,ij->i", p[:, 1] - p[:, 0], np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]))) / 6


def _weighted_percentile(values: np.ndarray, weights: np.ndarray, q: float) -> float:
    order = np.argsort(values, kind="stable")
    v, w = values[order], weights[order]
    cum = np.cumsum(w)
    return float(v[min(np.searchsorted(cum, q / 100 * cum[-1]), len(v) - 1)])


def per_bridge(cell_stress: np.ndarray, bridge_id: np.ndarray, bond: np.ndarray, volumes: np.ndarray) -> dict:
    """Per bridge (the bond cells of each bridge id that are in the solution), in
    tension and in compression: the largest principal stress of the bridge's
    volume-mean stress, the volume-weighted PERCENTILE of its cells' tensile stress,
    and its peak. Arrays ordered by bridge id."""
    solved = bond & np.all(np.isfinite(cell_stress), axis=1) & (bridge_id >= 0)
    ids = np.unique(bridge_id[solved])
    p = principal(cell_stress[solved])
    bid, vol, sig = bridge_id[solved], volumes[solved], cell_stress[solved]
    out = {"bridge_id": ids.tolist(), "volume_um3": [], "tension": {"mean": [], "p95": [], "peak": []},
           "compression": {"mean": [], "p95": [], "peak": []}}
    order = np.argsort(bid, kind="stable")
    starts = np.searchsorted(bid[order], ids)
    ends = np.append(starts[1:], len(order))
    for a, b in zip(starts, ends):
        idx = order[a:b]
        w = vol[idx]
        mean = (sig[idx] * w[:, None]).sum(axis=0) / w.sum()
        pm = principal(mean[None])[0]
        out["volume_um3"].append(float(w.sum()))
        for side, values, m in (("tension", p[idx, 0], pm[0]), ("compression", -p[idx, 2], -pm[2])):
            out[side]["mean"].append(float(m))
            out[side]["p95"].append(_weighted_percentile(values, w, PERCENTILE))
            out[side]["peak"].append(float(values.max()))
    return out


def summary(bridges: dict) -> dict:
    """Quantiles over the bridges (by count) of each per-bridge measure."""
    out = {}
    for side in ("tension", "compression"):
        out[side] = {}
        for key, values in bridges[side].items():
            v = np.asarray(values, dtype=float)
            if len(v) == 0:
                out[side][key] = None
                continue
            out[side][key] = {"median": float(np.median(v)), "p90": float(np.percentile(v, 90)),
                              "max": float(v.max())}
    return out


def cell_fields(cell_stress: np.ndarray) -> dict:
    """stress.vtu's cell data: the stress tensor (VTK's order xx, yy, zz, xy, yz, xz),
    the principal stresses and the von Mises stress (NaN outside the solution)."""
    p = principal(cell_stress)
    s = cell_stress
    return {"stress": np.column_stack([s[:, 0], s[:, 1], s[:, 2], s[:, 5], s[:, 3], s[:, 4]]),
            "max_principal": p[:, 0], "min_principal": p[:, 2], "von_mises": von_mises(s)}


def figure(bridges: dict, axis: int, path: str) -> None:
    """Histogram of the bridges' mean tensile stress under tension and compression."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 3.6), dpi=150)
    values = {side: np.asarray(bridges[side]["mean"], dtype=float) for side in ("tension", "compression")}
    everything = np.concatenate(list(values.values()))
    bins = np.linspace(min(everything.min(), 0.0), everything.max(), 31) if len(everything) else 10
    for side, colour in (("tension", "#c0392b"), ("compression", "#2c6fbb")):
        if len(values[side]):
            ax.hist(values[side], bins=bins, alpha=0.6, color=colour, label=f"uniaxial {side}")
    ax.set_xlabel(f"largest principal stress of a bridge's mean stress / applied stress ({'xyz'[axis]})")
    ax.set_ylabel("bridges")
    ax.legend(frameon=False)
    ax.set_title(f"{len(bridges['bridge_id'])} bridges", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def spin_figure(bridges: dict, speed_m_s: float, hoop_mpa: float, path: str) -> None:
    """Histogram of the bridges' tensile stresses (MPa) under the wheel's spin: each
    bridge's mean stress and the 95th percentile of its cells, on a logarithmic axis
    (the tail spans two decades), with the applied hoop stress marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 3.6), dpi=150)
    values = {key: np.asarray(bridges["tension"][key], dtype=float) for key in ("mean", "p95")}
    positive = np.concatenate([v[v > 0] for v in values.values()])
    if len(positive):
        bins = np.geomspace(positive.min(), positive.max(), 31) if positive.max() > positive.min() else 10
        for key, colour, label in (("mean", "#c0392b", "bridge's mean stress"),
                                   ("p95", "#7f8c8d", f"{PERCENTILE:g}th percentile of its cells")):
            v = values[key]
            shown = f" ({int(np.sum(v > 0))} with tension)" if np.any(v <= 0) else ""
            ax.hist(v[v > 0], bins=bins, alpha=0.6, color=colour, label=label + shown)
        ax.set_xscale("log")
    ax.axvline(hoop_mpa, color="black", lw=1.0, ls="--", label=f"applied hoop stress {hoop_mpa:.3g} MPa")
    ax.set_xlabel("largest principal stress in a bridge (MPa)")
    ax.set_ylabel("bridges")
    ax.legend(frameon=False, fontsize=8)
    ax.set_title(f"{len(bridges['bridge_id'])} bridges under the wheel's spin at {speed_m_s:g} m/s", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
