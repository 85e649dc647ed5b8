"""The outputs of three elements, and the section images of one, pinned to the bytes
they had before the source tree was reorganised: moving code between files must not
change a single output byte. ``report.json`` is pinned byte for byte too, with the
values of ``timings_s`` (not its keys) set to 0.

``python3 addon/tests/test_golden_outputs.py --record`` rewrites
``data/golden_outputs.json`` (only when an output is meant to change, with the reason in
the commit). The hashes are of one platform's build (the recorded Debian release,
compiler and processor): floating-point results may differ in the last bit on another
compiler or processor, so the test is skipped where the platform does not match.
"""

import hashlib
import json
import os
import platform
import shutil
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from conftest import run_cli  # noqa: E402

GOLDEN = os.path.join(HERE, "data", "golden_outputs.json")
FILES = ("element.vtu", "grains.ply", "bridges.ply", "bond.ply", "grains.json")
CASES = {
    "paper_left": ["--preset", "paper_left"],
    "paper_right": ["--preset", "paper_right"],
    "mixed": [os.path.join(HERE, "data", "mixed.toml")],
    # The default packing (Monte Carlo, the box cut from the periodic cell) and a
    # periodic element, both small.
    "monte_carlo_quick": ["--preset", "quick"],
    "periodic": [os.path.join(HERE, "data", "periodic.toml")],
}


def platform_key() -> str:
    cpu = ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            cpu = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")), "")
    except OSError:
        pass
    debian = ""
    if os.path.exists("/etc/debian_version"):
        debian = "Debian " + open("/etc/debian_version", encoding="utf-8").read().strip()
    gcc = ""
    if shutil.which("g++"):
        gcc = "g++ " + subprocess.run(["g++", "-dumpfullversion"], capture_output=True, text=True).stdout.strip()
    return f"{platform.system()} {platform.machine()} {cpu}; {debian}; {gcc}"


def sha(path: str) -> str:
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def output_hashes(out_dir: str, sections: bool = False) -> dict:
    h = {f: sha(os.path.join(out_dir, f)) for f in FILES}
    with open(os.path.join(out_dir, "report.json"), encoding="utf-8") as fh:
        report = json.load(fh)
    report["timings_s"] = {k: 0.0 for k in report["timings_s"]}
    h["report.json, timings 0"] = hashlib.sha256((json.dumps(report, indent=2) + "\n").encode()).hexdigest()
    if sections:
        folder = os.path.join(out_dir, "sections")
        for f in sorted(os.listdir(folder)):
            h["sections/" + f] = sha(os.path.join(folder, f))
    return h


def generate(case: str, out_dir: str) -> dict:
    proc = run_cli("generate", *CASES[case], "-o", out_dir, "-q")
    assert proc.returncode == 0, proc.stderr
    if case == "mixed":  # and two random structure cuts of it
        proc = run_cli("section", out_dir, "--random", "2", "--pixel-um", "1")
        assert proc.returncode == 0, proc.stderr
    return output_hashes(out_dir, sections=case == "mixed")


@pytest.mark.parametrize("case", sorted(CASES))
def test_outputs_are_the_pinned_bytes(case, tmp_path):
    with open(GOLDEN, encoding="utf-8") as fh:
        golden = json.load(fh)
    if golden["platform"] != platform_key():
        pytest.skip(f"hashes recorded on {golden['platform']!r}, this is {platform_key()!r}")
    # The paper presets (and mixed.toml) use the paper's bond model, whose outputs stay
    # as recorded; the quick preset and periodic.toml the solid model and the Monte
    # Carlo packing.
    got = generate(case, str(tmp_path / case))
    assert got == golden["cases"][case]


if __name__ == "__main__" and "--record" in sys.argv:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        doc = {"platform": platform_key(),
               "cases": {c: generate(c, os.path.join(tmp, c)) for c in sorted(CASES)}}
    with open(GOLDEN, "w", encoding="utf-8") as fh:
        json.dump(doc, fh, indent=1, sort_keys=True)
        fh.write("\n")
    print(json.dumps(doc, indent=1))
