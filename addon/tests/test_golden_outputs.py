"""The outputs of three elements pinned to the bytes they had before the source tree was
reorganised: moving code between files must not change a single output byte.

``python3 addon/tests/test_golden_outputs.py --record`` rewrites
``data/golden_outputs.json`` (only when an output is meant to change, with the reason in
the commit). The hashes are of this machine kind's build (Debian 12, GCC 12, x86-64):
floating-point results may differ in the last bit on another compiler or processor, so
the test is skipped where the recorded platform does not match.
"""

import hashlib
import json
import os
import platform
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
}


def platform_key() -> str:
    cpu = ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            cpu = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")), "")
    except OSError:
        pass
    return f"{platform.system()} {platform.machine()} {cpu}"


def output_hashes(out_dir: str) -> dict:
    h = {f: hashlib.sha256(open(os.path.join(out_dir, f), "rb").read()).hexdigest() for f in FILES}
    with open(os.path.join(out_dir, "report.json"), encoding="utf-8") as fh:
        report = json.load(fh)
    report.pop("timings_s")
    h["report.json without timings_s"] = hashlib.sha256(
        json.dumps(report, sort_keys=True).encode()).hexdigest()
    return h


def generate(case: str, out_dir: str) -> dict:
    proc = run_cli("generate", *CASES[case], "-o", out_dir, "-q")
    assert proc.returncode == 0, proc.stderr
    return output_hashes(out_dir)


@pytest.mark.parametrize("case", sorted(CASES))
def test_outputs_are_the_pinned_bytes(case, tmp_path, paper_run):
    with open(GOLDEN, encoding="utf-8") as fh:
        golden = json.load(fh)
    if golden["platform"] != platform_key():
        pytest.skip(f"hashes recorded on {golden['platform']!r}, this is {platform_key()!r}")
    # The paper's left element is the default run the session already made.
    got = output_hashes(str(paper_run)) if case == "paper_left" else generate(case, str(tmp_path / case))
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
