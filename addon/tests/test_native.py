import numpy as np
import pytest

from vitrify import native


def test_native_module_matches_package():
    nat = native.load()
    import vitrify

    assert nat.__version__ == vitrify.__version__


def test_diagnosis_names_the_fix(monkeypatch, tmp_path):
    monkeypatch.setattr(native, "_HERE", str(tmp_path))
    assert "not built" in native.diagnose() and "./setup" in native.diagnose()
    (tmp_path / "_native.cpython-39-x86_64-linux-gnu.so").write_bytes(b"")
    msg = native.diagnose()
    assert "another Python" in msg and "cpython-39" in msg


def test_geometry_bindings_validate_input():
    nat = native.load()
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        nat.bounding_sphere(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="out of range"):
        nat.check_mesh(np.zeros((3, 3)), np.array([[0, 1, 5]]))
    v, t = nat.platonic_solid("hexahedron")
    assert nat.mass_properties(v, t)["volume"] == pytest.approx((2 / np.sqrt(3)) ** 3)


def test_progress_callback_can_cancel():
    nat = native.load()
    from vitrify import pipeline, spec

    s = spec.default_spec()
    calls = []

    def progress(stage, fraction):
        calls.append(stage)
        return stage != "packing"

    with pytest.raises(nat.Cancelled):
        pipeline.run(s, progress=progress)
    assert "packing" in calls


def test_progress_returning_none_does_not_cancel_and_errors_propagate():
    from vitrify import pipeline, spec

    s = spec.validate({"grains": {"count": 30}, "element": {"size_um": 90.0}, "packing": {"relax_sweeps": 5},
                       "bond": {"volume_fraction": 0.22}})
    stages = []
    result = pipeline.run(s, progress=lambda stage, f: stages.append(stage))  # returns None
    assert len(result.element.grains) > 0
    assert {"grains", "packing", "cut"} <= set(stages)

    class Boom(Exception):
        pass

    def explode(stage, fraction):
        if stage == "packing":
            raise Boom("from the callback")
        return True

    with pytest.raises(Boom):
        pipeline.run(s, progress=explode)


def test_unreachable_fraction_carries_best():
    nat = native.load()
    from vitrify import pipeline, spec

    s = spec.validate({"grains": {"volume_fraction": 0.9}, "bond": {"volume_fraction": 0.05}})
    g = nat.make_grains(pipeline.grain_params(s, nat), 1)
    with pytest.raises(nat.UnreachableTarget) as err:
        nat.pack_grains(g, pipeline.packing_params(s, nat), 1)
    assert 0.3 < err.value.best < 0.9
    assert "0.900" in str(err.value)


def test_unreachable_bond_carries_the_fraction_it_reached(small_result):
    """Bond too small for the mesh (the paper's model): the error carries the fraction at
    the thinnest neck, the number its message gives."""
    import re

    from vitrify import pipeline, spec

    nat = native.load()
    r = small_result
    s = spec.validate(dict(r.spec, bond=dict(r.spec["bond"], volume_fraction=0.01, model="paper")))
    with pytest.raises(nat.UnreachableTarget) as err:
        nat.make_bond(r.mesh, r.element, r.grains, r.packing, pipeline.bond_params(s, nat), s["seed"], 0)
    said = float(re.search(r"the bond fraction is ([0-9.]+)", str(err.value)).group(1))
    assert err.value.best == pytest.approx(said, abs=1e-4)
    assert 0.01 < err.value.best < r.report()["bond_volume_fraction"]


@pytest.mark.parametrize("overrides", [
    {"grains": {"shape": "mixed", "count": 60}, "element": {"size_um": 120.0},
     "bond": {"volume_fraction": 0.25}},
    {"grains": {"shape": "hexahedron", "count": 60, "volume_fraction": 0.3},
     "element": {"size_um": [150.0, 120.0, 100.0]}, "packing": {"rotations": False},
     "bond": {"volume_fraction": 0.25, "growth": {"alpha1_deg": [45.0, 90.0]}}},
    {"grains": {"volume_fraction": 0.3}, "packing": {"compact_toward": "plane", "plane_axis": "y"},
     "mesh": {"max_tet_volume_um3": 30.0}},
])
def test_other_specs_through_the_pipeline(overrides):
    """Two or more specs besides the paper's case: packing, and the bond iteration
    (section 3.8) reaching its target within the tolerance in at most 6 iterations."""
    from vitrify import pipeline, spec

    s = spec.validate(overrides)
    r = pipeline.run(s).report()
    assert r["grain_volume_fraction"] == pytest.approx(s["grains"]["volume_fraction"], abs=0.002)
    assert r["packing"]["face_clearance_violations"] == 0
    assert r["bond_converged"]
    assert abs(r["bond_volume_fraction"] - s["bond"]["volume_fraction"]) < s["bond"]["tolerance"]
    assert len(r["bond_iterations"]) <= 6, r["bond_iterations"]


def test_grain_face_area_bound_refines_the_grain_surfaces():
    """mesh.max_grain_face_area_um2 reaches TetGen: a bound below the natural triangle
    size adds triangles on the grains (counted as pore-grain cell faces)."""
    nat = native.load()
    from vitrify import pipeline, spec

    counts = []
    for area in (0.0, 4.0):
        s = spec.validate({"grains": {"count": 20}, "element": {"size_um": 70.0},
                           "mesh": {"max_grain_face_area_um2": area}})
        g = nat.make_grains(pipeline.grain_params(s, nat), 1)
        params = pipeline.packing_params(s, nat)
        pk = nat.pack_grains(g, params, 1)
        g = nat.with_images(g, pk) if len(pk.image_of) else g
        mesh = nat.mesh_element(nat.cut_element(g, pk, params.box), pipeline.mesh_options(s, nat))
        region = np.asarray(mesh.grain)
        nb = np.asarray(mesh.neighbours)
        pore = region < 0
        other = np.where(nb >= 0, region[np.clip(nb, 0, None)], -1)
        on_grain = (other >= 0) & pore[:, None]
        counts.append(int(on_grain.sum()))
        if area > 0:  # the grain-surface triangles respect the bound
            pts, tets = np.asarray(mesh.points), np.asarray(mesh.tets)
            t, k = np.nonzero(on_grain)
            tri = pts[np.stack([tets[t, (k + j) % 4] for j in (1, 2, 3)], axis=1)]
            areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
            # TetGen refines to the bound; its optimisation (O2/3, flips) may then flip
            # two coplanar surface triangles into one slightly larger (1 of 1000s here,
            # 4.5 % over; none without optimisation).
            assert np.mean(areas > area * (1 + 1e-9)) < 0.01
            assert areas.max() <= 1.1 * area
    assert counts[1] > 1.3 * counts[0], counts


def test_bad_plc_then_good_plc_in_one_process():
    """TetGen runs in a worker process: an intersecting PLC is a clear error, and the
    same Python process meshes again afterwards."""
    nat = native.load()
    from vitrify import pipeline

    opts = nat.MeshOptions()
    opts.max_tet_volume_um3 = 0.5
    opts.worker = pipeline.tetgen_worker(nat)
    cube = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]

    def two_cubes(offset):
        pts = [(ox + (i & 1), (i >> 1) & 1, (i >> 2) & 1) for ox in (0.0, offset) for i in range(8)]
        facets = [[list(f)] for f in cube] + [[[v + 8 for v in f]] for f in cube]
        return np.array(pts, dtype=float), facets

    for _ in range(2):
        pts, facets = two_cubes(0.5)  # overlapping
        with pytest.raises(nat.MeshingError, match="invalid PLC.*intersecting"):
            nat.tetrahedralize_plc(pts, facets, [], opts)
        pts, facets = two_cubes(2.0)  # disjoint
        mesh = nat.tetrahedralize_plc(pts, facets, [], opts)
        assert mesh.num_tets > 0


def test_subdivision_masks():
    nat = native.load()
    q = nat.subdivide([(0, 8), (16, 64), (48, 0)], 1)
    assert q == [(0, 8), (8, 36), (18, 49), (32, 32), (48, 0)]
    assert len(nat.subdivide([(0, 1), (0.5, 0.5), (1, 1)], 3)) == 17


def test_native_parameters_carry_the_spec_key_names():
    """Every bound parameter field is the spec key of the same name (so the builders
    copy keys by name), except the few that are not plain spec keys."""
    from vitrify import pipeline
    from vitrify import spec as specmod

    nat = native.load()
    # No value at the native default, so a key a builder forgets shows.
    s = specmod.validate({
        "grains": {"count": 77, "size_um": 33.0, "size_spread": 0.07, "volume_fraction": 0.31,
                   "randomization": {"stretch": 0.11, "vertex_jitter": 0.03, "corner_cut_probability": 0.6,
                                     "corner_cut_depth": [0.2, 0.4], "edge_cut_probability": 0.2,
                                     "edge_cut_depth": [0.15, 0.45], "cut_tilt_deg": 12.0}},
        "packing": {"compact_toward": "plane", "plane_axis": "y", "rotations": False, "relax": False,
                    "relax_sweeps": 77, "min_gap_um": 0.7, "max_sweeps": 1234, "stickiness": 0.5,
                    "contact_range_um": 2.5},
        "mesh": {"max_tet_volume_um3": 17.0, "max_grain_face_area_um2": 3.0},
        "bond": {"volume_fraction": 0.13, "tolerance": 0.002, "max_iterations": 7, "adjacency_factor": [1.4, 2.4],
                 "circle_positions": 8, "skip_occluded": False, "skip_unspannable": False,
                 "growth": {"alpha1_deg": [40.0], "alpha2_deg": 20.0}, "model": "solid",
                 "attachment": {"width": 0.7, "thickness": 0.3}}})
    # Written out by the builders: the box and the fraction, element.periodic, and
    # packing.contacts = 'jammed' as contacts_by_removal.
    not_keys = {"GrainParams": {"shapes", "randomization"}, "PackingParams": {"box", "periodic", "contacts_by_removal"},
                "MeshOptions": {"worker"}, "BondParams": {"queries"}}
    tables = {"GrainParams": s["grains"], "GrainRandomization": s["grains"]["randomization"],
              "PackingParams": {**s["packing"], "volume_fraction": 0}, "MeshOptions": s["mesh"],
              "BondParams": {**s["bond"], **s["bond"]["growth"], **s["bond"]["attachment"]}}
    built = {"GrainParams": pipeline.grain_params(s, nat), "PackingParams": pipeline.packing_params(s, nat),
             "MeshOptions": pipeline.mesh_options(s, nat), "BondParams": pipeline.bond_params(s, nat)}
    built["GrainRandomization"] = built["GrainParams"].randomization
    for cls, table in tables.items():
        fields = {a for a in dir(getattr(nat, cls)) if not a.startswith("_")} - not_keys.get(cls, set())
        assert fields <= set(table), (cls, fields - set(table))
        # and the builders set every one of them to the spec's value
        for f in fields:
            got, want = getattr(built[cls], f), table[f]
            if f == "volume_fraction" and cls == "PackingParams":
                want = s["grains"]["volume_fraction"]
            got = list(got) if isinstance(got, (tuple, list)) else got
            want = list(want) if isinstance(want, (tuple, list)) else want
            assert got == pytest.approx(want) if not isinstance(want, str) else got == want, (cls, f, got, want)
