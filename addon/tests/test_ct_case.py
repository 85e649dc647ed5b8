"""The paper's right element from real CT grains (preset paper_right_ct): the
fractions are met, no grains overlap (an independent NumPy check), and the same seed
gives the same files, with one thread or two.

The preset extracts its library from the whole shared stack (456 s, see docs/ct.md and
scripts/bench_ct_case.py); here the library comes from 60 of its 196 slices (about a
minute, 269 grains), and everything else is the preset."""

import json
import os

import numpy as np
import pytest

from overlap import overlapping_pairs, posed_meshes, winding_number
from vitrify.pipeline import grain_sources
from vitrify import native, pipeline, spec
from vitrify.io import outputs
from vitrify.spec import presets

SLICES = os.path.join(presets.shared_data(), "ct-bonded-sand", "slices")
needs_data = pytest.mark.skipif(not os.path.isdir(SLICES), reason=f"shared data not found at {SLICES} "
                                "(set VITRIFY_SHARED_DATA)")


def cube(lo, a):
    v = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float) * a + lo
    t = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
                  [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])
    return v, t


def test_the_independent_overlap_check_finds_crossing_and_nested_grains():
    a = cube(np.zeros(3), 10.0)
    assert overlapping_pairs([a, cube(np.array([10.5, 0, 0]), 10.0)]) == []  # 0.5 apart
    assert overlapping_pairs([a, cube(np.array([9.5, 2, 2]), 10.0)]) == [(0, 1)]  # faces cross
    assert overlapping_pairs([a, cube(np.array([2.0, 2, 2]), 3.0)]) == [(0, 1)]  # nested, no crossing
    assert overlapping_pairs([cube(np.array([2.0, 2, 2]), 3.0), a]) == [(0, 1)]
    assert winding_number(np.array([5.0, 5, 5]), *a) == pytest.approx(1.0)
    assert winding_number(np.array([15.0, 5, 5]), *a) == pytest.approx(0.0, abs=1e-12)


@pytest.fixture(scope="module")
def sub_stack(tmp_path_factory):
    """Slices 71-130 of the shared stack (links), and their grain library."""
    folder = tmp_path_factory.mktemp("ct60")
    for i in range(71, 131):
        os.symlink(os.path.join(SLICES, f"CT{i:03d}.png"), folder / f"CT{i:03d}.png")
    return str(folder), str(tmp_path_factory.mktemp("ct60lib"))


def ct_spec(sub_stack, **changes) -> dict:
    s = presets.preset("paper_right_ct")
    s["grains"]["ct"]["volume"], s["grains"]["ct"]["library"] = sub_stack
    for key, value in changes.items():
        *tables, name = key.split(".")
        d = s
        for t in tables:
            d = d[t]
        d[name] = value
    return spec.validate(s)


def posed_grains(result) -> list:
    return posed_meshes(result.grains, result.packing)


@pytest.fixture(scope="module")
def ct_case(sub_stack):
    folder, summary = grain_sources.ct_library(ct_spec(sub_stack)["grains"]["ct"])
    assert summary["grains"] >= 125, summary  # enough distinct grains for the element
    return pipeline.run(ct_spec(sub_stack))


@needs_data
def test_ct_case_meets_the_fractions(ct_case):
    r = ct_case.report()
    s = ct_case.spec
    assert r["grains"]["non_convex"] == 125 and r["grains"]["distinct_grains_drawn"] == 125
    assert r["grain_volume_fraction"] == pytest.approx(0.35, abs=1e-3)
    assert r["bond_converged"]
    assert abs(r["bond_volume_fraction"] - 0.15) <= s["bond"]["tolerance"]
    # The same fractions from the tetrahedra, which the mesher made independently of
    # the clipped grains.
    v = ct_case.region_volumes()
    box = 320.0 ** 3
    assert v["total"] == pytest.approx(box, rel=1e-9)
    assert v["grain"] / box == pytest.approx(r["grain_volume_fraction"], rel=1e-8)
    assert r["mesh_grain_region_error"] <= 1e-8
    assert v["bond"] / box == pytest.approx(r["bond_volume_fraction"], rel=1e-9)
    # Every grain in the element is valid after the cut.
    nat = native.load()
    for g in ct_case.element.grains:
        assert nat.check_mesh(g.vertices, g.triangles)["ok"], g.id


@needs_data
def test_ct_case_grains_do_not_overlap(ct_case):
    assert overlapping_pairs(posed_grains(ct_case)) == []


@needs_data
def test_overlap_check_sees_ct_grains_overlap_when_pushed_together(ct_case):
    # The check is not blind on these meshes: of the two grains whose vertices come
    # closest, one moved until those vertices meet and then 3 um further overlaps.
    meshes = posed_grains(ct_case)
    c = np.array([v.mean(axis=0) for v, _ in meshes])
    d = np.linalg.norm(c[:, None] - c[None], axis=2) + np.eye(len(c)) * 1e9
    i, j = np.unravel_index(np.argmin(d), d.shape)
    (vi, ti), (vj, tj) = meshes[i], meshes[j]
    dist = np.linalg.norm(vi[:, None] - vj[None], axis=2)
    a, b = np.unravel_index(np.argmin(dist), dist.shape)
    delta = vi[a] - vj[b]
    assert overlapping_pairs([(vi, ti), (vj, tj)]) == []
    assert overlapping_pairs([(vi, ti), (vj + delta * (1 + 3.0 / np.linalg.norm(delta)), tj)]) == [(0, 1)]


@needs_data
def test_ct_element_same_seed_same_files_with_one_or_two_threads(sub_stack, tmp_path, ct_case):
    # A smaller element of the same grains (the library is extracted by ct_case).
    small = ct_spec(sub_stack, **{"element.size_um": 200.0, "grains.count": 30, "grains.volume_fraction": 0.3,
                                  "bond.volume_fraction": 0.12, "mesh.max_tet_volume_um3": 2000.0,
                                  "packing.relax_sweeps": 20})
    files = []
    for threads in (1, 2):
        out = tmp_path / f"t{threads}"
        outputs.write_outputs(pipeline.run(small, threads=threads), str(out))
        files.append({n: (out / n).read_bytes() for n in sorted(os.listdir(out))})
    assert files[0].keys() == files[1].keys()
    for name in files[0]:
        if name == "report.json":
            a, b = (json.loads(f[name]) for f in files)
            a.pop("timings_s"), b.pop("timings_s")
            assert a == b
        else:
            assert files[0][name] == files[1][name], name


@needs_data
def test_ct_grains_grid_cells_are_met_or_refused(ct_case, sub_stack):
    """The reachable-composition grid with the CT grains (test_bond_grid.py has the
    convex shapes): the solid bond on this element at 0.05 to 0.25 bond."""
    from test_bond_grid import check

    from vitrify.analysis import bond_grid

    base = ct_spec(sub_stack)
    cells = bond_grid.row(base, "ct", base["grains"]["volume_fraction"], [0.05, 0.15, 0.25])
    check(cells, base["bond"]["tolerance"])
    assert all(c["outcome"] == "reached" for c in cells), cells


@needs_data
def test_ct_grains_pack_by_monte_carlo_without_overlaps(ct_case, sub_stack):
    """The Monte Carlo packing with the non-convex CT grains: the fraction met in the
    box, no grain in or near the box closer to a face than the rule allows, and no two
    grains overlapping by the independent check."""
    import importlib

    run = importlib.import_module("vitrify.pipeline.run")
    s = ct_spec(sub_stack, **{"packing.method": "monte_carlo"})
    grains, packing, element, _ = run.build_element(s)
    assert packing.stats.fraction_before_cut == pytest.approx(s["grains"]["volume_fraction"], abs=1e-9)
    # The cut snaps vertices near the faces (measured 5e-7 here; the paper's method: 1e-3).
    assert element.grain_fraction == pytest.approx(s["grains"]["volume_fraction"], abs=1e-5)
    assert packing.stats.face_clearance_violations == 0
    in_box = {g.id for g in element.grains}
    meshes = posed_meshes(grains, packing, in_box)
    assert overlapping_pairs(meshes) == []


@needs_data
@pytest.mark.parametrize("fraction", [0.30, 0.50])
def test_ct_grains_grid_by_monte_carlo(ct_case, sub_stack, fraction):
    """30 CT grains of 91 um in a 250 um box by the Monte Carlo packing: the fraction
    met in the cut element (every cut capped as the element caps it) and no two grains
    overlapping by the independent check. The dense end (0.55, 0.60) takes minutes for
    these grains: scripts/bench_packing.py --grains ct, in docs/packing.md."""
    import importlib

    run = importlib.import_module("vitrify.pipeline.run")
    s = ct_spec(sub_stack, **{"packing.method": "monte_carlo", "grains.count": 30, "element.size_um": 250.0,
                              "grains.volume_fraction": fraction})
    grains, packing, element, _ = run.build_element(s)
    assert element.grain_fraction == pytest.approx(fraction, abs=1e-5)
    assert packing.stats.face_clearance_violations == 0
    meshes = posed_meshes(grains, packing, {g.id for g in element.grains})
    assert overlapping_pairs(meshes) == []
