"""``vitrify properties``: the element's effective elastic stiffness by finite
elements (FEniCSx), written to DIR/properties.json."""

from __future__ import annotations

import json
import os
import sys
import time

from ..errors import InputError
from .common import EXIT_OK

NAME = "properties"
HELP = "effective elastic stiffness of a generated element by finite elements"
DESCRIPTION = ("Solve linear elasticity on the element of DIR (the output of 'vitrify generate'): grain and bond "
               "isotropic, pores void, six load cases with kinematic (upper) and static (lower) uniform boundary "
               "conditions. Writes DIR/properties.json: the 6x6 stiffness of each (GPa, Voigt notation), their "
               "isotropic estimates E, nu, K, G and anisotropy index, and the Hashin-Shtrikman bounds of the "
               "element's fractions (docs/properties.md).")

PROPERTIES = "properties.json"
# The options that override the element's [materials] (spec keys materials.<phase>.<key>).
OVERRIDES = (("grain", "E_gpa", "--grain-E", "Young's modulus, GPa"), ("grain", "nu", "--grain-nu", "Poisson's ratio"),
             ("bond", "E_gpa", "--bond-E", "Young's modulus, GPa"), ("bond", "nu", "--bond-nu", "Poisson's ratio"))


def add_arguments(x) -> None:
    x.add_argument("dir", metavar="DIR", help="a 'vitrify generate' output directory")
    x.add_argument("--boundary", choices=("kinematic", "static", "both"), default="both",
                   help="uniform boundary conditions: kinematic (an upper bound), static (a lower bound) or both "
                        "(default)")
    for phase, key, flag, label in OVERRIDES:
        x.add_argument(flag, dest=f"{phase}_{key}", type=float, default=None, metavar="X",
                       help=f"{phase} {label} (default: the element's spec, materials.{phase}.{key})")
    x.add_argument("--rtol", type=float, default=1e-8, metavar="R",
                   help="relative residual of the conjugate gradients (default: 1e-8)")


def check_options(args) -> None:
    """The material options checked as the spec checks its keys, before any work;
    an error names the option."""
    from ..spec import SpecError, validate

    for phase, key, flag, _ in OVERRIDES:
        value = getattr(args, f"{phase}_{key}")
        if value is None:
            continue
        try:
            validate({"materials": {phase: {key: value}}})
        except SpecError as exc:
            raise InputError(f"{flag}: {str(exc).split(': ', 1)[-1]}") from None


def materials(args, spec: dict) -> list[tuple[float, float]]:
    """(E, nu) of grain and bond: the element's [materials] (the defaults for an element
    made before there was one), each overridden by its option; checked as the spec
    checks them."""
    from ..spec import validate

    given = {phase: dict(values) for phase, values in spec.get("materials", {}).items()}
    for phase, key, _, _ in OVERRIDES:
        value = getattr(args, f"{phase}_{key}")
        if value is not None:
            given.setdefault(phase, {})[key] = value
    m = validate({"materials": given})["materials"]  # the options were checked (check_options)
    return [(m["grain"]["E_gpa"], m["grain"]["nu"]), (m["bond"]["E_gpa"], m["bond"]["nu"])]


def _check(args) -> None:
    if not (args.rtol == args.rtol and 1e-14 <= args.rtol <= 1e-2):
        raise InputError(f"--rtol: must be in [1e-14, 1e-2], got {args.rtol:g}")


def run(args) -> int:
    import numpy as np

    from ..analysis import elasticity as el
    from ..files import sha256_file
    from ..io.outputs import REPORT
    from ..io.regions import REGION_BOND, REGION_GRAIN, tet_regions
    from ..io.run_folder import RunFolder
    from ..io.staging import write_atomic
    from ..io.vtu import read_vtu

    _check(args)
    check_options(args)
    vtu = os.path.join(args.dir, "element.vtu")
    report_path = os.path.join(args.dir, REPORT)
    if not os.path.isfile(report_path) or not os.path.isfile(vtu):
        raise InputError(f"{args.dir}: not a complete 'vitrify generate' output (report.json and element.vtu needed)")
    try:
        import dolfinx  # noqa: F401
    except ImportError:
        raise RuntimeError("FEniCSx is not installed: run ./setup (it installs python3-dolfinx)") from None
    with RunFolder(args.dir, REPORT, option="DIR").lock_only():
        with open(report_path, encoding="utf-8") as fh:
            report = json.load(fh)
        points, tets, cells = read_vtu(vtu)
        region = tet_regions(cells["grain_id"], cells["bridge_id"])
        phase = np.full(len(tets), -1, dtype=np.int64)
        phase[region == REGION_GRAIN] = 0
        phase[region == REGION_BOND] = 1
        moduli = materials(args, report.get("spec", {}))
        box = (points.min(axis=0), points.max(axis=0))
        kinds = ("kinematic", "static") if args.boundary == "both" else (args.boundary,)
        out = {"element_sha256": sha256_file(vtu), "tetrahedra": int(len(tets)),
               "materials": {"grain": {"E_gpa": moduli[0][0], "nu": moduli[0][1]},
                             "bond": {"E_gpa": moduli[1][0], "nu": moduli[1][1]}},
               "units": "GPa; Voigt order 11, 22, 33, 23, 13, 12 with engineering shear strains",
               "elasticity": {}, "timings_s": {}}
        for kind in kinds:
            t0 = time.perf_counter()

            def progress(case, of, kind=kind):
                print(f"\rvitrify: {kind} load case {case}/{of}", end="", file=sys.stderr, flush=True)

            s = el.effective_stiffness(points, tets, phase, moduli, box, kind, rtol=args.rtol, progress=progress)
            print(file=sys.stderr)
            out["elasticity"][kind] = {"C": [[round(float(x), 9) for x in row] for row in s.C],
                                       "isotropic": {k: float(v) for k, v in s.isotropic().items()},
                                       "solid_cells": s.solid_cells, "dropped_cells": s.dropped_cells,
                                       "cg_iterations": s.iterations}
            out["timings_s"][kind] = time.perf_counter() - t0
        fractions = [report["grain_volume_fraction"], report["bond_volume_fraction"], report["pore_volume_fraction"]]
        out["hashin_shtrikman"] = {k: float(v) for k, v in
                                   el.hashin_shtrikman(fractions, moduli + [(0.0, 0.0)]).items()}
        write_atomic(os.path.join(args.dir, PROPERTIES), json.dumps(out, indent=1, sort_keys=True) + "\n")
    for kind in kinds:
        iso = out["elasticity"][kind]["isotropic"]
        print(f"vitrify: {kind}: E {iso['E']:.2f} GPa, nu {iso['nu']:.3f}, anisotropy index "
              f"{iso['anisotropy_index']:.3f} ({out['timings_s'][kind]:.1f} s)", file=sys.stderr)
    print(f"wrote {os.path.join(args.dir, PROPERTIES)}", file=sys.stderr)
    return EXIT_OK
