"""Bond bridges and direct contacts between the grains of a segmented 3D volume: how
many bond partners a real grain has, the quantity that eq. 1 of the paper (adjacency
by centre distance below R r_bs,max) and the two physical limits of docs/bond.md
decide in the model.

Definitions (docs/bond.md, "Bridges per grain: the real stack and the model"):
- A **neck voxel** of the pair (i, j) is a bond voxel whose neighbourhood, the cube of
  (2 reach + 1)^3 voxels around it (reach 1: its 26 neighbours), holds voxels of
  grain i and of grain j. With reach 1 the bond voxel touches both grains, so the
  neck is bond that lies between the two grains and is in contact with both: the
  local, physical part of a bridge, whatever the bond network around it does. A
  connected-component definition (one bond component touching both grains) would
  join every pair on a continuous bond film and is not used.
- A pair is **bridged** when it has at least ``min_neck_voxels`` neck voxels. The
  default 4 (a 2 x 2 voxel patch) rejects single misclassified voxels and the
  one-voxel specks that grey-value thresholding leaves in thin gaps; the number of
  neck voxels is a size proxy: with reach 1 and a one-voxel gap the neck voxels are
  one layer of the bridge's cross-section, so neck area ~ count x voxel area.
- A **direct contact** of (i, j) is a voxel face between a voxel of grain i and one of
  grain j (no bond between); its count, the contact faces, is the contact area in
  voxel faces.
- Only grains **wholly inside** the window (their labels not on any of its six faces)
  get a partner count, as `twin.estimate` keeps only uncut grains for sizes: a cut
  grain has partners outside the window. Their partners may be cut grains.

Limits: with reach 1 a bridge is seen only across a gap of at most one voxel (the two
grains' voxels at most two apart); wider bridges need a larger reach, whose cube then
also looks past pore voxels (an upper bound). In a grey image the mid grey of
partial-volume voxels at grain/pore edges reads as bond, so a one-voxel pore gap
between two grains looks like a neck; a neck thinner than a voxel cannot be resolved.

NumPy only (vectorised by shifted-array gathers and ``np.unique`` on label pairs);
no ``bpy``."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ..errors import InputError
from ..io.regions import REGION_BOND, REGION_GRAIN, REGION_PORE

DEFAULT_MIN_NECK_VOXELS = 4
_BLOCK = 1 << 23  # neighbour labels per block in the second pass (bounds its memory to 32 MB)


class BondContactError(InputError):
    """Input bond contacts cannot be measured from (names the field and what is allowed)."""


@dataclass
class BondContacts:
    pairs: np.ndarray          # (k, 2) int64, i < j, sorted: every pair with a neck voxel or a contact face
    neck_voxels: np.ndarray    # (k,) neck voxels of each pair
    contact_faces: np.ndarray  # (k,) voxel faces between the two grains
    min_neck_voxels: int
    reach: int
    inner: np.ndarray          # labels wholly inside the window (not on a face), sorted
    partners: np.ndarray       # bond partners of each inner grain (bridged pairs it is in)
    contact_partners: np.ndarray  # grains each inner grain touches directly

    @property
    def bridged(self) -> np.ndarray:
        return self.neck_voxels >= self.min_neck_voxels

    def partner_histogram(self) -> dict[int, int]:
        """Bond partners -> inner grains with that many (every count from 0 to the largest)."""
        h = np.bincount(self.partners, minlength=1)
        return {int(k): int(v) for k, v in enumerate(h)}


def _check(phase, labels, min_neck_voxels, reach) -> tuple[np.ndarray, np.ndarray]:
    phase = np.asarray(phase)
    labels = np.asarray(labels)
    if phase.ndim != 3:
        raise BondContactError(f"phase: must be a 3D volume (z, y, x), got shape {phase.shape}")
    if labels.shape != phase.shape:
        raise BondContactError(f"labels: must have the phase volume's shape {phase.shape}, got {labels.shape}")
    if not np.issubdtype(labels.dtype, np.integer):
        raise BondContactError(f"labels: must be integers (0 = no grain), got {labels.dtype}")
    if labels.size and labels.max() >= 2**31 - 1:
        raise BondContactError(f"labels: must be below 2^31 - 1, got {int(labels.max())}")
    if labels.size and labels.min() < 0:
        raise BondContactError(f"labels: must be >= 0 (0 = no grain), got {int(labels.min())}")
    codes = np.unique(phase)
    allowed = (REGION_PORE, REGION_GRAIN, REGION_BOND)
    if not np.isin(codes, allowed).all():
        raise BondContactError(f"phase: codes must be {allowed} (pore, grain, bond), got {codes.tolist()}")
    if ((labels > 0) & (phase != REGION_GRAIN)).any():
        raise BondContactError("labels: a grain label lies on a voxel whose phase is not grain")
    if isinstance(min_neck_voxels, bool) or not isinstance(min_neck_voxels, (int, np.integer)) or min_neck_voxels < 1:
        raise BondContactError(f"min_neck_voxels: must be an integer >= 1, got {min_neck_voxels!r}")
    if isinstance(reach, bool) or not isinstance(reach, (int, np.integer)) or not 1 <= reach <= 3:
        raise BondContactError(f"reach: must be an integer from 1 to 3 voxels, got {reach!r}")
    return phase, labels.astype(np.int32, copy=False)


def _count_pairs(a: np.ndarray, b: np.ndarray, base: int) -> tuple[np.ndarray, np.ndarray]:
    """Unique keys a * base + b (a < b) and their counts."""
    keys, counts = np.unique(a.astype(np.int64) * base + b, return_counts=True)
    return keys, counts


def neck_pairs(phase: np.ndarray, labels: np.ndarray, reach: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Keys i * (L + 1) + j (i < j, L the largest label) of every pair with a neck
    voxel and the number of its neck voxels (module docstring)."""
    zs, ys, xs = labels.shape
    base = int(labels.max()) + 1
    r = int(reach)
    padded = np.zeros((zs + 2 * r, ys + 2 * r, xs + 2 * r), np.int32)
    padded[r:zs + r, r:ys + r, r:xs + r] = labels
    flat = padded.ravel()
    sy, sz = padded.shape[2], padded.shape[1] * padded.shape[2]
    bz, by, bx = np.nonzero(phase == REGION_BOND)
    at = (bz + r) * sz + (by + r) * sy + (bx + r)
    offsets = [dz * sz + dy * sy + dx for dz in range(-r, r + 1) for dy in range(-r, r + 1)
               for dx in range(-r, r + 1) if (dz, dy, dx) != (0, 0, 0)]
    # First pass: the smallest and largest label around each bond voxel; only voxels
    # with two different labels around them can be necks, a small share of the bond.
    lo = np.full(at.shape, base, np.int32)
    hi = np.zeros(at.shape, np.int32)
    for off in offsets:
        g = flat[at + off]
        np.maximum(hi, g, out=hi)
        np.minimum(lo, np.where(g > 0, g, base), out=lo)
    cand = at[lo < hi]
    keys, counts = [], []
    rows = max(1, _BLOCK // len(offsets))
    for s in range(0, len(cand), rows):
        block = cand[s:s + rows]
        nb = np.sort(np.stack([flat[block + off] for off in offsets], axis=1), axis=1)
        # Repeats of a label around one voxel count once: zero them and sort again,
        # so each row ends in its distinct labels.
        nb[:, 1:][nb[:, 1:] == nb[:, :-1]] = 0
        nb.sort(axis=1)
        k = int((nb > 0).sum(axis=1).max())
        tail = nb[:, -k:]
        for a, b in combinations(range(k), 2):
            ok = tail[:, a] > 0  # tail[:, b] > tail[:, a] then, the row being sorted and distinct
            if ok.any():
                kk, cc = _count_pairs(tail[ok, a], tail[ok, b], base)
                keys.append(kk)
                counts.append(cc)
    return _merge(keys, counts)


def contact_pairs(labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Keys i * (L + 1) + j (i < j) of grain pairs sharing voxel faces and the number
    of those faces (shifted comparisons along the three axes)."""
    base = int(labels.max()) + 1
    keys, counts = [], []
    for axis in range(3):
        lo_side = [slice(None)] * 3
        hi_side = [slice(None)] * 3
        lo_side[axis], hi_side[axis] = slice(0, -1), slice(1, None)
        a, b = labels[tuple(lo_side)], labels[tuple(hi_side)]
        m = (a > 0) & (b > 0) & (a != b)
        if m.any():
            aa, bb = a[m], b[m]
            kk, cc = _count_pairs(np.minimum(aa, bb), np.maximum(aa, bb), base)
            keys.append(kk)
            counts.append(cc)
    return _merge(keys, counts)


def _merge(keys: list, counts: list) -> tuple[np.ndarray, np.ndarray]:
    if not keys:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    k = np.concatenate(keys)
    c = np.concatenate(counts)
    u, inv = np.unique(k, return_inverse=True)
    return u, np.bincount(inv, weights=c).astype(np.int64)


def window_inner_labels(labels: np.ndarray) -> np.ndarray:
    """The labels present and on none of the window's six faces (sorted)."""
    present = np.unique(labels)
    faces = np.unique(np.concatenate([labels[0].ravel(), labels[-1].ravel(), labels[:, 0].ravel(),
                                      labels[:, -1].ravel(), labels[:, :, 0].ravel(), labels[:, :, -1].ravel()]))
    return np.setdiff1d(present[present > 0], faces)


def bond_contacts(phase: np.ndarray, labels: np.ndarray, min_neck_voxels: int = DEFAULT_MIN_NECK_VOXELS,
                  reach: int = 1) -> BondContacts:
    """Bond bridges and direct contacts of the grains ``labels`` (0 = none) in the
    phase volume ``phase`` (REGION_PORE, REGION_GRAIN, REGION_BOND), both (z, y, x)
    and the measuring window itself (module docstring for the definitions)."""
    phase, labels = _check(phase, labels, min_neck_voxels, reach)
    base = int(labels.max()) + 1
    nk, nc = neck_pairs(phase, labels, reach)
    ck, cc = contact_pairs(labels)
    keys = np.union1d(nk, ck)
    neck = np.zeros(len(keys), np.int64)
    neck[np.searchsorted(keys, nk)] = nc
    contact = np.zeros(len(keys), np.int64)
    contact[np.searchsorted(keys, ck)] = cc
    pairs = np.stack([keys // base, keys % base], axis=1) if len(keys) else np.zeros((0, 2), np.int64)
    inner = window_inner_labels(labels)

    def per_inner(mask):
        deg = np.bincount(pairs[mask].ravel(), minlength=base)
        return deg[inner].astype(np.int64)

    return BondContacts(pairs, neck, contact, int(min_neck_voxels), int(reach), inner,
                        per_inner(neck >= min_neck_voxels), per_inner(contact > 0))


def summary(bc: BondContacts, voxel_um: float) -> dict:
    """JSON-able numbers of a measurement: partners per inner grain (histogram, mean),
    the neck sizes of the bridged pairs (voxels and um^2 at ``voxel_um``), and the
    direct contacts."""
    if not voxel_um > 0:
        raise BondContactError(f"voxel_um: must be > 0, got {voxel_um}")
    area = float(voxel_um) ** 2
    b = bc.bridged
    necks = bc.neck_voxels[b]
    inner_set = np.isin(bc.pairs, bc.inner)
    # Pairs of two inner grains: both ends are seen whole, so their shares are not
    # biased by the window.
    both_inner = inner_set.all(axis=1)
    touching = bc.contact_faces > 0

    def quantiles(v):
        if len(v) == 0:
            return {}
        q = np.percentile(v, [10, 25, 50, 75, 90])
        return {"p10": float(q[0]), "p25": float(q[1]), "median": float(q[2]), "p75": float(q[3]),
                "p90": float(q[4]), "mean": float(v.mean()), "max": float(v.max())}

    n_inner = len(bc.inner)
    return {
        "min_neck_voxels": bc.min_neck_voxels,
        "reach_voxels": bc.reach,
        "voxel_um": float(voxel_um),
        "inner_grains": int(n_inner),
        "pairs_with_neck_voxels": int((bc.neck_voxels > 0).sum()),
        "bridged_pairs": int(b.sum()),
        "contact_pairs": int(touching.sum()),
        "bridged_pairs_with_contact": int((b & touching).sum()),
        "inner_pairs": {"bridged": int((b & both_inner).sum()),
                        "with_contact": int((touching & both_inner).sum()),
                        "bridged_with_contact": int((b & touching & both_inner).sum()),
                        "bridged_share_with_contact": float((b & touching & both_inner).sum()
                                                            / max(1, (b & both_inner).sum()))},
        "partners_histogram": bc.partner_histogram(),
        "partners_mean": float(bc.partners.mean()) if n_inner else 0.0,
        "contact_partners_histogram": {int(k): int(v) for k, v in enumerate(np.bincount(bc.contact_partners,
                                                                                          minlength=1))},
        "contact_partners_mean": float(bc.contact_partners.mean()) if n_inner else 0.0,
        "neck_voxels": quantiles(necks.astype(float)),
        "neck_area_um2": quantiles(necks.astype(float) * area),
        "contact_area_um2": quantiles(bc.contact_faces[touching].astype(float) * area),
    }
