"""Structure cuts of a generated element (the modelled side of Fig. 17): the label
image of a plane section, computed from the tetrahedral mesh, and its area fractions.

The plane x[axis] = position meets every tetrahedron that has corners on both sides
in a triangle or a convex quadrilateral; together they tile the section exactly (a
planar subdivision, with one cut point per crossed mesh edge). Each pixel takes the
label of the piece its centre lies in (matplotlib's trapezoid-map point location), so
the image is exact up to the sampling at pixel centres. By the Delesse principle the
mean area fractions over sections estimate the volume fractions. Pure NumPy and
matplotlib; no ``bpy``."""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass

import numpy as np

from ..io.regions import REGION_BOND, REGION_GRAIN, REGION_PORE
from .plane_cut import AXES, SectionError, plane_off_vertices

# The label image's grey values: grains grey, bond black, pores white (as the paper's
# structure cuts and `vitrify render`'s section.png).
GREY = {REGION_PORE: 255, REGION_GRAIN: 160, REGION_BOND: 0}


@dataclass
class SectionImage:
    axis: int
    position: float          # um, the plane actually used (moved off mesh points by at most 1e-9 of the box)
    pixel_um: float
    origin: tuple[float, float]  # um, the lower corner of the image in the plane's (u, v) axes
    region: np.ndarray       # (rows, cols) uint8: 0 pore, 1 grain, 2 bond; row 0 at the top (largest v)
    grain: np.ndarray        # (rows, cols) int32: grain id, -1 elsewhere
    bridge: np.ndarray | None = None  # (rows, cols) int32: bond bridge id, -1 elsewhere

    def area_fractions(self) -> dict[str, float]:
        n = self.region.size
        return {"grain": float(np.count_nonzero(self.region == REGION_GRAIN)) / n,
                "bond": float(np.count_nonzero(self.region == REGION_BOND)) / n,
                "pore": float(np.count_nonzero(self.region == REGION_PORE)) / n}

    def grey(self) -> np.ndarray:
        lut = np.zeros(256, np.uint8)
        for r, g in GREY.items():
            lut[r] = g
        return lut[self.region]


def section_image(points: np.ndarray, tets: np.ndarray, region: np.ndarray, grain_id: np.ndarray,
                  axis: int | str, position: float, pixel_um: float,
                  bridge_id: np.ndarray | None = None) -> SectionImage:
    """The label image of the section x[axis] = position of a tetrahedral mesh whose
    tets carry ``region`` (0 pore, 1 grain, 2 bond), ``grain_id`` and, optionally,
    ``bridge_id``."""
    import matplotlib.tri as mtri

    if isinstance(axis, str):
        if axis not in AXES:
            raise SectionError(f"section.axis: must be one of x, y, z, got {axis!r}")
        axis = AXES[axis]
    if not (isinstance(pixel_um, (int, float)) and pixel_um > 0):
        raise SectionError(f"section.pixel_um: must be > 0, got {pixel_um!r}")
    points = np.asarray(points, np.float64)
    tets = np.asarray(tets, np.int64)
    c = plane_off_vertices(points, axis, float(position))
    u_ax, v_ax = [k for k in range(3) if k != axis]
    lo, hi = points.min(axis=0), points.max(axis=0)
    cols = int(np.floor((hi[u_ax] - lo[u_ax]) / pixel_um))
    rows = int(np.floor((hi[v_ax] - lo[v_ax]) / pixel_um))
    if rows < 1 or cols < 1:
        raise SectionError(f"section.pixel_um: {pixel_um:g} um is larger than the element")
    if rows * cols > 64_000_000:
        raise SectionError(f"section.pixel_um: {pixel_um:g} um gives {rows} x {cols} pixels, more than 64 million")

    above = points[:, axis] > c  # no point lies on the plane (plane_off_vertices)
    n_above = above[tets].sum(axis=1)
    crossing = np.nonzero((n_above > 0) & (n_above < 4))[0]
    # The six edges of each crossing tet; those with ends on both sides are cut.
    pairs = np.array([(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)])
    ends = tets[crossing][:, pairs]                      # (T, 6, 2)
    cut = above[ends[..., 0]] != above[ends[..., 1]]     # (T, 6)
    a, b = np.minimum(ends[..., 0], ends[..., 1]), np.maximum(ends[..., 0], ends[..., 1])
    keys = a * len(points) + b
    uniq, inverse = np.unique(keys[cut], return_inverse=True)
    pa, pb = points[uniq // len(points)], points[uniq % len(points)]
    t = (c - pa[:, axis]) / (pb[:, axis] - pa[:, axis])
    xy = (pa + t[:, None] * (pb - pa))[:, [u_ax, v_ax]]
    # Per crossing tet: 3 cut edges (one corner apart) or 4 (two and two).
    counts = cut.sum(axis=1)
    index = np.full(cut.shape, -1, np.int64)
    index[cut] = inverse
    tris, owner = [], []
    for n in (3, 4):
        sel = counts == n
        if not np.any(sel):
            continue
        ids = index[sel][cut[sel]].reshape(-1, n)
        tet_of = crossing[sel]
        if n == 3:
            tris.append(ids)
            owner.append(tet_of)
            continue
        # Order the quadrilateral's corners around their centroid (it is convex).
        q = xy[ids]
        ang = np.arctan2(q[..., 1] - q[..., 1].mean(axis=1, keepdims=True),
                         q[..., 0] - q[..., 0].mean(axis=1, keepdims=True))
        ids = np.take_along_axis(ids, np.argsort(ang, axis=1), axis=1)
        tris += [ids[:, [0, 1, 2]], ids[:, [0, 2, 3]]]
        owner += [tet_of, tet_of]
    tris = np.concatenate(tris)
    owner = np.concatenate(owner)
    # Counter-clockwise, as matplotlib's triangulation requires.
    p0, p1, p2 = xy[tris[:, 0]], xy[tris[:, 1]], xy[tris[:, 2]]
    cw = (p1[:, 0] - p0[:, 0]) * (p2[:, 1] - p0[:, 1]) - (p1[:, 1] - p0[:, 1]) * (p2[:, 0] - p0[:, 0]) < 0
    tris[cw] = tris[cw][:, [0, 2, 1]]

    finder = mtri.Triangulation(xy[:, 0], xy[:, 1], tris).get_trifinder()
    u = lo[u_ax] + (np.arange(cols) + 0.5) * pixel_um
    v = lo[v_ax] + (np.arange(rows)[::-1] + 0.5) * pixel_um  # row 0 at the top
    uu, vv = np.meshgrid(u, v)
    hit = finder(uu.ravel(), vv.ravel())
    if np.any(hit < 0):
        raise SectionError(f"section: {int(np.sum(hit < 0))} pixel centres fell outside the section's "
                           "triangles (a mesh that does not fill its box?)")
    tet = owner[hit]
    reg = np.asarray(region)[tet].astype(np.uint8).reshape(rows, cols)
    gid = np.asarray(grain_id)[tet].astype(np.int32).reshape(rows, cols)
    bid = None if bridge_id is None else np.asarray(bridge_id)[tet].astype(np.int32).reshape(rows, cols)
    return SectionImage(axis, c, float(pixel_um), (float(lo[u_ax]), float(lo[v_ax])), reg, gid, bid)


def random_planes(n: int, box_lo, box_hi, seed: int) -> list[tuple[int, float]]:
    """``n`` planes (axis, position), axes and positions uniform, from the seed."""
    if n < 1:
        raise SectionError(f"section.random: must be >= 1, got {n}")
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        axis = int(rng.integers(3))
        out.append((axis, float(rng.uniform(box_lo[axis], box_hi[axis]))))
    return out


def grain_sections(grain: np.ndarray, pixel_um: float) -> tuple[list[dict], np.ndarray]:
    """The grain sections of a grain-id image (-1 elsewhere): each 4-connected piece of
    one grain is a section (a non-convex grain, or one the plane cuts twice, gives
    several). Per section: grain id, area (um^2), equivalent diameter sqrt(4 A / pi),
    centroid (um, image axes: column and row from the top-left corner) and which image
    borders it touches. Also returns the image of section indices (-1 elsewhere)."""
    from scipy import ndimage

    grain = np.asarray(grain)
    mask = grain >= 0
    comp, _ = ndimage.label(mask)
    # Pieces of two grains that touch in the image are still two sections.
    key = comp.astype(np.int64) * (int(grain.max(initial=0)) + 2) + (grain + 1)
    rows, cols = np.nonzero(mask)
    uniq, inv = np.unique(key[mask], return_inverse=True)
    n = len(uniq)
    piece = np.full(grain.shape, -1, np.int64)
    piece[rows, cols] = inv
    count = np.bincount(inv, minlength=n)
    cr = np.bincount(inv, weights=rows + 0.5, minlength=n) / np.maximum(count, 1)
    cc = np.bincount(inv, weights=cols + 0.5, minlength=n) / np.maximum(count, 1)
    gid = np.zeros(n, np.int64)
    gid[inv] = grain[rows, cols]
    h, w = grain.shape
    borders = {"left": piece[:, 0], "right": piece[:, w - 1], "top": piece[0, :], "bottom": piece[h - 1, :]}
    touch = {k: set(np.unique(v[v >= 0]).tolist()) for k, v in borders.items()}
    out = []
    for k in range(n):
        area = float(count[k]) * pixel_um ** 2
        out.append({"grain": int(gid[k]), "area_um2": area, "equivalent_diameter_um": float(np.sqrt(4 * area / np.pi)),
                    "centroid_um": [float(cc[k] * pixel_um), float(cr[k] * pixel_um)],
                    "touches": [b for b in ("left", "right", "top", "bottom") if k in touch[b]]})
    return out, piece


def _gaps(xy: np.ndarray, owner: np.ndarray, inner: list[int], tree_type) -> list[float]:
    """Each listed section's smallest distance from its outline pixels to those of
    any other section (exact). One tree over all outline pixels, queried for the k
    nearest of every outline pixel: a pixel whose k nearest include another
    section's has its nearest foreign pixel among them; one whose k nearest are all
    its own has none closer than its k-th. A section is settled when its best
    foreign distance is at most the smallest such bound of its pixels; the rest are
    queried against a tree without their own pixels (the direct method)."""
    tree = tree_type(xy)
    k = min(24, len(xy))
    d, j = tree.query(xy, k=k)
    d, j = d.reshape(len(xy), k), j.reshape(len(xy), k)
    foreign = owner[j] != owner[:, None]
    best = np.where(foreign, d, np.inf).min(axis=1)
    bound = np.where(foreign.any(axis=1), np.inf, d[:, -1])
    n = int(owner.max()) + 1
    gap = np.full(n, np.inf)
    np.minimum.at(gap, owner, best)
    lower = np.full(n, np.inf)
    np.minimum.at(lower, owner, bound)
    out = []
    for i in inner:
        if gap[i] <= lower[i]:
            out.append(float(gap[i]))
        else:
            mine = owner == i
            dd, _ = tree_type(xy[~mine]).query(xy[mine], k=1)
            out.append(float(dd.min()))
    return out


def section_statistics(im: SectionImage, min_area_um2: float = 0.0) -> dict:
    """Statistics of one section image:

    - sections smaller than ``min_area_um2`` are left out of everything below (not of
      the area fractions): a detection limit, for noise specks in real images, applied
      alike to model and real sections when they are compared;

    - area fractions (Delesse);
    - N_A, grain sections per mm^2, counted in an unbiased frame: sections touching the
      right or bottom border are not counted, those touching only the left or top are;
    - the distributions of section areas and equivalent diameters;
    - nearest-neighbour distances between section centroids;
    - edge-to-edge gaps, each section's smallest distance to another section. For
      both, only sections clear of the borders contribute, though their neighbours may
      touch a border;
    - with a bridge image: bond contacts per grain section, the number of distinct
      bond bridges with a pixel 4-adjacent to the section (all sections).

    Distances are between pixel centres, in um."""
    from scipy.spatial import cKDTree

    secs, piece = grain_sections(im.grain, im.pixel_um)
    if min_area_um2 > 0 and secs:
        keep = np.array([s["area_um2"] >= min_area_um2 for s in secs])
        remap = np.full(len(secs) + 1, -1, np.int64)
        remap[:-1][keep] = np.arange(int(keep.sum()))
        piece = remap[piece]  # index -1 (no section) maps to the last entry, -1
        secs = [s for s, k in zip(secs, keep) if k]
    h, w = piece.shape
    area_mm2 = h * w * im.pixel_um ** 2 * 1e-6
    counted = [s for s in secs if "right" not in s["touches"] and "bottom" not in s["touches"]]
    inner = [i for i, s in enumerate(secs) if not s["touches"]]
    nn, gaps = [], []
    if len(secs) > 1 and inner:
        cent = np.array([s["centroid_um"] for s in secs])
        d, _ = cKDTree(cent).query(cent[inner], k=2)
        nn = d[:, 1].tolist()
        # Outline pixels: a 4-neighbour in another piece (or none).
        pad = np.pad(piece, 1, constant_values=-1)
        core = pad[1:-1, 1:-1]
        edge = (core >= 0) & ((pad[:-2, 1:-1] != core) | (pad[2:, 1:-1] != core) |
                              (pad[1:-1, :-2] != core) | (pad[1:-1, 2:] != core))
        r, c = np.nonzero(edge)
        xy = np.stack([c + 0.5, r + 0.5], axis=1) * im.pixel_um
        owner = core[r, c]
        gaps = _gaps(xy, owner, inner, cKDTree)

    contacts = None
    if im.bridge is not None:
        pairs = []
        for dr, dc in ((0, 1), (1, 0)):
            a, b = piece[: h - dr, : w - dc], im.bridge[dr:, dc:]
            a2, b2 = im.bridge[: h - dr, : w - dc], piece[dr:, dc:]
            for sec, br in ((a, b), (b2, a2)):
                m = (sec >= 0) & (br >= 0)
                pairs.append(np.stack([sec[m], br[m]], axis=1))
        pairs = np.unique(np.concatenate(pairs), axis=0) if pairs else np.zeros((0, 2), np.int64)
        contacts = np.bincount(pairs[:, 0].astype(np.int64), minlength=len(secs)) if len(secs) else np.zeros(0)

    def summary(v):
        v = np.asarray(v, float)
        return {"n": int(len(v)), "mean": float(v.mean()) if len(v) else None,
                "median": float(np.median(v)) if len(v) else None, "values": v.tolist()}

    return {"area_fractions": im.area_fractions(),
            "min_section_area_um2": float(min_area_um2),
            "grains_per_mm2": len(counted) / area_mm2,
            "sections": len(secs),
            "section_area_um2": summary([s["area_um2"] for s in secs]),
            "equivalent_diameter_um": summary([s["equivalent_diameter_um"] for s in secs]),
            "nearest_neighbour_um": summary(nn),
            "gap_um": summary(gaps),
            "bond_contacts": None if contacts is None else summary(contacts)}


# The distributions measured per section, each summarised by its values.
DISTRIBUTION_KEYS = ("section_area_um2", "equivalent_diameter_um", "nearest_neighbour_um", "gap_um",
                     "bond_contacts")


def mean_ci(values) -> dict:
    """Mean over sections (or images) with a 95 % interval: mean +- 1.96 standard
    errors, the sections taken as independent replicates (normal approximation)."""
    v = np.asarray(values, float)
    half = 1.96 * v.std(ddof=1) / np.sqrt(len(v)) if len(v) > 1 else None
    return {"n": int(len(v)), "mean": float(v.mean()),
            "ci95": None if half is None else [float(v.mean() - half), float(v.mean() + half)]}


def pooled_mean_ci(rows: list[dict], key: str) -> dict | None:
    """Mean of a distribution over all sections, with a 95 % interval across sections.

    The values of one section are not independent (neighbours share gaps), so the
    sections are the replicates: the pooled mean is the ratio estimator
    sum(n_i m_i) / sum(n_i) over sections i with n_i values of mean m_i, and its
    standard error is the usual one for cluster samples,
    se^2 = sum((n_i / n_bar)^2 (m_i - mean)^2) / (k (k - 1)) over the k sections with
    values. None when no section has the distribution (e.g. no bond ids)."""
    parts = [np.asarray(r[key]["values"], float) for r in rows if r.get(key)]
    parts = [p for p in parts if len(p)]
    if not parts:
        return None
    n = np.array([len(p) for p in parts], float)
    m = np.array([p.mean() for p in parts])
    mean = float((n * m).sum() / n.sum())
    k = len(parts)
    if k < 2:
        return {"n": int(n.sum()), "sections": k, "mean": mean, "ci95": None}
    se = np.sqrt(((n / n.mean()) ** 2 * (m - mean) ** 2).sum() / (k * (k - 1)))
    return {"n": int(n.sum()), "sections": k, "mean": mean,
            "ci95": [float(mean - 1.96 * se), float(mean + 1.96 * se)]}


def over_sections(rows: list[dict]) -> dict:
    """The summary over many sections or images of the per-section statistics
    (``section_statistics`` dicts, each with its area fractions): the mean area
    fractions and N_A with 95 % intervals, and the pooled mean of every distribution
    with its interval across sections (``pooled_mean_ci``)."""
    out = {"area_fractions": {k: mean_ci([r["area_fractions"][k] for r in rows]) for k in ("grain", "bond", "pore")},
           "grains_per_mm2": mean_ci([r["grains_per_mm2"] for r in rows])}
    for key in DISTRIBUTION_KEYS:
        s = pooled_mean_ci(rows, key)
        if s is not None:
            out[key] = s
    return out


SECTIONS_DEFINITION = (
    "pixels take the label of the tetrahedron section their centre lies in; by the Delesse principle the mean "
    "area fractions estimate the volume fractions; ci95: mean +- 1.96 standard errors over the sections (normal "
    "approximation; for the distributions the pooled mean with the sections as clusters, docs/sections.md)")


_SECTION_FILE = re.compile(r"section_\d+(_ids)?\.png|sections\.json")


def _check_replaceable(out: str) -> None:
    """``out`` is replaced whole: only a folder of Vitrify's sections (its
    sections.json and images), never a folder of the user's of that name."""
    from ..errors import InputError
    from ..files import read_small_text

    if not os.path.lexists(out):
        return
    ours = os.path.isdir(out) and not os.path.islink(out)
    names = os.listdir(out) if ours else []
    if ours and names:
        ours = all(_SECTION_FILE.fullmatch(n) for n in names) and "sections.json" in names
        if ours:
            try:
                doc = json.loads(read_small_text(os.path.join(out, "sections.json"), "sections.json"))
                ours = isinstance(doc, dict) and "sections" in doc and "definition" in doc
            except (InputError, ValueError, RecursionError):
                ours = False
    if not ours:
        raise InputError(f"{out}: holds files that are not Vitrify's sections; move them, the sections are "
                         "written into this folder whole")


def write_sections(out: str, points, tets, region, grain_id, bridge_id, planes: list[tuple[int, float]],
                   pixel_um: float, min_area_um2: float = 0.0, element_sha256: str | None = None) -> dict:
    """Cut the element by each plane (axis, position) and write, per plane,
    section_NN.png (grey labels) and section_NN_ids.png (16-bit grain id + 1), and
    last sections.json (the statistics per plane and over all planes), as one staged
    set in folder ``out``; returns the sections.json document. ``element_sha256``
    (of the element.vtu cut) goes into it, so that a reader can tell sections of
    another element from these."""
    from PIL import Image

    from ..errors import InputError
    import secrets
    import shutil

    from ..io.staging import STAGING_PREFIX, FileSet, replace_folder

    if int(np.max(grain_id, initial=-1)) >= 65535:
        raise InputError("grain ids above 65534 do not fit the 16-bit id images")
    # The whole folder is staged beside it and put in place at once: a cut by fewer
    # planes than the last leaves none of the last one's images.
    parent = os.path.dirname(os.path.abspath(out))
    os.makedirs(parent, exist_ok=True)
    _check_replaceable(out)
    # os.mkdir, not mkdtemp: the folder gets the permissions any new folder gets (the
    # umask's), not mkdtemp's private 0700.
    staging = os.path.join(parent, STAGING_PREFIX + "sections-" + secrets.token_hex(6))
    os.mkdir(staging)
    try:
        staged = FileSet(staging)
        rows = []
        for k, (axis, pos) in enumerate(planes):
            im = section_image(points, tets, region, grain_id, axis, pos, pixel_um, bridge_id)
            name = f"section_{k:02d}"
            Image.fromarray(im.grey()).save(staged.path(name + ".png"))
            Image.fromarray((im.grain + 1).astype(np.uint16)).save(staged.path(name + "_ids.png"))
            rows.append({"image": name + ".png", "ids": name + "_ids.png", "axis": "xyz"[axis],
                         "position_um": im.position, "pixel_um": im.pixel_um,
                         "pixels": [int(im.region.shape[0]), int(im.region.shape[1])],
                         "area_fractions": im.area_fractions(),
                         "statistics": {k: v for k, v in section_statistics(im, min_area_um2).items()
                                        if k != "area_fractions"}})
        summary = over_sections([dict(r["statistics"], area_fractions=r["area_fractions"]) for r in rows])
        doc = {"sections": rows, **summary, "definition": SECTIONS_DEFINITION}
        if element_sha256:
            doc["element_sha256"] = element_sha256
        staged.write_json("sections.json", doc, indent=2)
        replace_folder(staging, out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return doc
