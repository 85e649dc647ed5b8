"""``vitrify properties``: the element's effective elasticity, the stresses in its bond
bridges and its transport properties by finite elements (FEniCSx), written to
DIR/properties.json with stress.vtu and bridge_stress.png beside it; in parallel with
``--mpi N`` (or when started by an MPI launcher)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

from ..analysis.spin import BORE_MM, DIAMETER_MM, MAX_SPEED_M_S
from ..errors import InputError
from .common import EXIT_OK

NAME = "properties"
HELP = "elastic moduli, bridge stresses and transport of a generated element by finite elements"
DESCRIPTION = ("Solve linear elasticity and steady conduction on the element of DIR (the output of 'vitrify "
               "generate'): grain and bond isotropic, pores void for elasticity. Six load cases with kinematic "
               "(upper) and static (lower) uniform boundary conditions, and periodic ones on a periodic element, "
               "give the 6x6 stiffness (GPa, Voigt notation), its isotropic estimates E, nu, K, G and anisotropy index, beside the Hashin-Shtrikman "
               "bounds; the stress in every bond bridge under a uniaxial load (stress.vtu, bridge_stress.png) "
               "and with --spin under the wheel's spin (MPa); "
               "whether the pores percolate, their formation factor and tortuosity, the thermal "
               "conductivity along x, y and z, and with --permeability the Darcy permeability tensor from "
               "Stokes flow through the pores. Writes DIR/properties.json last (docs/properties.md).")

PROPERTIES = "properties.json"
# The options that override the element's [materials] (spec keys materials.<phase>.<key>).
STRESS_VTU, STRESS_PNG, SPIN_PNG = "stress.vtu", "bridge_stress.png", "bridge_stress_spin.png"
OUTPUTS = (PROPERTIES, STRESS_VTU, STRESS_PNG)  # and SPIN_PNG with --spin
STRESS_FIGURES = ("cutaway_stress.png", "section_stress.png")  # 'vitrify render --field stress'
OVERRIDES = (("grain", "E_gpa", "--grain-E", "Young's modulus, GPa"), ("grain", "nu", "--grain-nu", "Poisson's ratio"),
             ("bond", "E_gpa", "--bond-E", "Young's modulus, GPa"), ("bond", "nu", "--bond-nu", "Poisson's ratio"),
             ("grain", "k_w_mk", "--grain-k", "thermal conductivity, W/(m K)"),
             ("bond", "k_w_mk", "--bond-k", "thermal conductivity, W/(m K)"),
             ("pore", "k_w_mk", "--pore-k", "thermal conductivity of the pores' filling, W/(m K)"))
MAX_RANKS = 1024


def add_arguments(x) -> None:
    x.add_argument("dir", metavar="DIR", help="a 'vitrify generate' output directory")
    x.add_argument("--boundary", choices=("auto", "kinematic", "static", "both", "periodic", "all"), default="auto",
                   help="uniform boundary conditions: kinematic (an upper bound), static (a lower bound), both, "
                        "periodic (a periodic element's effective stiffness) or all; auto (default): both, and "
                        "periodic too for a periodic element")
    for phase, key, flag, label in OVERRIDES:
        x.add_argument(flag, dest=f"{phase}_{key}", type=float, default=None, metavar="X",
                       help=f"{phase} {label} (default: the element's spec, materials.{phase}.{key})")
    x.add_argument("--rtol", type=float, default=1e-8, metavar="R",
                   help="relative residual of the conjugate gradients (default: 1e-8)")
    x.add_argument("--stress-axis", choices=("x", "y", "z"), default="z",
                   help="direction of the uniaxial load for the bridge stresses (default: z)")
    x.add_argument("--spin", type=float, default=None, metavar="M_S",
                   help="also the bridge stresses under the wheel's spin at this peripheral (cutting) speed, m/s: "
                        "the hoop and radial stresses of a rotating disc of the element's composition at the "
                        "element's depth, in MPa (docs/properties.md)")
    x.add_argument("--wheel-diameter", type=float, default=None, metavar="MM",
                   help=f"the wheel's outer diameter for --spin, mm (default: {DIAMETER_MM:g})")
    x.add_argument("--wheel-bore", type=float, default=None, metavar="MM",
                   help=f"the wheel's bore diameter for --spin, mm (default: {BORE_MM:g})")
    x.add_argument("--depth", type=float, default=None, metavar="UM",
                   help="depth of the element's centre below the wheel's surface for --spin, um (default: half "
                        "the element's height along z; z is the wheel's radius, x its circumference)")
    x.add_argument("--degree", type=int, choices=(1, 2), default=1,
                   help="polynomial degree of the elasticity's finite elements: 1 (default, fast; E some 10-20 %% "
                        "high) or 2 (quadratic, about seven times the unknowns: the kinematic E converged to "
                        "1 %% per halving of the tetrahedron volume)")
    x.add_argument("--no-transport", action="store_true", help="elasticity and bridge stresses only")
    x.add_argument("--permeability", action="store_true",
                   help="also the Darcy permeability tensor, by Stokes flow through the pores (the costliest part of "
                        "the transport: on the paper's element about 50 s and 1.3 GB per process on 2 processes)")
    x.add_argument("--flow-rtol", type=float, default=None, metavar="R",
                   help="relative residual of the Stokes solver, MINRES (default: 1e-4, the diagonal of K to "
                        "about 2e-4)")
    x.add_argument("--flow-refine", type=int, choices=(0, 1, 2), default=0,
                   help="uniform refinements of the pore mesh for the Stokes flow, each splitting every "
                        "tetrahedron into eight (default: 0; 1 checks the discretization at about 8 times "
                        "the cost)")
    x.add_argument("--mpi", type=int, default=1, metavar="N",
                   help="solve on N MPI processes (default: 1); 'mpiexec -n N vitrify properties DIR' does the same")
    # The staging folder a launching 'vitrify properties --mpi N' holds for its ranks.
    x.add_argument("--stage-into", default=None, help=argparse_suppress())


def argparse_suppress():
    import argparse

    return argparse.SUPPRESS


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


def materials(args, spec: dict) -> dict:
    """The element's [materials] (the defaults for an element made before there was
    one), each key overridden by its option; checked as the spec checks them."""
    from ..spec import validate

    given = {phase: dict(values) for phase, values in spec.get("materials", {}).items()}
    for phase, key, _, _ in OVERRIDES:
        value = getattr(args, f"{phase}_{key}")
        if value is not None:
            given.setdefault(phase, {})[key] = value
    return validate({"materials": given})["materials"]  # the options were checked (check_options)


def _check(args) -> None:
    for flag, value in (("--rtol", args.rtol), ("--flow-rtol", args.flow_rtol)):
        if value is not None and not (value == value and 1e-14 <= value <= 1e-2):
            raise InputError(f"{flag}: must be in [1e-14, 1e-2], got {value:g}")
    if args.permeability and args.no_transport:
        raise InputError("--permeability: not with --no-transport (the permeability is a transport property)")
    if not args.permeability and (args.flow_rtol is not None or args.flow_refine != 0):
        raise InputError("--flow-rtol, --flow-refine: they set the Stokes flow, which only --permeability computes")
    if args.spin is None:
        for flag, value in (("--wheel-diameter", args.wheel_diameter), ("--wheel-bore", args.wheel_bore),
                            ("--depth", args.depth)):
            if value is not None:
                raise InputError(f"{flag}: it sets the wheel for the spin's stresses, which only --spin computes")
    else:
        if not (args.spin == args.spin and 0 < args.spin <= MAX_SPEED_M_S):
            raise InputError(f"--spin: the peripheral speed must be in (0, {MAX_SPEED_M_S:g}] m/s, got {args.spin!r}")
        diameter, bore = _wheel(args)
        if not (diameter == diameter and 1.0 <= diameter <= 5000.0):
            raise InputError(f"--wheel-diameter: must be in [1, 5000] mm, got {diameter:g}")
        if args.wheel_bore is None and bore >= diameter:
            raise InputError(f"--wheel-bore: the default bore ({BORE_MM:g} mm) is not below --wheel-diameter "
                             f"({diameter:g} mm); give the wheel's bore")
        if not (bore == bore and 0.0 <= bore < diameter):
            raise InputError(f"--wheel-bore: must be at least 0 and below the diameter ({diameter:g} mm), got {bore:g}")
        if args.depth is not None and not (args.depth == args.depth and args.depth >= 0.0
                                           and args.depth * 1e-3 < (diameter - bore) / 2):
            raise InputError(f"--depth: must be at least 0 um and inside the wheel's rim "
                             f"({(diameter - bore) / 2 * 1e3:g} um), got {args.depth:g}")
    if not 1 <= args.mpi <= MAX_RANKS:
        raise InputError(f"--mpi: must be a number of processes from 1 to {MAX_RANKS}, got {args.mpi}")


def _wheel(args) -> tuple[float, float]:
    """The wheel's diameter and bore (mm) for --spin, the defaults where not given."""
    return (DIAMETER_MM if args.wheel_diameter is None else args.wheel_diameter,
            BORE_MM if args.wheel_bore is None else args.wheel_bore)


def boundaries(option: str, periodic: bool) -> tuple[str, ...]:
    """The kinds of boundary conditions --boundary asks for; periodic ones only on a
    periodic element (its opposite faces match node for node)."""
    kinds = {"auto": ("kinematic", "static") + (("periodic",) if periodic else ()),
             "both": ("kinematic", "static"), "all": ("kinematic", "static", "periodic")}.get(option, (option,))
    if "periodic" in kinds and not periodic:
        raise InputError(f"--boundary {option}: periodic conditions need a periodic element "
                         "(generate it with [element] periodic = true)")
    return kinds


def _world():
    """The MPI world when this process is one of several ranks, else None (MPI is not
    even started for one process unless FEniCSx starts it)."""
    if not any(k in os.environ for k in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK")):
        return None
    from mpi4py import MPI

    return MPI.COMM_WORLD if MPI.COMM_WORLD.size > 1 else None


def run(args) -> int:
    from ..io.outputs import REPORT
    from ..io.run_folder import RunFolder
    from ..io.staging import FileSet, StagedSet

    if args.stage_into is not None:
        # A rank of a launching 'vitrify properties --mpi N': gone with its launcher,
        # from the start (MPI and FEniCSx take seconds to load).
        from ..processes import die_with_parent

        die_with_parent()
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
    with open(report_path, encoding="utf-8") as fh:
        try:
            boundaries(args.boundary, "periodic" in json.load(fh))  # refused before any work
        except json.JSONDecodeError:
            raise InputError(f"{report_path}: not readable JSON") from None
    comm = _world()
    if args.stage_into is not None:
        # A rank of a launching 'vitrify properties --mpi N', which holds the lock.
        expected = int(os.environ.get("VITRIFY_MPI_RANKS", "1"))
        if (comm.size if comm else 1) != expected:
            raise RuntimeError(f"--mpi {expected}: this process sees {comm.size if comm else 1} MPI processes; "
                               "the 'mpiexec' on PATH is not the MPI that mpi4py was built with")
        # Rank 0 writes and reports; the others only compute (an error still shows).
        _compute(args, FileSet(args.stage_into) if comm is None or comm.rank == 0 else None, comm)
        return EXIT_OK
    if comm is not None and comm.rank != 0:
        _compute(args, None, comm)
        return EXIT_OK
    with RunFolder(args.dir, REPORT, option="DIR").lock_only():
        # The stress figures of an older run go too: they drew the old stress.vtu.
        with StagedSet(args.dir, PROPERTIES, replaces=OUTPUTS + (SPIN_PNG,) + STRESS_FIGURES) as staged:
            if args.mpi > 1 and comm is None:
                _launch(args, staged.staging)
                for name in OUTPUTS + ((SPIN_PNG,) if args.spin is not None else ()):  # written by the ranks' rank 0
                    staged.path(name)
            else:
                _compute(args, staged, comm)
            staged.commit()
    spin_png = f", {SPIN_PNG}" if args.spin is not None else ""
    print(f"wrote {os.path.join(args.dir, PROPERTIES)}, {STRESS_VTU}{spin_png} and {STRESS_PNG}", file=sys.stderr)
    return EXIT_OK


def _launch(args, staging: str) -> None:
    """This command again on ``args.mpi`` MPI processes, writing into ``staging``."""
    from ..processes import dies_with_parent, mpi_launcher, without_mpi_environment

    launcher = mpi_launcher(args.mpi)
    if launcher is None:
        raise RuntimeError("--mpi: no 'mpiexec' on PATH (./setup installs Open MPI with FEniCSx)")
    # The same command, less --mpi, plus the staging folder.
    argv = getattr(args, "argv", None) or sys.argv[1:]
    cmd = [*launcher, sys.executable, "-m", "vitrify", *_argv_without_mpi(argv), "--stage-into", staging]
    env = without_mpi_environment(os.environ)
    env.update(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", VITRIFY_MPI_RANKS=str(args.mpi))
    env["PYTHONPATH"] = os.pathsep.join([os.path.dirname(os.path.dirname(os.path.dirname(__file__)))]
                                        + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    proc = subprocess.run(cmd, env=env, preexec_fn=dies_with_parent(os.getpid()))
    if proc.returncode == 2:
        raise InputError("the MPI processes refused the input (see their message above)")
    if proc.returncode != 0:
        raise RuntimeError(f"the {args.mpi} MPI processes failed (status {proc.returncode}; see above)")


def _argv_without_mpi(argv: list[str]) -> list[str]:
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
            continue
        if a == "--mpi":
            skip = True
            continue
        if a.startswith("--mpi="):
            continue
        out.append(a)
    return out


def _compute(args, files, comm) -> None:
    """Read the element, compute (collectively under MPI) and, where ``files`` is given
    (rank 0), write properties.json, stress.vtu and bridge_stress.png into it."""
    from ..analysis import bridge_stress as bs
    from ..analysis import properties as props
    from ..analysis import spin
    from ..files import sha256_file
    from ..io.outputs import REPORT
    from ..io.regions import tet_regions
    from ..io.vtu import read_vtu, vtu_bytes

    t0 = time.perf_counter()
    with open(os.path.join(args.dir, REPORT), encoding="utf-8") as fh:
        report = json.load(fh)
    vtu = os.path.join(args.dir, "element.vtu")
    points, tets, cells = read_vtu(vtu)
    region = tet_regions(cells["grain_id"], cells["bridge_id"])
    m = materials(args, report.get("spec", {}))
    moduli = [(m["grain"]["E_gpa"], m["grain"]["nu"]), (m["bond"]["E_gpa"], m["bond"]["nu"])]
    conductivities = [m["grain"]["k_w_mk"], m["bond"]["k_w_mk"], m["pore"]["k_w_mk"]]
    kinds = boundaries(args.boundary, "periodic" in report)
    axis = "xyz".index(args.stress_axis)

    tty = sys.stderr.isatty()

    def say(message):
        # A live line on a terminal; whole lines in a log or a pipe (the Blender panel
        # reads them as they come).
        text = f"vitrify: [{time.perf_counter() - t0:7.1f} s] {message}"
        print(f"\r{text:<60}" if tty else text, end="" if tty else "\n", file=sys.stderr, flush=True)

    wheel = None if args.spin is None else spin.Wheel(args.spin, *_wheel(args))
    result = props.compute(points, tets, region, cells["bridge_id"], moduli, conductivities, kinds, axis, args.rtol,
                           not args.no_transport, args.degree, say if files is not None else None, comm,
                           permeability=args.permeability and not args.no_transport,
                           flow_rtol=props.FLOW_RTOL if args.flow_rtol is None else args.flow_rtol,
                           flow_refine=args.flow_refine, wheel=wheel, depth_um=args.depth)
    doc, stress, stress_from, timings, spin_stress = (result.doc, result.stress, result.stress_from, result.timings,
                                                      result.spin_stress)
    if files is None:
        return
    if tty:
        print(file=sys.stderr)
    doc = {"element_sha256": sha256_file(vtu), "tetrahedra": int(len(tets)), "mpi_ranks": comm.size if comm else 1,
           "element_degree": args.degree,
           "materials": m, "units": "moduli GPa (Voigt order 11, 22, 33, 23, 13, 12, engineering shear strains); "
           "stresses per unit applied stress" + ("; bridge_stress_spin: MPa" if spin_stress is not None else "")
           + "; thermal conductivity W/(m K)", **doc}
    fields = bs.cell_fields(stress)
    if spin_stress is not None:
        fields.update({f"spin_{k}": v for k, v in bs.cell_fields(spin_stress).items()})
    files.write_bytes(STRESS_VTU, vtu_bytes(points, tets, {"region": region, "grain_id": cells["grain_id"],
                                                           "bridge_id": cells["bridge_id"], **fields}))
    bs.figure(doc["bridge_stress"]["per_bridge"], axis, files.path(STRESS_PNG))
    if spin_stress is not None:
        sp = doc["bridge_stress_spin"]
        bs.spin_figure(sp["per_bridge"], args.spin, sp["mean_stress_mpa"][0], files.path(SPIN_PNG))
    files.write_text(PROPERTIES, json.dumps(doc, indent=1, sort_keys=True) + "\n")
    for kind in kinds:
        iso = doc["elasticity"][kind]["isotropic"]
        print(f"vitrify: {kind}: E {iso['E']:.2f} GPa, nu {iso['nu']:.3f}, anisotropy index "
              f"{iso['anisotropy_index']:.3f}", file=sys.stderr)
    if args.degree == 1:
        print("vitrify: linear elements: E is some 10-20 % high (they lock in the bond's thin necks); "
              "--degree 2 gives the mesh-converged value, at several times the cost", file=sys.stderr)
    summ = doc["bridge_stress"]["summary"]
    if summ["tension"]["mean"] is not None:
        print(f"vitrify: bridges ({stress_from}, uniaxial {args.stress_axis}): mean tensile stress median "
              f"{summ['tension']['mean']['median']:.2f}, max {summ['tension']['mean']['max']:.2f} per unit load "
              f"(compression: {summ['compression']['mean']['median']:.2f}, {summ['compression']['mean']['max']:.2f})",
              file=sys.stderr)
    if "bridge_stress_spin" in doc:
        sp = doc["bridge_stress_spin"]
        tension = sp["summary"]["tension"]["mean"]
        line = "" if tension is None else (f": mean tensile stress median {tension['median']:.3g}, "
                                           f"max {tension['max']:.3g} MPa")
        print(f"vitrify: bridges under the spin at {args.spin:g} m/s ({sp['wheel']['diameter_mm']:g} mm wheel, hoop "
              f"{sp['mean_stress_mpa'][0]:.3g} MPa, radial {sp['mean_stress_mpa'][2]:.3g} MPa at "
              f"{sp['depth_um']:g} um){line}", file=sys.stderr)
    if "transport" in doc:
        t = doc["transport"]
        ff = ", ".join("none" if f is None else f"{f:.2f}" for f in t["formation_factor"])
        kk = ", ".join(f"{k:.3g}" for k in t["thermal_conductivity_w_mk"])
        print(f"vitrify: pores percolate {t['pores_percolate']}; formation factor x, y, z {ff}; "
              f"thermal conductivity {kk} W/(m K)", file=sys.stderr)
        if "permeability_diagonal_um2" in t:
            kd = ", ".join("none" if k is None else f"{k:.3g}" for k in t["permeability_diagonal_um2"])
            print(f"vitrify: permeability K_xx, K_yy, K_zz {kd} um^2", file=sys.stderr)
    stages = ", ".join(f"{k} {v:.1f} s" for k, v in timings.items())
    print(f"vitrify: properties in {time.perf_counter() - t0:.1f} s ({stages}; {comm.size if comm else 1} "
          f"process{'es' if comm and comm.size > 1 else ''})", file=sys.stderr)
