"""Digital twin of a real structure: what a CT volume says about its composition and
grains, a spec that generates a matching element, and the real volume's own slices
measured with its 3D grain labels.

Choices and assumptions (docs/twin.md):
- **Phases** by grey value, as `vitrify analyze-image`: multi-level Otsu (three
  classes) over the specimen, or given thresholds. The volume fractions are voxel
  counts inside the **measuring prism**: the largest square inside the specimen in
  every slice, through all slices, the window `analyze-image` measures per slice.
- **Grains** are the 3D segmentation of `segment.segment` at the bond/grain threshold
  (touching grains split by the watershed, h in voxels). Specks below ``min_voxels``
  are noise. Grains cut by the volume border or the specimen edge are dropped, which
  under-counts large grains; each kept grain is weighted by the Miles-Lantuejoul
  minus-sampling weight prod_a W_a / (W_a - h_a + 1): W_a is the specimen's extent
  along axis a less the exclusion margin on both sides, h_a the grain's extent, in
  voxels, so the denominator counts the placements at which it would be kept.
- **Sizes** are volume-equivalent diameters; the twin matches the weighted mean grain
  volume (the number of grains per volume then follows from the grain fraction) and
  the spread of their diameters.
- The **voxel size** is a parameter: every length scales with it, fractions do not.
No ``bpy``."""

from __future__ import annotations

import copy
import math

import numpy as np

from .images import ImageError, checked_grey, inner_square, phase_thresholds, phases, specimen_of
from ..io.regions import REGION_GRAIN
from .sections import SectionImage, section_statistics


class TwinError(ImageError):
    """Input a twin cannot be estimated from (names the option and why)."""


def minus_sampling_weights(extents: np.ndarray, window: np.ndarray) -> np.ndarray:
    """Miles-Lantuejoul weights prod_a L_a / (L_a - h_a) of grains with extents
    (k, 3) in a window of extents (3,) (same units); a grain as large as the window
    cannot be seen whole and has no finite weight (inf)."""
    h = np.asarray(extents, float)
    L = np.asarray(window, float)
    free = L[None, :] - h
    with np.errstate(divide="ignore"):
        return np.where((free > 0).all(axis=1), np.prod(L[None, :] / np.where(free > 0, free, 1.0), axis=1), np.inf)


def estimate(vol: np.ndarray, voxel_um: float, thresholds=None, specimen_mask: str = "auto",
             h_voxels: float = 2.0, min_voxels: int = 27, keep_labels: bool = False) -> dict:
    """Composition and grain sizes of a CT volume (z, y, x): a JSON-able dict, and
    with keep_labels the segmentation's labels and the window under "_labels" and
    "_window", for ``volume_sections``."""
    from scipy import ndimage

    from ..ct import segment

    vol = checked_grey(vol, 3, "volume: must be 3D (z, y, x)", voxel_um, "voxel size: must be > 0 um", TwinError)
    inside = specimen_of(vol, specimen_mask)
    values = vol[inside]
    # Every 7th specimen voxel: the histogram of 10^7 voxels is the same to a grey
    # level, and a fixed stride keeps it deterministic.
    t1, t2 = phase_thresholds(values[::7] if values.size > 7_000_000 else values, thresholds)
    everywhere = inside.all(axis=0)
    if not everywhere.any():
        raise TwinError("specimen mask: no column lies inside the specimen in every slice")
    r0, r1, c0, c1 = inner_square(everywhere) if specimen_mask == "auto" else (0, vol.shape[1], 0, vol.shape[2])
    prism = vol[:, r0:r1, c0:c1]
    n_vox = prism.size
    grain_f = float((prism > t2).sum() / n_vox)
    pore_f = float((prism <= t1).sum() / n_vox)
    fractions = {"grain": grain_f, "bond": 1.0 - grain_f - pore_f, "pore": pore_f}

    seg = segment.segment(vol, segment.SegmentOptions(threshold=t2, specimen_mask=specimen_mask,
                                                      h_voxels=h_voxels, min_voxels=min_voxels,
                                                      keep_all_labels=keep_labels))
    n = seg.n
    if n == 0:
        raise TwinError(f"no grain of at least {min_voxels} voxels lies wholly inside the specimen "
                        f"(counts per step: {seg.counts})")
    voxels = np.bincount(seg.labels.ravel(), minlength=n + 1)[1:].astype(float)
    boxes = ndimage.find_objects(seg.labels)
    extents = np.array([[s.stop - s.start for s in b] for b in boxes], float)
    zz, yy, xx = np.nonzero(inside.any(axis=(1, 2)))[0], np.nonzero(inside.any(axis=(0, 2)))[0], \
        np.nonzero(inside.any(axis=(0, 1)))[0]
    extent = np.array([zz[-1] - zz[0] + 1, yy[-1] - yy[0] + 1, xx[-1] - xx[0] + 1], float)
    # Where a grain is kept (segment.segment): clear of the volume's faces, and with
    # the specimen mask at least edge_margin_voxels inside the specimen, the faces
    # included (the erosion sees outside the array as outside). A grain of h voxels
    # then has W - h + 1 kept placements along an axis of W = L - 2 margin voxels;
    # in voxel-centre lengths that is the window W less the extent h - 1.
    opts = segment.SegmentOptions()
    margin = opts.edge_margin_voxels if (specimen_mask == "auto" and opts.edge_margin_voxels > 0
                                         and not inside.all()) else 1
    w = minus_sampling_weights(extents - 1.0, extent - 2.0 * margin)
    finite = np.isfinite(w)
    volumes = voxels * voxel_um**3
    d = np.cbrt(6.0 * volumes / np.pi)
    wf, vf, df = w[finite], volumes[finite], d[finite]
    mean_d = float((wf * df).sum() / wf.sum())
    sd_d = float(math.sqrt((wf * (df - mean_d) ** 2).sum() / wf.sum()))
    out = {
        "voxel_size_um": float(voxel_um),
        "shape_zyx": [int(s) for s in vol.shape],
        "thresholds": [t1, t2],
        "measuring_prism": {"rows": [int(r0), int(r1)], "cols": [int(c0), int(c1)], "slices": int(vol.shape[0])},
        "volume_fractions": fractions,
        "specimen_fractions": {"grain": float((values > t2).mean()), "pore": float((values <= t1).mean())},
        "segmentation_counts": seg.counts,
        "grains": {
            "count": int(n),
            "min_voxels": int(min_voxels),
            "h_voxels": float(h_voxels),
            "mean_volume_um3": float((wf * vf).sum() / wf.sum()),
            "unweighted_mean_volume_um3": float(volumes.mean()),
            "mean_equivalent_diameter_um": mean_d,
            "equivalent_diameter_relative_sd": sd_d / mean_d,
            "equivalent_diameter_um": d.tolist(),
            "weights": [float(x) if np.isfinite(x) else None for x in w],
        },
        "definition": "fractions: voxels by the two thresholds in the measuring prism (the largest square "
                      "inside the specimen in every slice, all slices); grains: wholly inside the specimen, "
                      "at least min_voxels, weighted by the Miles-Lantuejoul minus-sampling weights "
                      "(docs/twin.md)",
    }
    if keep_labels:
        out["_labels"] = seg.all_labels
        out["_window"] = (r0, r1, c0, c1)
    return out


def volume_sections(vol: np.ndarray, est: dict, step: int = 1, min_area_um2: float = 0.0) -> list[dict]:
    """The real volume's slices measured as `vitrify analyze-image` measures images,
    but with the grain ids of the 3D segmentation instead of a 2D watershed: one row
    per slice (every ``step``-th), in the format of `analyze-image`'s "images"."""
    labels = est.get("_labels")
    if labels is None:
        raise TwinError("volume_sections: the estimate was made without keep_labels")
    t1, t2 = est["thresholds"]
    r0, r1, c0, c1 = est["_window"]
    px = est["voxel_size_um"]
    first_loose_id = int(labels.max()) + 1  # 2D ids of unlabelled grain pixels start here
    rows = []
    for z in range(0, vol.shape[0], step):
        region = phases(vol[z, r0:r1, c0:c1], t1, t2)
        lab = labels[z, r0:r1, c0:c1]
        # Grain voxels whose 3D grain was too small to be labelled stay grain, with
        # their own ids from a 2D labelling, so no grain pixel is left without a section.
        grain = lab.astype(np.int64)  # 0 where no 3D grain
        loose = (region == REGION_GRAIN) & (grain == 0)
        if loose.any():
            from scipy import ndimage

            extra, _ = ndimage.label(loose)
            grain[loose] = extra[loose] + (first_loose_id - 1)
        ids = np.where(region == REGION_GRAIN, grain - 1, -1).astype(np.int32)
        _, dense = np.unique(ids, return_inverse=True)
        dense = dense.reshape(ids.shape).astype(np.int32) - (1 if (ids < 0).any() else 0)
        im = SectionImage(2, (z + 0.5) * px, float(px), (c0 * px, r0 * px), region, dense)
        rows.append({"image": f"slice {z}", "thresholds": [t1, t2], "window_rows_cols": [r0, r1, c0, c1],
                     "pixel_um": px, **section_statistics(im, min_area_um2)})
    return rows


def twin_spec(est: dict, source: str, native, in_box: int = 90, seed: int = 1,
              ct_volume: str = "", ct_library: str = "", contacts: str = "none") -> dict:
    """A complete spec whose element matches the estimate: the grain and bond
    fractions, the mean grain volume (so the grains per volume), and for convex grains
    the spread of sizes. The element holds about ``in_box`` grains. ``contacts =
    "jammed"`` packs them with contacts like the real ones (packing.contacts, with
    sticky sweeps after the removal; the contact range 1.5 % of the grain size).

    The nominal size that gives the measured mean volume is found by making the
    grains once at 100 um and scaling by the cube root of the volume ratio (volume
    scales with size cubed for a fixed seed and shapes)."""
    from ..pipeline.params import grain_params
    from ..spec import validate

    f = est["volume_fractions"]
    g = est["grains"]
    if source not in ("convex", "ct"):
        raise TwinError(f"source: must be 'convex' or 'ct', got {source!r}")
    if not 0.0 < f["grain"] < 1.0 or not 0.0 < f["bond"] < 1.0:
        raise TwinError(f"fractions: grain and bond must lie in (0, 1), got {f}")
    # Twice the grains the box holds: the packed cloud must cover the box at the
    # fraction (1.4 times jammed below 0.516 on the shared stack's twin).
    count = 2 * int(in_box)
    spec = {"seed": int(seed),
            "grains": {"count": count, "size_um": 100.0, "volume_fraction": round(f["grain"], 4)},
            "bond": {"volume_fraction": round(f["bond"], 4), "growth": {"alpha1_deg": [30.0, 60.0]}}}
    if source == "convex":
        spec["grains"].update({"shape": "mixed", "size_spread": round(min(1.0, g["equivalent_diameter_relative_sd"]), 4)})
        s = validate(spec)
        grains = native.make_grains(grain_params(s, native), s["seed"])
    else:
        if not ct_volume:
            raise TwinError("source 'ct': the CT volume is needed")
        spec["grains"].update({"source": "ct", "ct": {"volume": ct_volume, "voxel_size_um": est["voxel_size_um"],
                                                      "library": ct_library}})
        s = validate(spec)
        from ..pipeline.grain_sources import library_grains

        grains, _ = library_grains(s, native, extract=True)
    v100 = float(np.mean([gr.volume for gr in grains]))
    size = 100.0 * (g["mean_volume_um3"] / v100) ** (1.0 / 3.0)
    spec["grains"]["size_um"] = float(f"{size:.6g}")
    box = (in_box * g["mean_volume_um3"] / f["grain"]) ** (1.0 / 3.0)
    spec["element"] = {"size_um": float(f"{box:.6g}")}
    if contacts != "none":
        # Twice the grains the box holds cover it also jammed (the shared stack's twin
        # jams at 0.65: a cell 1.16 times the box's edge).
        # Sticky sweeps after the removal bring more contacts (docs/twin.md: stickiness
        # 12 keeps 55.8 % and 49.8 % of the sections touching for seeds 1 and 2, 6 keeps
        # 51.4 % and 49.8 %; 20 gives what 12 gives: no contact is then ever lost).
        spec["packing"] = {"contacts": contacts, "contact_range_um": float(f"{0.015 * size:.3g}"),
                           "stickiness": 12.0, "relax_sweeps": 500}
    # The paper's right element's cells per grain: 155 um^3 tetrahedra at 91 um. The
    # gap between grains stays the default 1 um, not scaled: real grains touch, and a
    # wider gap moves the gap distribution away from the real one (docs/twin.md).
    spec["mesh"] = {"max_tet_volume_um3": float(f"{155.0 * (size / 91.0) ** 3:.6g}")}
    return validate(copy.deepcopy(spec))


TWIN_FILES = ("estimate.json", "sizes.png", "real_3d_labels.json", "convex.toml", "ct.toml")


def twin_folder(path: str, inputs=()):
    """The output folder of a twin (``io.run_folder.RunFolder``), to open before the
    work, so that a folder that cannot take it is refused before it."""
    from ..io.run_folder import RunFolder

    return RunFolder(path, "estimate.json", names=TWIN_FILES, inputs=inputs,
                     marker_keys=("volume_fractions", "grains", "voxel_size_um"))


def write_twin(folder, est: dict, labels_doc: dict, specs: dict[str, dict]) -> None:
    """Write a twin's files into its output folder (a path, or an open ``twin_folder``)
    as one set switched in whole; the files of an older twin that this one does not
    rewrite (the spec of a grain source not asked for now) go too, so every file
    beside estimate.json is of this run."""
    from ..spec import to_toml

    if isinstance(folder, str):
        with twin_folder(folder) as f:
            return write_twin(f, est, labels_doc, specs)
    staged = folder.stage()
    size_plot(est, staged.path("sizes.png"))
    staged.write_json("real_3d_labels.json", labels_doc)
    for source, sp in specs.items():
        staged.write_text(f"{source}.toml", to_toml(sp))
    staged.write_json("estimate.json", est)
    folder.commit("twin")


def size_plot(est: dict, path: str) -> None:
    """Histogram of the grains' volume-equivalent diameters, plain and minus-sampling
    weighted, with the weighted mean."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = est["grains"]
    d = np.asarray(g["equivalent_diameter_um"], float)
    w = np.array([np.nan if x is None else x for x in g["weights"]], float)
    ok = np.isfinite(w)
    fig, ax = plt.subplots(figsize=(6, 3.6), dpi=100)
    bins = np.histogram_bin_edges(d, bins=30)
    ax.hist(d, bins=bins, density=True, alpha=0.5, color="#999999", label=f"grains wholly inside (n = {len(d)})")
    ax.hist(d[ok], bins=bins, weights=w[ok], density=True, histtype="step", lw=2, color="#3a7ec0",
            label="minus-sampling weighted")
    ax.axvline(g["mean_equivalent_diameter_um"], color="#3a7ec0", ls="--", lw=1)
    ax.set_xlabel("volume-equivalent diameter (µm)")
    ax.set_ylabel("density (number)")
    ax.set_title(f"grain sizes at {est['voxel_size_um']:g} µm voxels")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
