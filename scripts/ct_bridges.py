#!/usr/bin/env python3
"""Bond partners per grain in the real CT stack, in 3D, beside the model's
(docs/bond.md, "Bridges per grain: the real stack and the model").

    /usr/bin/python3 scripts/ct_bridges.py [--volume SLICES] [--voxel-um 15] [-o DIR]
        [--model-report REPORT.json] [--model-element DIR] [--paper-report REPORT.json]
        [--min-neck-voxels 4] [--min-voxels 27] [--h 2]

The real side: `twin.estimate` (as `vitrify twin` calls it) gives the thresholds and the
3D grain labels; in its measuring prism the three phases by those thresholds and the
labels (grains of fewer than --min-voxels voxels dropped, as twin.py drops them as
noise) go to `analysis.bond_contacts`: neck voxels (bond voxels with both grains in
their 3 x 3 x 3 neighbourhood), bridged pairs (at least --min-neck-voxels of them),
direct contacts, and partners of the grains wholly inside the prism. Reach 2 (5 x 5 x 5)
and other minimum neck sizes are given as the sensitivity of the definition.

The model side, for the convex digital twin (`vitrify twin ... --grains convex`, then
`vitrify generate convex.toml`): the report's `bridges_per_grain` (--model-report,
every grain in the box); with --model-element (the element's folder) also the bridges
of the grains the box does not cut, from element.vtu (a bridge's grains are the two
grains its cells share most mesh points with), and the element voxelised at the real
voxel size and measured by the same `bond_contacts` as the real stack. --paper-report
adds the paper's first element (`vitrify generate -o DIR -q`) for reference.

Into DIR (a staged set, summary.json last): summary.json, pairs_real.csv (every pair:
i, j, neck voxels, contact faces) and bridges_per_grain.png.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "addon"))

from vitrify.analysis import bond_contacts as bcm  # noqa: E402
from vitrify.analysis import images, twin  # noqa: E402
from vitrify.ct import volume  # noqa: E402
from vitrify.analysis.sections import section_image  # noqa: E402
from vitrify.io.regions import tet_regions  # noqa: E402
from vitrify.io.staging import StagedSet  # noqa: E402
from vitrify.io.vtu import read_vtu  # noqa: E402

T0 = time.perf_counter()


def say(what: str) -> None:
    print(f"[{time.perf_counter() - T0:7.1f} s] {what}", file=sys.stderr, flush=True)


def real_side(path: str, voxel_um: float, min_voxels: int, h: float):
    """Phases and labels of the measuring prism of the stack, and the estimate."""
    vol = volume.read_volume(path, voxel_um)
    say(f"read {path}: {vol.data.shape}")
    est = twin.estimate(vol.data, voxel_um, None, "auto", h, min_voxels, keep_labels=True)
    t1, t2 = est["thresholds"]
    r0, r1, c0, c1 = est["_window"]
    say(f"estimate: thresholds {t1:g} {t2:g}, prism rows {r0}:{r1} cols {c0}:{c1}")
    phase = images.phases(np.asarray(vol.data[:, r0:r1, c0:c1]), t1, t2)
    all_labels = est["_labels"]
    sizes = np.bincount(all_labels.ravel())
    labels = all_labels[:, r0:r1, c0:c1].copy()
    # Specks below min_voxels are noise for twin.estimate; they stay grain but are
    # nobody's partner.
    labels[sizes[labels] < min_voxels] = 0
    return phase, labels, est


def with_min_neck(bc: bcm.BondContacts, m: int) -> dict:
    """Partners per inner grain with another minimum neck size (same pairs)."""
    keep = bc.neck_voxels >= m
    deg = np.bincount(bc.pairs[keep].ravel(), minlength=int(bc.pairs.max(initial=0)) + 1)
    p = np.zeros(len(bc.inner), np.int64)
    ok = bc.inner < len(deg)
    p[ok] = deg[bc.inner[ok]]
    return {"min_neck_voxels": int(m), "partners_mean": float(p.mean()) if len(p) else 0.0,
            "no_partner_share": float((p == 0).mean()) if len(p) else 0.0}


def report_side(path: str) -> dict:
    with open(path, encoding="utf-8") as fh:
        r = json.load(fh)
    h = {int(k): int(v) for k, v in r["bridges_per_grain"].items()}
    n = sum(h.values())
    out = {"report": os.path.abspath(path), "bridges": int(r["bridges"]), "grains_in_box": int(r["grains_in_box"]),
            "grains_cut_by_box": int(r["grains_cut_by_box"]),
            "partners_histogram": {k: h.get(k, 0) for k in range(max(h) + 1)},
            "partners_mean": float(sum(k * v for k, v in h.items()) / n),
            "max_bounding_radius_um": float(r["grains"]["max_bounding_radius_um"]),
            "adjacency_factor": r["spec"]["bond"]["adjacency_factor"],
            "skip_occluded": r["spec"]["bond"]["skip_occluded"],
            "skip_unspannable": r["spec"]["bond"]["skip_unspannable"],
            "bond_volume_fraction": float(r["bond_volume_fraction"])}
    out["eq1_alone_partners_per_grain"] = eq1_candidates(path, out)
    return out


def eq1_candidates(report_path: str, rep: dict) -> dict | None:
    """Partners per grain in the box that eq. 1 alone would bridge (both filters off):
    pairs of in-box grains whose centroids are closer than R r_bs,max, at the ends and
    middle of the adjacency factor's range and as expected with R uniform in it (a
    pair with d in [R0, R1] r_bs,max is bridged with probability (R1 - d / r_bs,max) /
    (R1 - R0)). From grains.json beside the report; None without it."""
    path = os.path.join(os.path.dirname(os.path.abspath(report_path)), "grains.json")
    if not os.path.isfile(path):
        return None
    with open(path, encoding="utf-8") as fh:
        grains = [g for g in json.load(fh)["grains"] if g["in_box"]]
    c = np.array([g["centroid_um"] for g in grains], float)
    d = np.linalg.norm(c[:, None] - c[None], axis=2)[np.triu_indices(len(c), 1)] / rep["max_bounding_radius_um"]
    r0, r1 = rep["adjacency_factor"]
    per = 2.0 / len(c)
    return {"R": {str(r): float((d < r).sum() * per) for r in (r0, 0.5 * (r0 + r1), r1)},
            "expected_R_uniform": float(np.clip((r1 - d) / (r1 - r0), 0.0, 1.0).sum() * per)}


def element_bridge_pairs(points, tets, cells) -> tuple[np.ndarray, int]:
    """(bridge, grain_a, grain_b) of every bridge with cells in the element: the two
    grains whose mesh points its cells share most (a profile may graze a third grain),
    and the number of bridges with cells on fewer than two grains."""
    gid, bid = cells["grain_id"], cells["bridge_id"]
    vertex_grain = np.full(len(points), -1, np.int64)
    g = gid >= 0
    vertex_grain[tets[g].ravel()] = np.repeat(gid[g], 4)
    b = bid >= 0
    vb = np.repeat(bid[b], 4)
    vg = vertex_grain[tets[b].ravel()]
    ok = vg >= 0
    keys, counts = np.unique(np.stack([vb[ok], vg[ok]], axis=1), axis=0, return_counts=True)
    order = np.lexsort((-counts, keys[:, 0]))
    keys = keys[order]
    first = np.ones(len(keys), bool)
    first[1:] = keys[1:, 0] != keys[:-1, 0]
    rank = np.arange(len(keys)) - np.maximum.accumulate(np.where(first, np.arange(len(keys)), 0))
    top1, top2 = keys[rank == 0], keys[rank == 1]
    both = np.intersect1d(top1[:, 0], top2[:, 0])
    a = top1[np.isin(top1[:, 0], both), 1]
    c = top2[np.isin(top2[:, 0], both), 1]
    lonely = len(np.unique(bid[b])) - len(both)
    return np.stack([both, np.minimum(a, c), np.maximum(a, c)], axis=1), int(lonely)


def voxelise(points, tets, cells, voxel_um: float):
    """Phase codes and grain labels (grain id + 1), (z, y, x), at the centres of the
    voxels of edge voxel_um that fit in the element's box: a stack of section images
    (analysis.sections.section_image, each pixel labelled by the tetrahedron its centre
    lies in) at the voxel centres' heights."""
    region = tet_regions(cells["grain_id"], cells["bridge_id"])
    lo, hi = points.min(axis=0), points.max(axis=0)
    nz = int(np.floor((hi[2] - lo[2]) / voxel_um))
    phase, labels = [], []
    for k in range(nz):
        im = section_image(points, tets, region, cells["grain_id"], 2, lo[2] + (k + 0.5) * voxel_um, voxel_um)
        phase.append(im.region[::-1])  # row 0 of an image is its largest y
        labels.append(np.where(im.grain >= 0, im.grain + 1, 0)[::-1])
    return np.stack(phase), np.stack(labels).astype(np.int32)


def model_element_side(folder: str, voxel_um: float, min_neck: int) -> dict:
    points, tets, cells = read_vtu(os.path.join(folder, "element.vtu"))
    with open(os.path.join(folder, "grains.json"), encoding="utf-8") as fh:
        grains = json.load(fh)["grains"]
    uncut = np.array(sorted(g["id"] for g in grains if g["in_box"] and not g["cut_by_box"]), np.int64)
    pairs, lonely = element_bridge_pairs(points, tets, cells)
    deg = np.bincount(pairs[:, 1:].ravel(), minlength=max(g["id"] for g in grains) + 1)
    p = deg[uncut]
    out = {"uncut_grains": int(len(uncut)), "bridges_with_cells": int(len(pairs) + lonely),
           "bridges_on_fewer_than_two_grains": lonely,
           "uncut_partners_histogram": {int(k): int(c) for k, c in enumerate(np.bincount(p, minlength=1))},
           "uncut_partners_mean": float(p.mean())}
    say(f"model element: {len(tets)} tetrahedra, {len(pairs)} bridges with cells on two grains, "
        f"uncut grains {len(uncut)}: {p.mean():.2f} partners")
    phase, labels = voxelise(points, tets, cells, voxel_um)
    frac = np.bincount(phase.ravel(), minlength=3) / phase.size
    bc = bcm.bond_contacts(phase, labels, min_neck)
    s = bcm.summary(bc, voxel_um)
    # How many of the voxel-measured bridges are bridges of the model, and the reverse.
    base = int(labels.max()) + 1
    true_keys = set(((pairs[:, 1] + 1) * base + pairs[:, 2] + 1).tolist())
    got = bc.pairs[bc.bridged]
    got_keys = set((got[:, 0] * base + got[:, 1]).tolist())
    inner = set(bc.inner.tolist())
    true_inner = {k for k in true_keys if k // base in inner and k % base in inner}
    got_inner = {k for k in got_keys if k // base in inner and k % base in inner}
    out["voxelised"] = {"shape_zyx": list(phase.shape), "voxel_um": voxel_um,
                        "fractions": {"pore": float(frac[0]), "grain": float(frac[1]), "bond": float(frac[2])},
                        **s,
                        "inner_pairs_model_bridges": len(true_inner),
                        "inner_pairs_measured_bridges": len(got_inner),
                        "inner_pairs_both": len(true_inner & got_inner)}
    say(f"model voxelised {phase.shape}: {s['partners_mean']:.2f} partners per inner grain "
        f"({s['inner_grains']} grains); of {len(true_inner)} model bridges between inner grains "
        f"{len(true_inner & got_inner)} measured, {len(got_inner - true_inner)} measured that are none")
    return out


def figure(path: str, real: dict, model: dict | None, paper: dict | None, model_el: dict | None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series = [("real stack, inner grains (n = %d), mean %.2f" % (real["inner_grains"], real["partners_mean"]),
               real["partners_histogram"], "#555555")]
    if model_el:
        v = model_el["voxelised"]
        series.append(("convex twin voxelised at %g µm, inner grains (n = %d), mean %.2f"
                       % (v["voxel_um"], v["inner_grains"], v["partners_mean"]), v["partners_histogram"], "#9ecae1"))
        series.append(("convex twin, model bridges, uncut grains (n = %d), mean %.2f"
                       % (model_el["uncut_grains"], model_el["uncut_partners_mean"]),
                       model_el["uncut_partners_histogram"], "#3a7ec0"))
    if model:
        series.append(("convex twin, report (all %d grains in box), mean %.2f"
                       % (model["grains_in_box"], model["partners_mean"]), model["partners_histogram"], "#08306b"))
    if paper:
        series.append(("paper's first element, report (%d grains), mean %.2f"
                       % (paper["grains_in_box"], paper["partners_mean"]), paper["partners_histogram"], "#d08c2a"))
    kmax = max(max(int(k) for k in h) for _, h, _ in series)
    fig, ax = plt.subplots(figsize=(8, 4.2), dpi=100)
    width = 0.8 / len(series)
    for n, (label, h, colour) in enumerate(series):
        total = sum(h.values())
        ks = np.arange(kmax + 1)
        share = np.array([h.get(k, h.get(str(k), 0)) for k in ks], float) / total
        ax.bar(ks - 0.4 + (n + 0.5) * width, share, width, color=colour, label=label)
    ax.set_xlabel("bond partners per grain")
    ax.set_ylabel("share of grains")
    ax.set_title("Bond bridges per grain: real CT stack (3D, %g µm voxels) and the model" % real["voxel_um"])
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--volume", default=os.path.normpath(os.path.join(ROOT, "..", "shared", "data",
                                                                      "ct-bonded-sand", "slices")))
    ap.add_argument("--voxel-um", type=float, default=15.0)
    ap.add_argument("--min-voxels", type=int, default=27, help="smaller grains are noise (as vitrify twin)")
    ap.add_argument("--h", type=float, default=2.0, help="watershed saddle depth, voxels (as vitrify twin)")
    ap.add_argument("--min-neck-voxels", type=int, default=bcm.DEFAULT_MIN_NECK_VOXELS)
    ap.add_argument("--model-report", default="", help="report.json of the convex twin's element")
    ap.add_argument("--model-element", default="", help="the convex twin's element folder (element.vtu, grains.json)")
    ap.add_argument("--paper-report", default="", help="report.json of the paper's first element")
    ap.add_argument("-o", "--output", required=True)
    args = ap.parse_args()
    if not args.voxel_um > 0:
        raise bcm.BondContactError(f"--voxel-um: must be > 0, got {args.voxel_um}")

    phase, labels, est = real_side(args.volume, args.voxel_um, args.min_voxels, args.h)
    timings = {"estimate_s": time.perf_counter() - T0}
    t = time.perf_counter()
    bc = bcm.bond_contacts(phase, labels, args.min_neck_voxels)
    timings["bond_contacts_s"] = time.perf_counter() - t
    real = bcm.summary(bc, args.voxel_um)
    real["prism_shape_zyx"] = list(phase.shape)
    real["thresholds"] = est["thresholds"]
    real["sensitivity_min_neck"] = [with_min_neck(bc, m) for m in (1, 2, 4, 9, 16, 25)]
    t = time.perf_counter()
    bc2 = bcm.bond_contacts(phase, labels, args.min_neck_voxels, reach=2)
    timings["bond_contacts_reach2_s"] = time.perf_counter() - t
    s2 = bcm.summary(bc2, args.voxel_um)
    real["reach_2"] = {k: s2[k] for k in ("partners_mean", "partners_histogram", "bridged_pairs",
                                          "neck_area_um2", "inner_pairs")}
    say(f"real: {real['inner_grains']} inner grains, {real['partners_mean']:.2f} bond partners "
        f"(reach 2: {s2['partners_mean']:.2f}), {real['contact_partners_mean']:.2f} contact partners; "
        f"bond_contacts {timings['bond_contacts_s']:.1f} s")

    model = report_side(args.model_report) if args.model_report else None
    paper = report_side(args.paper_report) if args.paper_report else None
    model_el = None
    if args.model_element:
        t = time.perf_counter()
        model_el = model_element_side(args.model_element, args.voxel_um, args.min_neck_voxels)
        timings["model_element_s"] = time.perf_counter() - t
    timings["total_s"] = time.perf_counter() - T0
    summary = {"volume": os.path.abspath(args.volume), "real": real, "model_convex_twin": model,
               "model_convex_twin_element": model_el, "paper_first_element": paper, "timings": timings,
               "definition": "neck voxels of (i, j): bond voxels with grains i and j in their 3 x 3 x 3 "
                             "neighbourhood; bridged: at least min_neck_voxels of them; partners counted for "
                             "grains wholly inside the window (analysis/bond_contacts.py, docs/bond.md)"}

    print(json.dumps({"real_partners_histogram": real["partners_histogram"],
                      "real_partners_mean": real["partners_mean"],
                      "real_neck_area_um2": real["neck_area_um2"],
                      "real_contact_pairs": real["contact_pairs"], "real_inner_pairs": real["inner_pairs"],
                      "model_partners_mean": model and model["partners_mean"],
                      "paper_partners_mean": paper and paper["partners_mean"]}, indent=1))
    with StagedSet(args.output, "summary.json", replaces=("pairs_real.csv", "bridges_per_grain.png")) as staged:
        rows = ["i,j,neck_voxels,contact_faces"] + [f"{a},{b},{n},{c}" for (a, b), n, c in
                                                    zip(bc.pairs.tolist(), bc.neck_voxels.tolist(),
                                                        bc.contact_faces.tolist())]
        staged.write_text("pairs_real.csv", "\n".join(rows) + "\n")
        figure(staged.path("bridges_per_grain.png"), real, model, paper, model_el)
        staged.write_json("summary.json", summary)
        staged.commit()
    say(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except bcm.BondContactError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
