#!/usr/bin/env python3
"""The digital twin of a real CT stack, end to end (docs/twin.md): estimate
the stack's composition and grain sizes, generate matching elements with convex and
with CT grains, cut them, and compare the cuts with the real slices.

    /usr/bin/python3 scripts/digital_twin.py [--volume SLICES] [--voxel-um 15] [--out DIR]
        [--library DIR] [--grains convex|ct|both] [--in-box 90] [--sections 80] [--min-area-px 9]
        [--real-2d REAL.json] [--reuse]

Every step is a `vitrify` command, printed before it runs, so the chain can be re-run
by hand; with --reuse the steps whose output is there are skipped. The real slices
are analysed in 2D at the volume's thresholds (from the estimate). Into DIR it writes:
- twin/ (vitrify twin): estimate.json, sizes.png, real_3d_labels.json, convex.toml, ct.toml;
- real_2d.json (vitrify analyze-image of every slice, 2D watershed), unless --real-2d;
- per grain source: the element (SOURCE/), its sections, and two reports,
  SOURCE_vs_real_3d.html and SOURCE_vs_real_2d.html;
- summary.json, written last (a failed step leaves none): the time of every step and
  the main numbers side by side;
- cuts.png: a real slice (the measuring window, in three phases) beside a section of
  each twin at the same scale, and diameters.png: the section diameters of all sides.
Model sections use the real pixel size and the same detection limit (--min-area-px
pixels of area) as the real slices, so both are measured alike.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class StepFailed(Exception):
    pass


def vitrify(*args: str) -> float:
    cmd = [sys.executable, "-m", "vitrify", *args]
    print("$ vitrify " + " ".join(args), flush=True)
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "addon") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    t = time.perf_counter()
    if subprocess.run(cmd, env=env).returncode != 0:
        raise StepFailed("vitrify " + " ".join(args))
    return time.perf_counter() - t


def figures(out: str, volume: str, est: dict, sources, columns: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from PIL import Image

    from vitrify.analysis import images as ia
    from vitrify.analysis.sections import GREY
    from vitrify.ct.volume import read_volume

    vol = read_volume(volume, est["voxel_size_um"]).data
    z = vol.shape[0] // 2
    p = est["measuring_prism"]
    region = ia.phases(vol[z, p["rows"][0]:p["rows"][1], p["cols"][0]:p["cols"][1]], *est["thresholds"])
    lut = np.zeros(256, np.uint8)
    for r, g in GREY.items():
        lut[r] = g
    px = est["voxel_size_um"]
    models = [(f"{src} twin, section 0", np.asarray(Image.open(os.path.join(out, src, "sections", "section_00.png"))))
              for src in sources]
    # The real slice cut to the size of the model sections: same scale, same field.
    n = max((max(img.shape) for _, img in models), default=max(region.shape))
    panels = [(f"real slice {z} (a {n * px / 1000:.2f} mm square of the window)", lut[region[:n, :n]])] + models
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 4.9), dpi=100)
    side = max(max(img.shape) for _, img in panels) * px / 1000
    for ax, (title, img) in zip(np.atleast_1d(axes), panels):
        h, w = img.shape
        ax.imshow(img, cmap="gray", vmin=0, vmax=255, extent=(0, w * px / 1000, 0, h * px / 1000),
                  interpolation="nearest")
        ax.set_xlim(0, side)
        ax.set_ylim(0, side)
        ax.set_facecolor("#cfdcec")  # outside the image (pores are white)
        ax.set_title(title)
        ax.set_xlabel("mm")
    fig.suptitle(f"grains grey, bond black, pores white; {px:g} µm pixels, all at the same scale")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "cuts.png"))
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.4, 3.8), dpi=100)
    vals = {name: np.concatenate([np.asarray((r.get("statistics", r))["equivalent_diameter_um"]["values"], float)
                                  for r in doc.get("images", doc.get("sections", []))]) for name, doc in columns.items()}
    bins = np.histogram_bin_edges(np.concatenate(list(vals.values())), bins=30)
    for name, v in vals.items():
        ax.hist(v, bins=bins, density=True, histtype="step", lw=2, label=f"{name} (n = {len(v)})")
    ax.set_xlabel("equivalent diameter of grain sections (µm)")
    ax.set_ylabel("density")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "diameters.png"))
    plt.close(fig)


def main() -> int:
    sys.path.insert(0, os.path.join(ROOT, "addon"))
    from vitrify.spec.presets import shared_data

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--volume", default=os.path.join(shared_data(), "ct-bonded-sand", "slices"))
    ap.add_argument("--voxel-um", type=float, default=15.0)
    ap.add_argument("--mask", choices=("auto", "none"), default="auto", help="specimen mask")
    ap.add_argument("--out", default="twin-out")
    ap.add_argument("--library", default="", help="grain library of the volume (else the cache)")
    ap.add_argument("--grains", choices=("convex", "ct", "both"), default="both")
    ap.add_argument("--in-box", type=int, default=90, help="grains in the twin's element")
    ap.add_argument("--contacts", choices=("none", "jammed"), default="none",
                    help="packing.contacts of the twin's specs (docs/twin.md)")
    # 20 planes cut about 250 grain sections of the twin: the share of touching sections
    # then moved by up to 11 points between plane sets (docs/twin.md, "More planes").
    ap.add_argument("--sections", type=int, default=80, help="random planes per element")
    ap.add_argument("--min-area-px", type=float, default=9.0, help="detection limit, pixels of area")
    ap.add_argument("--real-2d", default="", help="reuse this 'vitrify analyze-image' output")
    ap.add_argument("--reuse", action="store_true",
                    help="skip the steps whose complete output is already in --out (the comparison is always redone)")
    args = ap.parse_args()

    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    px = args.voxel_um
    min_area = f"{args.min_area_px * px * px:g}"
    # summary.json marks a complete run: the old one goes before anything else.
    if os.path.exists(os.path.join(out, "summary.json")):
        os.remove(os.path.join(out, "summary.json"))
    times: dict[str, float] = {}
    tw = os.path.join(out, "twin")

    def done(path):  # --reuse: a step whose complete output exists is not run again
        return args.reuse and os.path.exists(path)

    if not done(os.path.join(tw, "estimate.json")):
        times["twin"] = vitrify("twin", args.volume, "--voxel-um", f"{px:g}", "--mask", args.mask,
                                "--min-area-um2", min_area, "--grains", args.grains, "--in-box", str(args.in_box),
                                "--contacts", args.contacts,
                                *(("--library", args.library) if args.library else ()), "-o", tw)
    with open(os.path.join(tw, "estimate.json"), encoding="utf-8") as fh:
        t1, t2 = json.load(fh)["thresholds"]
    real_2d = args.real_2d or os.path.join(out, "real_2d.json")
    if not args.real_2d:
        if not os.path.isdir(args.volume):
            print(f"{args.volume} is not a folder of slices: no 2D analysis (give --real-2d)")
            real_2d = ""
        elif not done(real_2d):
            # The volume's thresholds, so that the 2D and the 3D measurements of the
            # real slices differ only in how they find the grain sections.
            times["analyze-image"] = vitrify("analyze-image", args.volume, "--pixel-um", f"{px:g}", "--mask", args.mask,
                                             "--thresholds", f"{t1:g}", f"{t2:g}", "--min-area-um2", min_area,
                                             "-o", real_2d)
    sources = ("convex", "ct") if args.grains == "both" else (args.grains,)
    for src in sources:
        el = os.path.join(out, src)
        if not done(os.path.join(el, "report.json")):
            times[f"{src} generate"] = vitrify("generate", os.path.join(tw, f"{src}.toml"), "-o", el, "--quiet")
        if not done(os.path.join(el, "sections", "sections.json")):
            times[f"{src} section"] = vitrify("section", el, "--random", str(args.sections), "--pixel-um", f"{px:g}",
                                              "--min-area-um2", min_area)
        vitrify("compare", el, os.path.join(tw, "real_3d_labels.json"), "-o", os.path.join(out, f"{src}_vs_real_3d.html"))
        if real_2d:
            vitrify("compare", el, real_2d, "-o", os.path.join(out, f"{src}_vs_real_2d.html"))

    def load(path):
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)

    est = load(os.path.join(tw, "estimate.json"))
    columns = {"real (3D labels)": load(os.path.join(tw, "real_3d_labels.json"))}
    if real_2d:
        columns["real (2D watershed)"] = load(real_2d)
    for src in sources:
        columns[f"{src} twin"] = load(os.path.join(out, src, "sections", "sections.json"))
    keys = [("area_fractions", "grain"), ("area_fractions", "bond"), ("area_fractions", "pore"),
            ("grains_per_mm2", None), ("equivalent_diameter_um", None), ("nearest_neighbour_um", None),
            ("gap_um", None), ("bond_contacts", None)]
    table = {}
    for name, doc in columns.items():
        row = {}
        for k, sub in keys:
            v = doc.get(k)
            v = v.get(sub) if (sub and v) else v
            if v:
                row[k if sub is None else sub] = {"mean": v["mean"], "ci95": v["ci95"]}
        table[name] = row
    ks = {}
    for src in sources:
        for side in ("real_3d", "real_2d"):
            f = os.path.join(out, f"{src}_vs_{side}_numbers.json")
            if os.path.exists(f):
                ks[f"{src} vs {side}"] = {d["quantity"]: d["ks_distance"] for d in load(f)["distributions"]}
    summary = {"volume": args.volume, "voxel_size_um": px, "min_section_area_um2": float(min_area),
               "estimate": {"volume_fractions": est["volume_fractions"],
                            "mean_grain_volume_um3": est["grains"]["mean_volume_um3"],
                            "mean_equivalent_diameter_um": est["grains"]["mean_equivalent_diameter_um"],
                            "equivalent_diameter_relative_sd": est["grains"]["equivalent_diameter_relative_sd"]},
               "seconds": times, "means": table, "ks_distance": ks}
    figures(out, args.volume, est, sources, columns)
    with open(os.path.join(out, "summary.json"), "w", encoding="utf-8") as fh:
        json.dump(summary, fh, indent=1)
        fh.write("\n")
    names = list(table)
    print("\n" + "quantity".ljust(24) + "".join(n.rjust(22) for n in names))
    for k, sub in keys:
        label = sub or k
        cells = [f"{table[n][label]['mean']:.4g}" if label in table[n] else "-" for n in names]
        print(label.ljust(24) + "".join(c.rjust(22) for c in cells))
    for pair, d in ks.items():
        print(f"KS {pair}: " + ", ".join(f"{q} {v:.3f}" for q, v in d.items()))
    print("seconds: " + ", ".join(f"{k} {v:.0f}" for k, v in times.items()))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except StepFailed as exc:
        print(f"digital_twin: this step failed (its message is above), no summary written: {exc}", file=sys.stderr)
        sys.exit(1)
