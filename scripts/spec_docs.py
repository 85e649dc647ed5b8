#!/usr/bin/env python3
"""Writes docs/spec.md, the specification reference, from the schema in
addon/vitrify/spec/schema.py (the single source of truth). A test checks it is current.

    /usr/bin/python3 scripts/spec_docs.py
"""

from __future__ import annotations

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "addon"))
from vitrify import spec  # noqa: E402


def allowed(f: spec.Field) -> str:
    if f.choices:
        return " \\| ".join(f"`{c}`" for c in f.choices)
    if f.kind == "bool":
        return "`true` \\| `false`"
    rng = spec.describe_range(f)  # the same wording as the error messages
    if f.kind == "range":
        return f"`[min, max]`, each {rng}, min <= max"
    if f.kind == "size":
        return f"number or `[x, y, z]`, each {rng}"
    if f.kind == "floats":
        return f"list of numbers, each {rng}"
    return rng or "any"


def render() -> str:
    lines = [
        "# Specification reference",
        "",
        "A spec is a TOML file; lengths are in micrometres. Every key is optional: a missing key",
        "takes its default, and the defaults are the paper's first element (Fig. 16, left).",
        "An unknown key, a wrong type or a value outside the allowed range is an error naming",
        "the key (exit status 2); nothing falls back to a default silently.",
        "`vitrify spec` prints the defaults as a commented file, `vitrify spec FILE` a file as",
        "applied.",
        "",
        "This page is generated from `addon/vitrify/spec/schema.py` by `scripts/spec_docs.py`.",
        "",
        "| key | default | unit | allowed | meaning |",
        "|---|---|---|---|---|",
    ]
    for key, f in spec.fields():
        default = spec.toml_value(f.default)
        lines.append(f"| `{key}` | `{default}` | {f.unit or ''} | {allowed(f)} | {f.doc} |")
    lines += ["", "Cross-field rules: `packing.min_gap_um` must be below a quarter of `grains.size_um` and at",
              "least a thousandth of it; `bond.volume_fraction` must be below the pore fraction",
              "1 - `grains.volume_fraction`.", "",
              "The default spec in full:", "", "```toml", spec.to_toml(spec.default_spec()).rstrip(), "```", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    path = os.path.join(ROOT, "docs", "spec.md")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(render())
    print(f"wrote {path}")
