#!/usr/bin/env python3
"""Benchmark and studies of 'vitrify properties' on generated elements:

- ``bench``: the paper's left element (the defaults), kinematic and static load cases
  and transport, on 1 and on 2 MPI processes: seconds per stage, peak memory (the
  largest process), and how the time grows with the number of tetrahedra (the same
  element meshed at twice and at half the default tetrahedron volume).
- ``convergence``: E (kinematic, static, and periodic on the periodic version of the
  element) and the transport quantities at the default tetrahedron volume and at half
  of it.
- ``compositions``: E for a few grain/bond fractions on periodic elements (all three
  kinds of boundary conditions), each checked against its Hashin-Shtrikman bounds.
- ``permeability``: the Stokes flow on the paper's left element at the default
  tetrahedron volume and at half of it, on 2 processes: its time, unknowns and MINRES
  iterations, the permeability and how much it changes (the other sections leave the
  flow out, as 'vitrify properties' does without --permeability: it costs several times
  the rest together).

    /usr/bin/python3 scripts/bench_properties.py [bench] [convergence] [compositions] [permeability] [--work DIR]
        [--degree 1|2]

``--degree`` sets the elasticity's elements in ``convergence`` and ``compositions``
(``bench`` times the defaults).

Elements are generated into --work (kept and reused when they exist: delete the
folder to start again). A benchmark prints; it asserts nothing (the tests do that).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ADDON = os.path.join(os.path.dirname(HERE), "addon")

# Runs a command and prints its wall time and the peak memory of its largest process.
MEASURE = r"""
import json, resource, subprocess, sys, time
t = time.perf_counter()
p = subprocess.run(sys.argv[1:], capture_output=True, text=True)
print(json.dumps({"rc": p.returncode, "wall": time.perf_counter() - t, "stderr": p.stderr,
                  "peak_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0}))
"""


def vitrify(*args) -> list[str]:
    return [sys.executable, "-m", "vitrify", *args]


def env() -> dict:
    return dict(os.environ, PYTHONPATH=ADDON + (os.pathsep + os.environ["PYTHONPATH"] if "PYTHONPATH" in os.environ
                                               else ""))


def element(work: str, name: str, spec: dict) -> str:
    """Generate (once) the element of ``spec`` (a TOML-able dict of tables) into work/name."""
    out = os.path.join(work, name)
    if os.path.isfile(os.path.join(out, "report.json")):
        return out
    path = os.path.join(work, name + ".toml")
    with open(path, "w", encoding="utf-8") as fh:
        for table, values in spec.items():
            if isinstance(values, dict):
                fh.write(f"[{table}]\n")
                for k, v in values.items():
                    fh.write(f"{k} = {json.dumps(v)}\n")
            else:
                fh.write(f"{table} = {json.dumps(values)}\n")
    p = subprocess.run(vitrify("generate", path, "-o", out, "-q"), env=env(), capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"generate {name} failed:\n{p.stderr}")
    return out


DEGREE = ["--degree", "1"]  # the elasticity's elements in the studies (--degree)


def properties(folder: str, *options) -> dict:
    p = subprocess.run([sys.executable, "-c", MEASURE, *vitrify("properties", folder, *options)], env=env(),
                       capture_output=True, text=True)
    m = json.loads(p.stdout)
    if m["rc"] != 0:
        raise SystemExit(f"properties {folder} failed:\n{m['stderr']}")
    line = re.search(r"properties in [\d.]+ s \((.*?);", m["stderr"]).group(1)
    m["stages"] = {k: float(v) for k, v in re.findall(r"(\w+) ([\d.]+) s", line)}
    with open(os.path.join(folder, "properties.json"), encoding="utf-8") as fh:
        m["doc"] = json.load(fh)
    return m


def tets(folder: str) -> int:
    with open(os.path.join(folder, "report.json"), encoding="utf-8") as fh:
        return json.load(fh)["tetrahedra"]


def bench(work: str) -> None:
    print("== bench: the paper's left element (defaults), kinematic + static + transport")
    sizes = {"coarse (2x tet volume)": 40.0, "default": 20.0, "fine (half tet volume)": 10.0}
    runs = {}
    for label, vol in sizes.items():
        folder = element(work, f"paper_tet{vol:g}", {"mesh": {"max_tet_volume_um3": vol}})
        for ranks in (1, 2) if label == "default" else (2,):
            m = properties(folder, "--mpi", str(ranks))
            runs[(label, ranks)] = (tets(folder), m)
            st = " | ".join(f"{k} {v:.1f} s" for k, v in m["stages"].items())
            print(f"  {label:<24} {tets(folder):>8} tets, {ranks} process{'es' if ranks > 1 else '  '}: "
                  f"total {m['wall']:.1f} s ({st}), peak {m['peak_mb']:.0f} MB per process")
    one, two = runs[("default", 1)][1]["wall"], runs[("default", 2)][1]["wall"]
    print(f"  2 processes against 1: x{one / two:.2f}")
    (na, a), (nb, b) = runs[("coarse (2x tet volume)", 2)], runs[("fine (half tet volume)", 2)]
    print(f"  growth with tetrahedra (2 processes): time ~ n^{math.log(b['wall'] / a['wall']) / math.log(nb / na):.2f} "
          f"from {na} to {nb} tetrahedra")


def _summary(doc: dict) -> str:
    e = " ".join(f"{k[:4]} {v['isotropic']['E']:.2f}" for k, v in doc["elasticity"].items())
    out = f"E (GPa) {e}"
    if "transport" in doc:
        t = doc["transport"]
        out += (f"; F {', '.join('-' if f is None else f'{f:.3f}' for f in t['formation_factor'])}"
                f"; k {', '.join(f'{k:.3f}' for k in t['thermal_conductivity_w_mk'])} W/(m K)")
    return out


def convergence(work: str) -> None:
    print(f"== convergence: default tetrahedron volume (20 um^3) against half of it, elasticity degree {DEGREE[1]}")
    for periodic in (False, True):
        docs = []
        for vol in (20.0, 10.0):
            spec = {"mesh": {"max_tet_volume_um3": vol}}
            if periodic:
                spec["element"] = {"periodic": True}
            folder = element(work, f"paper_{'periodic_' if periodic else ''}tet{vol:g}", spec)
            docs.append(properties(folder, "--mpi", "2", *DEGREE)["doc"])
            print(f"  {'periodic' if periodic else 'box':<8} {vol:>4g} um^3 {tets(folder):>8} tets: {_summary(docs[-1])}")
        for kind in docs[0]["elasticity"]:
            e0, e1 = (d["elasticity"][kind]["isotropic"]["E"] for d in docs)
            print(f"    {kind:<9} E changes {100 * (e1 - e0) / e0:+.2f} %")
        t0, t1 = docs[0]["transport"], docs[1]["transport"]
        for key in ("formation_factor", "thermal_conductivity_w_mk"):
            ch = [100 * (b - a) / a for a, b in zip(t0[key], t1[key]) if a and b]
            print(f"    {key:<26} changes {', '.join(f'{c:+.2f} %' for c in ch)}")


COMPOSITIONS = [(0.40, 0.20), (0.40, 0.10), (0.50, 0.15), (0.30, 0.20), (0.55, 0.10)]


def compositions(work: str) -> None:
    print("== compositions: periodic 160 um elements of the paper's grains (Monte Carlo packing, solid bond), "
          f"elasticity degree {DEGREE[1]}")
    print("  grain  bond  pores | E kinematic  periodic  static (GPa) | HS upper | nu periodic | A^U periodic")
    for grain, bond in COMPOSITIONS:
        try:
            folder = element(work, f"comp_g{grain:g}_b{bond:g}", {"element": {"periodic": True},
                                                                  "grains": {"volume_fraction": grain},
                                                                  "bond": {"volume_fraction": bond}})
        except SystemExit as exc:  # a composition the packing does not reach: say so, go on
            print(f"  {grain:.2f}   {bond:.2f}  {1 - grain - bond:.2f}  | not generated: {str(exc).splitlines()[-1]}")
            continue
        doc = properties(folder, "--mpi", "2", "--no-transport", *DEGREE)["doc"]
        el, hs = doc["elasticity"], doc["hashin_shtrikman"]
        inside = all(v["isotropic"]["E"] <= hs["E_upper"] for v in el.values())
        print(f"  {grain:.2f}   {bond:.2f}  {1 - grain - bond:.2f}  | {el['kinematic']['isotropic']['E']:9.2f} "
              f"{el['periodic']['isotropic']['E']:9.2f} {el['static']['isotropic']['E']:8.2f}     | "
              f"{hs['E_upper']:7.2f}{'' if inside else ' (!)'}  | {el['periodic']['isotropic']['nu']:.3f}       | "
              f"{el['periodic']['isotropic']['anisotropy_index']:.3f}")


def permeability(work: str) -> None:
    print("== permeability: Stokes flow, the paper's left element, 2 processes (the default --flow-rtol)")
    docs = []
    for vol in (20.0, 10.0):
        folder = element(work, f"paper_tet{vol:g}", {"mesh": {"max_tet_volume_um3": vol}})
        m = properties(folder, "--mpi", "2", "--permeability")
        t = m["doc"]["transport"]
        docs.append(t)
        k = ", ".join("-" if x is None else f"{x:.4g}" for x in t["permeability_diagonal_um2"])
        print(f"  {vol:>4g} um^3 {tets(folder):>8} tets: permeability stage {m['stages']['permeability']:.0f} s "
              f"(total {m['wall']:.0f} s, peak {m['peak_mb']:.0f} MB per process); unknowns "
              f"{t['stokes']['unknowns'][0]}, MINRES iterations {t['stokes']['minres_iterations']}; "
              f"K_xx, K_yy, K_zz {k} um^2")
    ch = [100 * (b - a) / a for a, b in zip(docs[0]["permeability_diagonal_um2"], docs[1]["permeability_diagonal_um2"])
          if a and b]
    print(f"    permeability changes {', '.join(f'{c:+.2f} %' for c in ch)}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", nargs="*", default=["bench"],
                    choices=("bench", "convergence", "compositions", "permeability"))
    ap.add_argument("--work", default=None, help="folder for the generated elements (default: a temporary one)")
    ap.add_argument("--degree", type=int, choices=(1, 2), default=1,
                    help="elasticity elements in convergence and compositions (default: 1)")
    args = ap.parse_args()
    DEGREE[1] = str(args.degree)
    work = args.work or tempfile.mkdtemp(prefix="vitrify-bench-properties-")
    os.makedirs(work, exist_ok=True)
    for what in args.what:
        {"bench": bench, "convergence": convergence, "compositions": compositions,
         "permeability": permeability}[what](work)
    return 0


if __name__ == "__main__":
    sys.exit(main())
