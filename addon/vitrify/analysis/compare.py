"""Model against reality (the quantitative comparison of real and modelled structure
cuts the paper calls for, section 5 and Fig. 17): the statistics of a model's sections
(`vitrify section`, DIR/sections/sections.json) next to those of real images
(`vitrify analyze-image`), as one HTML report with its plots beside it.

For each distribution (section areas, equivalent diameters, nearest-neighbour
distances, gaps, bond contacts) the values of all sections or images are pooled, and
the two-sample Kolmogorov-Smirnov distance (the largest gap between the empirical
distribution functions) says how far apart they are: 0 for identical, 1 for disjoint."""

from __future__ import annotations

import html
import json
import os

import numpy as np

from ..errors import InputError
from ..io.staging import atomic_path, write_atomic

DISTRIBUTIONS = [("equivalent_diameter_um", "equivalent diameter of grain sections (µm)"),
                 ("section_area_um2", "grain section area (µm²)"),
                 ("nearest_neighbour_um", "nearest-neighbour distance of section centroids (µm)"),
                 ("gap_um", "edge-to-edge gap to the nearest section (µm)"),
                 ("bond_contacts", "bond contacts per grain section")]


class CompareError(InputError):
    """An input that is not a statistics file of the expected kind."""


def _load(path: str, kind: str) -> list[dict]:
    from ..files import read_small_text

    try:
        doc = json.loads(read_small_text(path, "statistics file"))
    except RecursionError:
        raise CompareError(f"{path}: not JSON (nested too deeply)") from None
    except ValueError as exc:
        raise CompareError(f"{path}: not JSON ({exc})") from None
    what = "a 'vitrify section' sections.json" if kind == "model" else "a 'vitrify analyze-image' statistics file"
    try:
        if kind == "model":
            _check_sections_match(path, doc)
            rows = [dict(s["statistics"], area_fractions=s["area_fractions"], pixel_um=s["pixel_um"])
                    for s in doc["sections"]]
        else:
            rows = list(doc["images"])
        if not rows:
            raise CompareError(f"{path}: no sections or images in it")
        for k, r in enumerate(rows):
            _check_row(r, k)
        from .sections import over_sections

        over_sections(rows)  # every number the report needs is there and a number
    except CompareError as exc:
        if str(exc).startswith(path):
            raise
        raise CompareError(f"{path}: not {what} ({exc})") from None
    except (KeyError, TypeError, ValueError, AttributeError, IndexError, OverflowError) as exc:
        raise CompareError(f"{path}: not {what} ({type(exc).__name__}: {exc})") from None
    return rows


def _finite(x, where: str) -> float:
    """A number (not a boolean) of at most 1e15 in magnitude: what the statistics hold
    (um, um^2, counts), and what the histograms can bin."""
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not abs(float(x)) <= 1e15:
        raise CompareError(f"{where}: expected a finite number, got {x!r}"[:200])
    return float(x)


def _check_row(r, k: int) -> None:
    if not isinstance(r, dict):
        raise CompareError(f"entry {k}: expected a table, got {type(r).__name__}")
    for key in ("pixel_um", "min_section_area_um2"):
        if key in r:
            _finite(r[key], f"entry {k} {key}")
    for key, _ in DISTRIBUTIONS:
        d = r.get(key)
        if not d:
            continue
        values = d["values"]
        if not isinstance(values, list):
            raise CompareError(f"entry {k} {key}.values: expected a list of numbers")
        for v in values:
            _finite(v, f"entry {k} {key}.values")


def _check_sections_match(path: str, doc: dict) -> None:
    """sections.json beside a generated element must be of that element: a newer
    element with older sections would be compared silently otherwise."""
    vtu = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(path))), "element.vtu")
    if os.path.basename(os.path.dirname(os.path.abspath(path))) != "sections" or not os.path.isfile(vtu):
        return
    from ..files import sha256_file

    if doc.get("element_sha256") != sha256_file(vtu):
        raise CompareError(f"{path}: was not made from the element beside it ({vtu}): run 'vitrify section' "
                           "on that folder again")


def _is_numbers_file(path: str) -> bool:
    from ..files import read_small_text

    try:
        doc = json.loads(read_small_text(path, "numbers file"))
    except (InputError, ValueError, RecursionError):
        return False
    return isinstance(doc, dict) and {"measured", "table", "distributions"} <= set(doc)


def ks_distance(a, b) -> float:
    """The two-sample Kolmogorov-Smirnov statistic sup |F_a - F_b|."""
    a, b = np.sort(np.asarray(a, float)), np.sort(np.asarray(b, float))
    if len(a) == 0 or len(b) == 0:
        return float("nan")
    x = np.concatenate([a, b])
    fa = np.searchsorted(a, x, side="right") / len(a)
    fb = np.searchsorted(b, x, side="right") / len(b)
    return float(np.max(np.abs(fa - fb)))


def _pooled(rows: list[dict], key: str) -> np.ndarray:
    vals = [r[key]["values"] for r in rows if r.get(key)]
    return np.concatenate([np.asarray(v, float) for v in vals]) if vals else np.zeros(0)


def _with_ci(mean: float, ci) -> str:
    return f"{mean:.4g}" if ci is None else f"{mean:.4g} ({ci[0]:.4g}–{ci[1]:.4g})"


def compare(model_stats: str, real_stats: str, report: str) -> dict:
    """Write ``report`` (HTML), its plots (``<stem>_<quantity>.png``) and its numbers
    (``<stem>_numbers.json``) next to it; returns the numbers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    model, real = _load(model_stats, "model"), _load(real_stats, "real")
    out_dir = os.path.dirname(os.path.abspath(report))
    stem = os.path.splitext(os.path.basename(report))[0]
    numbers_path = os.path.join(out_dir, f"{stem}_numbers.json")
    outputs = [report, numbers_path] + [os.path.join(out_dir, f"{stem}_{key}.png") for key, _ in DISTRIBUTIONS]
    inputs = {os.path.realpath(model_stats), os.path.realpath(real_stats)}
    from ..io.staging import checked_destination

    for out in outputs:
        if os.path.realpath(out) in inputs:
            raise CompareError(f"-o {report}: would overwrite the input {out}: give another report name")
    if os.path.isdir(report):
        raise CompareError(f"-o {report}: is a folder: give the report's file name (REPORT.html)")
    if os.path.isfile(numbers_path) and not _is_numbers_file(numbers_path):
        raise CompareError(f"-o {report}: {numbers_path} exists and is not the numbers of a comparison: "
                           "give another report name")
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as exc:
        raise CompareError(f"-o {report}: cannot create its folder ({exc.strerror})") from None
    for out in outputs:
        checked_destination(out)
    # An old report goes first: its plots are about to be overwritten, and a report
    # on disk must describe the plots beside it (the new one is written last).
    for old in (report, numbers_path):
        if os.path.exists(old):
            os.remove(old)
    from .sections import over_sections

    ms, rs = over_sections(model), over_sections(real)
    # Measured alike? Pixel size and detection limit shape the small sections, so a
    # comparison across different ones is flagged in the report (not refused).
    alike = {}
    for key, label in (("pixel_um", "pixel size (µm)"), ("min_section_area_um2", "smallest section counted (µm²)")):
        vals = [sorted({float(r.get(key, 0.0)) for r in rows}) for rows in (model, real)]
        alike[key] = {"label": label, "model": vals[0], "real": vals[1], "same": vals[0] == vals[1]}
    table = [(label, ms["area_fractions"][name], rs["area_fractions"][name])
             for name, label in (("grain", "grain area fraction"), ("bond", "bond area fraction"),
                                 ("pore", "pore area fraction"))]
    table.append(("grain sections per mm²", ms["grains_per_mm2"], rs["grains_per_mm2"]))
    numbers = {"measured": alike, "table": [{"quantity": q, "model": m["mean"], "real": r["mean"], "model_ci95": m["ci95"],
                          "real_ci95": r["ci95"]} for q, m, r in table],
               "distributions": []}
    figures = []
    for key, label in DISTRIBUTIONS:
        a, b = _pooled(model, key), _pooled(real, key)
        if len(a) == 0 or len(b) == 0:
            continue
        d = ks_distance(a, b)
        numbers["distributions"].append({"quantity": key, "model_n": int(len(a)), "real_n": int(len(b)),
                                         "model_mean": float(a.mean()), "real_mean": float(b.mean()),
                                         "model_ci95": ms[key]["ci95"], "real_ci95": rs[key]["ci95"],
                                         "ks_distance": d})
        fig, ax = plt.subplots(figsize=(6, 3.6), dpi=100)
        bins = np.histogram_bin_edges(np.concatenate([a, b]), bins=30)
        ax.hist(a, bins=bins, density=True, alpha=0.55, label=f"model (n = {len(a)})", color="#c0803a")
        ax.hist(b, bins=bins, density=True, alpha=0.55, label=f"real (n = {len(b)})", color="#3a7ec0")
        ax.set_xlabel(label)
        ax.set_ylabel("density")
        ax.set_title(f"KS distance {d:.3f}")
        ax.legend()
        fig.tight_layout()
        png = f"{stem}_{key}.png"
        with atomic_path(os.path.join(out_dir, png)) as tmp:
            fig.savefig(tmp)
        plt.close(fig)
        figures.append((png, label))
    def fmt(v):
        return ", ".join(f"{x:g}" for x in v)

    mrows = "".join(f"<tr><td>{html.escape(a['label'])}</td><td>{fmt(a['model'])}</td><td>{fmt(a['real'])}</td></tr>"
                    for a in alike.values())
    warn = "".join(f'<p class="warn">The two sides differ in {html.escape(a["label"])}: small sections are '
                   f"not measured alike.</p>" for a in alike.values() if not a["same"])
    rows = "".join(f"<tr><td>{html.escape(t['quantity'])}</td><td>{_with_ci(t['model'], t['model_ci95'])}</td>"
                   f"<td>{_with_ci(t['real'], t['real_ci95'])}</td></tr>" for t in numbers["table"])
    drows = "".join(f"<tr><td>{html.escape(d['quantity'])}</td><td>{_with_ci(d['model_mean'], d['model_ci95'])} "
                    f"(n = {d['model_n']})</td><td>{_with_ci(d['real_mean'], d['real_ci95'])} (n = {d['real_n']})"
                    f"</td><td>{d['ks_distance']:.3f}</td></tr>" for d in numbers["distributions"])
    imgs = "".join(f'<figure><img src="{html.escape(p)}" alt="{html.escape(lab)}"><figcaption>'
                   f"{html.escape(lab)}</figcaption></figure>" for p, lab in figures)
    page = f"""<!doctype html><html><head><meta charset="utf-8"><title>Vitrify: model against real structure</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}table{{border-collapse:collapse}}
td,th{{border:1px solid #bbb;padding:0.3em 0.7em;text-align:right}}td:first-child{{text-align:left}}
figure{{display:inline-block;margin:0.5em}}.warn{{color:#a00;font-weight:bold}}</style></head><body>
<h1>Model against real structure cuts</h1>
<p>Model: {html.escape(os.path.abspath(model_stats))} ({len(model)} sections).<br>
Real: {html.escape(os.path.abspath(real_stats))} ({len(real)} images).</p>
<table><tr><th>measured with</th><th>model</th><th>real</th></tr>{mrows}</table>{warn}
<h2>Means</h2><p>In brackets: 95 % intervals across sections (images).</p><table><tr><th>quantity</th><th>model</th><th>real</th></tr>{rows}</table>
<h2>Distributions</h2><p>Values of all sections (images) pooled; the Kolmogorov–Smirnov distance is the largest
difference of the two empirical distribution functions (0 identical, 1 disjoint).</p>
<table><tr><th>quantity</th><th>model mean</th><th>real mean</th><th>KS distance</th></tr>{drows}</table>
{imgs}
</body></html>
"""
    # The plots and the numbers first, the report last: a report on disk is complete.
    for path, text in ((numbers_path, json.dumps(numbers, indent=1) + "\n"), (report, page)):
        write_atomic(path, text)
    return numbers
