"""What the subcommands share: exit statuses, the argument parser's error format,
progress on stderr, options used by several subcommands, loading a spec and checking
an output folder."""

from __future__ import annotations

import argparse
import time

from ..errors import InputError

EXIT_OK, EXIT_FAILURE, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130


class Progress:
    """Stage progress on stderr: a live line on a terminal, a few lines in logs."""

    def __init__(self, stream, quiet: bool):
        self.stream, self.quiet = stream, quiet
        self.tty = stream.isatty()
        self.last = ("", -1.0)
        self.t0 = time.perf_counter()

    def __call__(self, stage: str, fraction: float) -> bool:
        if self.quiet:
            return True
        step = 0.01 if self.tty else 0.25
        prev_stage, prev = self.last
        if stage == prev_stage and fraction < 1.0 and fraction - prev < step:
            return True
        self.last = (stage, fraction)
        text = f"[{time.perf_counter() - self.t0:7.2f} s] {stage:<10} {100 * fraction:5.1f} %"
        if self.tty:
            self.stream.write("\r" + text + ("\n" if fraction >= 1.0 else ""))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
        return True


class Parser(argparse.ArgumentParser):
    """argparse with the command's one-line error format (exit status 2)."""

    def error(self, message):
        self.exit(EXIT_INVALID, f"vitrify: invalid input: {message} (see '{self.prog} --help')\n")


def check_number(option: str, value: float, lo: float, hi: float, lo_open: bool = True) -> None:
    """An InputError unless ``lo < value <= hi`` (``lo <= value`` with ``lo_open``
    False); nan and infinities are never in range."""
    ok = (value > lo if lo_open else value >= lo) and value <= hi
    if not ok:
        low = f"> {lo:g}" if lo_open else f">= {lo:g}"
        raise InputError(f"{option}: must be {low} and <= {hi:g}, got {value}")


def check_phase_options(args) -> None:
    """--h of analyze-image and twin: a positive saddle depth (0 and nan break the
    h-maxima transform)."""
    check_number("--h", args.h, 0.0, 1e4)
    if args.thresholds is not None:
        for t in args.thresholds:
            if t != t or abs(t) == float("inf"):
                raise InputError(f"--thresholds: must be finite numbers, got {args.thresholds}")


def min_area_option(p) -> None:
    p.add_argument("--min-area-um2", type=float, default=0.0, metavar="A",
                   help="leave grain sections smaller than A um^2 out of the statistics (not of the area "
                        "fractions): a detection limit, the same for model and real cuts (default: 0)")


def check_min_area(args) -> None:
    if not args.min_area_um2 >= 0:  # also refuses nan
        raise InputError(f"--min-area-um2: must be >= 0, got {args.min_area_um2}")


def phase_options(p, otsu_over: str, unit: str) -> None:
    """The options of grey-value segmentation shared by analyze-image and twin."""
    p.add_argument("--thresholds", type=float, nargs=2, metavar=("PORE_BOND", "BOND_GRAIN"),
                   help=f"grey thresholds (default: multi-level Otsu {otsu_over})")
    p.add_argument("--mask", choices=("auto", "none"), default="auto", help="specimen mask (default: auto)")
    p.add_argument("--h", type=float, default=2.0, metavar=unit,
                   help=f"saddle depth that splits touching grains, {unit.lower()} (default: 2)")
    min_area_option(p)


def preset_names() -> list[str]:
    from ..spec.presets import PRESETS

    return list(PRESETS)


def load_spec(path: str | None, seed: int | None, preset: str | None = None) -> dict:
    """The validated spec of SPEC.toml, of a preset, or the built-in default."""
    from .. import spec as specmod
    from ..spec.presets import PRESETS, preset as preset_spec

    if preset is not None:
        if path:
            raise InputError("--preset and SPEC.toml: give one of them")
        if preset not in PRESETS:
            raise InputError(f"--preset: must be one of {', '.join(PRESETS)}, got {preset!r}")
        data = preset_spec(preset)
    else:
        data = specmod.load(path) if path else specmod.default_spec()
    if seed is not None:
        data = dict(data, seed=seed)
    return specmod.validate(data)


def spec_inputs(path: str | None, spec: dict) -> list[str]:
    """The files and folders a run reads (the spec file, grain meshes, the CT volume
    and its library): an output folder must not be one of them or hold one."""
    g = spec["grains"]
    meshes = g["meshes"] if isinstance(g["meshes"], list) else [g["meshes"]]
    return [p for p in [path, *meshes, g["ct"]["volume"], g["ct"]["library"]] if p]
