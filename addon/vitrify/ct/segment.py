"""Grains from a CT volume (paper, section 2): threshold, specimen mask, connected
components, splitting of touching grains, and removal of grains cut by the volume
border or the specimen edge, with the count after every step.

Touching grains are split by the watershed of the distance transform, seeded at its
h-maxima: a neck between two grains is a saddle of the distance to the background,
and h (in voxels) sets how deep a saddle must be to separate two grains, so the
small bumps of an angular grain do not split it (docs/ct.md). SciPy and
scikit-image (Debian's python3-scipy, python3-skimage) do the image work.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class SegmentOptions:
    threshold: float | None = None   # grey value above which a voxel is grain; None: Otsu in the specimen
    specimen_mask: str = "auto"      # "auto" (Otsu against the air around the specimen) or "none"
    edge_margin_voxels: int = 2      # a grain within this distance of the specimen edge is cut by it
    split: bool = True
    h_voxels: float = 1.5            # depth of the distance-transform saddle that separates two grains
    min_voxels: int = 64             # smaller grains are dropped (noise, fragments)
    max_voxels: int | None = None
    keep_all_labels: bool = False    # also return the labels before any grain is dropped


@dataclass
class Segmentation:
    labels: np.ndarray               # (z, y, x) int32, 0 background, 1..n grains
    threshold: float
    counts: dict = field(default_factory=dict)  # step -> grains after it
    # keep_all_labels: every grain after the split, cut and small ones too (other ids
    # than ``labels``); what a section through the volume shows.
    all_labels: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.labels.max())


def otsu(values: np.ndarray) -> float:
    """Otsu's threshold of integer or float grey values (256 bins over their range)."""
    v = np.asarray(values).ravel()
    lo, hi = float(v.min()), float(v.max())
    if lo == hi:
        return lo
    hist, edges = np.histogram(v, bins=256, range=(lo, hi))
    centres = 0.5 * (edges[:-1] + edges[1:])
    w0 = np.cumsum(hist)
    w1 = w0[-1] - w0
    m0 = np.cumsum(hist * centres)
    mu0 = m0 / np.maximum(w0, 1)
    mu1 = (m0[-1] - m0) / np.maximum(w1, 1)
    between = w0 * w1 * (mu0 - mu1) ** 2
    k = int(np.argmax(between[:-1]))
    return float(edges[k + 1])


def _largest_component(mask: np.ndarray) -> np.ndarray:
    from scipy import ndimage

    lab, n = ndimage.label(mask)
    if n == 0:
        return mask
    sizes = np.bincount(lab.ravel())
    sizes[0] = 0
    return lab == int(np.argmax(sizes))


def specimen(volume: np.ndarray) -> np.ndarray:
    """The specimen: voxels brighter than the air (Otsu), its largest component, holes
    filled slice by slice (pores inside a specimen are part of it)."""
    from scipy import ndimage

    sample = volume[:: max(1, volume.shape[0] // 16)]
    t = otsu(sample)
    vol = np.asarray(volume)
    air = vol <= t
    # Air surrounds a specimen: without dark voxels on the volume's sides (a crop
    # inside the specimen) the dark class is pores or bond, and the whole volume is
    # specimen.
    sides = np.concatenate([air[:, 0].ravel(), air[:, -1].ravel(), air[:, :, 0].ravel(), air[:, :, -1].ravel()])
    if sides.mean() < 0.5:
        return np.ones(vol.shape, dtype=bool)
    mask = _largest_component(~air)
    for z in range(mask.shape[0]):
        mask[z] = ndimage.binary_fill_holes(mask[z])
    return mask


def split_touching(grain: np.ndarray, labels: np.ndarray, n: int, h: float) -> tuple[np.ndarray, int]:
    """Touching grains split: a watershed of the distance transform of the mask
    ``grain`` (its ``n`` connected components in ``labels``), seeded at the h-maxima.
    Any dimension (CT volumes, section images). Returns labels from 1 (0 outside) and
    their number."""
    from scipy import ndimage
    from skimage.morphology import h_maxima
    from skimage.segmentation import watershed

    dist = ndimage.distance_transform_edt(grain)
    markers, m = ndimage.label(h_maxima(dist, h))
    # A component thinner than h has no h-maximum; it is one grain, seeded at its
    # deepest voxel (otherwise the watershed would drop it).
    seeded = np.zeros(n + 1, dtype=bool)
    seeded[np.unique(labels[markers > 0])] = True
    missing = np.nonzero(~seeded[1:])[0] + 1
    if len(missing):
        for k, pos in enumerate(ndimage.maximum_position(dist, labels, missing), start=m + 1):
            markers[pos] = k
        m += len(missing)
    return watershed(-dist, markers, mask=grain).astype(np.int32), int(m)


def segment(volume: np.ndarray, options: SegmentOptions | None = None) -> Segmentation:
    from scipy import ndimage

    o = options or SegmentOptions()
    vol = np.asarray(volume)
    counts: dict[str, int] = {}
    if o.specimen_mask == "auto":
        inside = specimen(vol)
    elif o.specimen_mask == "none":
        inside = np.ones(vol.shape, dtype=bool)
    else:
        raise ValueError(f"specimen_mask: must be 'auto' or 'none', got {o.specimen_mask!r}")
    if not inside.any():
        raise ValueError("segmentation: no specimen found (a volume of one grey value?)")
    if o.threshold is None and vol[inside].min() == vol[inside].max():
        # "auto" took the brightest phase for the specimen: a crop without air.
        raise ValueError("segmentation: the specimen mask holds one grey value only; for a volume cropped "
                         "inside the specimen (no air around it) use specimen_mask = 'none'")
    t = float(o.threshold) if o.threshold is not None else otsu(vol[inside])
    grain = (vol > t) & inside
    labels, n = ndimage.label(grain)
    counts["components"] = int(n)
    if o.split and n:
        labels, m = split_touching(grain, labels, n, o.h_voxels)
        counts["after_split"] = int(m)
    # Cut by the volume border or the specimen edge: touching the outer faces, or
    # within edge_margin_voxels of the outside of the specimen.
    cut = np.zeros(int(labels.max()) + 1, dtype=bool)
    for face in (labels[0], labels[-1], labels[:, 0], labels[:, -1], labels[:, :, 0], labels[:, :, -1]):
        cut[np.unique(face)] = True
    if o.specimen_mask == "auto" and o.edge_margin_voxels > 0 and not inside.all():
        near_edge = ~ndimage.binary_erosion(inside, iterations=o.edge_margin_voxels)
        cut[np.unique(labels[near_edge & (labels > 0)])] = True
    cut[0] = False
    sizes = np.bincount(labels.ravel(), minlength=len(cut))
    present = sizes > 0
    present[0] = False
    counts["cut_by_border_or_edge"] = int((cut & present).sum())
    keep = present & ~cut
    counts["inside"] = int(keep.sum())
    small = keep & (sizes < o.min_voxels)
    large = keep & (sizes > o.max_voxels) if o.max_voxels else np.zeros_like(keep)
    keep &= ~small & ~large
    counts["too_small"] = int(small.sum())
    counts["too_large"] = int(large.sum())
    remap = np.zeros(len(keep), dtype=np.int32)
    remap[keep] = np.arange(1, int(keep.sum()) + 1, dtype=np.int32)
    out = remap[labels]
    counts["grains"] = int(keep.sum())
    return Segmentation(out, t, counts, labels if o.keep_all_labels else None)
