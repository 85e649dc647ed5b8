"""The colour scale of a field drawn on the element (``vitrify render --field``): a
diverging map centred on zero, so tension and compression read apart at a glance,
limited at the 95th percentile of the field's magnitude by volume so that the mesh's singular corner
stresses (docs/properties.md) do not wash out the rest; values beyond the limits take
the end colours, which the colour bar marks. No ``bpy``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# ColorBrewer's RdBu (Brewer, Pennsylvania State University, colorbrewer2.org), from
# blue (negative, compression) through white to red (positive, tension): a map that
# stays readable for red-green colour blindness and in greyscale print.
_STOPS = np.array([(5, 48, 97), (33, 102, 172), (67, 147, 195), (146, 197, 222), (209, 229, 240), (247, 247, 247),
                   (253, 219, 199), (244, 165, 130), (214, 96, 77), (178, 24, 43), (103, 0, 31)], dtype=float)
PERCENTILE = 95.0


@dataclass
class ColourScale:
    lower: float
    upper: float
    title: list[str]          # lines above the colour bar
    clipped_low: bool
    clipped_high: bool

    def fraction(self, values) -> np.ndarray:
        """Position on the scale, 0 at the lower limit, 1 at the upper (clipped)."""
        v = np.asarray(values, dtype=float)
        return np.clip((v - self.lower) / (self.upper - self.lower), 0.0, 1.0)

    def colour_at(self, fraction: float) -> tuple[int, int, int]:
        return tuple(int(round(c)) for c in _srgb(np.array([fraction]))[0])

    def srgb(self, values) -> np.ndarray:
        """(n, 3) sRGB colours in [0, 255] of ``values`` (NaN: mid grey)."""
        out = _srgb(self.fraction(np.nan_to_num(values, nan=0.0)))
        out[~np.isfinite(np.asarray(values, dtype=float))] = 128.0
        return out

    def linear_rgba(self, values) -> np.ndarray:
        """(n, 4) colours in linear light (what Blender's colour attributes hold), so
        that the Standard view transform shows the colour bar's sRGB colours."""
        c = self.srgb(values) / 255.0
        lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
        return np.column_stack([lin, np.ones(len(lin))])

    def ticks(self) -> list[tuple[float, str]]:
        marks = [(0.0, self.lower), (1.0, self.upper)]
        if self.lower < 0 < self.upper:
            marks.insert(1, (float(self.fraction(0.0)), 0.0))
        return [(f, f"{v:+.3g}" if v else "0") for f, v in marks]


def _srgb(fraction: np.ndarray) -> np.ndarray:
    x = np.clip(fraction, 0.0, 1.0) * (len(_STOPS) - 1)
    i = np.minimum(x.astype(int), len(_STOPS) - 2)
    t = (x - i)[:, None]
    return _STOPS[i] * (1 - t) + _STOPS[i + 1] * t


def symmetric(values, title: list[str], weights=None, percentile: float = PERCENTILE) -> ColourScale:
    """A scale from -L to +L, L the ``percentile`` of |values| over the finite ones,
    weighted by ``weights`` (the cells' volumes: a percentile of the material, not of
    the cells, which crowd where the mesh is fine)."""
    v = np.asarray(values, dtype=float)
    w = np.ones(len(v)) if weights is None else np.asarray(weights, dtype=float)
    keep = np.isfinite(v)
    v, w = v[keep], w[keep]
    if len(v) == 0:
        raise ValueError("the field has no finite values to colour by")
    order = np.argsort(np.abs(v), kind="stable")
    cum = np.cumsum(w[order])
    limit = float(np.abs(v)[order][min(np.searchsorted(cum, percentile / 100 * cum[-1]), len(v) - 1)])
    if not limit > 0:
        limit = float(np.max(np.abs(v))) or 1.0
    return ColourScale(-limit, limit, title, bool(np.any(v < -limit)), bool(np.any(v > limit)))
