"""The Monte Carlo packing (packing.method = "monte_carlo"): the fraction met exactly in
the box, no overlapping grains (the independent NumPy check), no layers (the structure
factor of the centres against uniformly random centres), uniform orientations
(Bingham's test), images of grains across the periodic cell, and the paper's
compressed lattice failing the same layer test."""

import importlib

import numpy as np
import pytest

from overlap import overlapping_pairs, posed_meshes
from vitrify import spec
from vitrify.pipeline import randomness

run = importlib.import_module("vitrify.pipeline.run")

# The paper's left case and three others: shapes, fractions and box shapes.
SPECS = {
    "paper_left": {},  # the default's composition
    "mixed_035": {"seed": 4, "grains": {"shape": "mixed", "count": 80, "volume_fraction": 0.35},
                  "element": {"size_um": 140.0}},
    "hexahedra_045": {"seed": 5, "grains": {"shape": "hexahedron", "count": 90, "volume_fraction": 0.45},
                      "element": {"size_um": [160.0, 140.0, 120.0]}},
    "octahedra_030": {"seed": 6, "grains": {"shape": "octahedron", "count": 70, "size_um": 40.0,
                                            "volume_fraction": 0.30}, "element": {"size_um": 120.0}},
}


def monte_carlo(overrides: dict) -> dict:
    s = {k: dict(v) if isinstance(v, dict) else v for k, v in overrides.items()}
    s["packing"] = dict(s.get("packing", {}), method="monte_carlo")
    return spec.validate(s)


def build(s):
    grains, packing, element, _ = run.build_element(s)
    return grains, packing, element


def centres_in_box(packing, element):
    c = np.asarray(packing.translations)
    lo, hi = (np.asarray(b) for b in element.box)
    return c[np.all((c >= lo) & (c <= hi), axis=1)]


@pytest.fixture(scope="module", params=sorted(SPECS))
def packed(request):
    s = monte_carlo(SPECS[request.param])
    return request.param, s, *build(s)


def test_fraction_met_in_the_box_and_no_grains_overlap(packed):
    name, s, grains, packing, element = packed
    assert element.grain_fraction == pytest.approx(s["grains"]["volume_fraction"], abs=1e-9)
    assert packing.stats.face_clearance_violations == 0
    # Every grain that reaches into the box, images included, against every other.
    in_box = {g.id for g in element.grains}
    meshes = posed_meshes(grains, packing, in_box)
    assert len(meshes) == len(element.grains)
    assert overlapping_pairs(meshes) == []


def test_images_are_copies_of_their_grains(packed):
    name, s, grains, packing, element = packed
    n = s["grains"]["count"]
    image_of = list(packing.image_of)
    assert len(grains) == n + len(image_of) == len(packing.translations)
    assert packing.stats.images == len(image_of)
    for k, src in enumerate(image_of):
        g, o = grains[n + k], grains[src]
        assert g.id == max(x.id for x in grains[:n]) + 1 + k
        assert np.array_equal(np.asarray(g.vertices), np.asarray(o.vertices)) and g.volume == o.volume


def test_no_layers_in_any_direction(packed):
    """The largest structure factor of the centres in the box along each axis stays
    below the 99th percentile of the same number of uniformly random centres."""
    name, s, grains, packing, element = packed
    lo, hi = (np.asarray(b) for b in element.box)
    c = centres_in_box(packing, element)
    for k in range(3):
        lengths = randomness.wavelengths(hi[k] - lo[k], 10.0)
        peak = randomness.structure_factor(c[:, k] - lo[k], lengths).max()
        reference = randomness.random_reference(len(c), hi[k] - lo[k], lengths, draws=400)
        assert peak < reference, (name, k, peak, reference)


def test_orientations_are_uniform(packed):
    """Bingham's test on the grains' longest principal axes (all grains of the cell):
    uniform at the 1 % level."""
    name, s, grains, packing, element = packed
    n = s["grains"]["count"]
    axes = np.array([randomness.principal_axes(g.vertices, r) for g, r in zip(grains[:n], packing.rotations[:n])])
    statistic, p = randomness.bingham_test(axes)
    assert p > 0.01, (name, statistic, p)


def test_the_layer_test_catches_the_papers_compressed_lattice():
    """The same test on the paper's method (HCP compressed toward the centre) fails
    along z: the lattice's layers."""
    s = spec.validate({"packing": {"method": "paper"}})
    grains, packing, element = build(s)
    c = centres_in_box(packing, element)
    lengths = randomness.wavelengths(160.0, 10.0)
    peak = randomness.structure_factor(c[:, 2], lengths).max()
    assert peak > randomness.random_reference(len(c), 160.0, lengths, draws=400)


def test_bingham_test_rejects_aligned_axes():
    rng = np.random.default_rng(0)
    axes = np.array([0.0, 0.0, 1.0]) + 0.2 * rng.normal(size=(100, 3))
    assert randomness.bingham_test(axes)[1] < 1e-6
    assert randomness.bingham_test(rng.normal(size=(2000, 3)))[1] > 0.001


def test_same_seed_same_packing():
    s = monte_carlo(SPECS["octahedra_030"])
    a, b = build(s)[1], build(s)[1]
    assert np.array_equal(np.asarray(a.translations), np.asarray(b.translations))
    assert np.array_equal(np.asarray(a.rotations), np.asarray(b.rotations))


def test_too_few_grains_for_the_box_names_the_count():
    s = monte_carlo({"grains": {"count": 40}})
    with pytest.raises(spec.SpecError, match="grains.count: at least"):
        build(s)


def test_report_and_grains_json_say_how_it_was_packed(tmp_path):
    from vitrify.io.outputs import grains_json

    s = monte_carlo(SPECS["octahedra_030"])
    r = run.run(s)
    rep = r.report()
    p = rep["packing"]
    assert p["method"] == "monte_carlo" and p["images"] == len(r.packing.image_of)
    assert rep["grains_created"] == 70
    assert p["cell_size_um"][0] >= 120.0 and p["start_fraction"] == pytest.approx(0.10)
    g = grains_json(r)["grains"]
    assert len(g) == 70 + p["images"]
    assert all("image_of" in x for x in g[70:]) and not any("image_of" in x for x in g[:70])


def test_report_measures_say_random(packed):
    """The report's measures (pipeline.randomness.packing_measures, as report.json has
    them): S(lambda) of the density fluctuations below the random reference along every
    axis, g(r) beyond two shells where the box reaches there, uniform orientations."""
    name, s, grains, packing, element = packed
    n = s["grains"]["count"]
    lo, hi = element.box
    m = randomness.packing_measures(np.asarray(packing.translations), lo, hi,
                                    float(np.mean([g.size for g in grains[:n]])),
                                    [np.asarray(g.vertices) for g in grains[:n]], list(packing.rotations)[:n])
    ax = m["structure_factor_along_axes"]
    assert all(a < b for a, b in zip(ax["largest"], ax["random_99th_percentile"])), (name, ax)
    # g(r) reaches past two shells (2.5 grain sizes) only where 3/4 of the shortest
    # edge does: here only in the paper's case, whose 60 centroids leave a bin there a
    # few pairs (1.07-1.34 over packings); the larger element below tests the bound.
    g = m["pair_correlation"]["largest_beyond_two_shells"]
    assert (g is None) == (name != "paper_left"), (name, g)
    assert m["orientation"]["p_value"] > 0.01 and m["orientation"]["grains"] == n


def test_pair_correlation_of_a_larger_element_has_no_far_shells():
    """400 grains in a 240 um box (about 200 centroids, g(r) to 180 um = 4.2 grain
    sizes): no peak above 1.3 beyond the first two neighbour shells; S(lambda) below
    the random reference along every axis."""
    s = monte_carlo({"seed": 7, "grains": {"count": 400}, "element": {"size_um": 240.0}})
    grains, packing, element = build(s)
    lo, hi = element.box
    m = randomness.packing_measures(np.asarray(packing.translations), lo, hi,
                                    float(np.mean([g.size for g in grains[:400]])), [], [])
    g = m["pair_correlation"]
    assert m["centres"] > 150 and np.asarray(g["r_um"])[-1] > 4.0 * g["two_shells_um"] / 2.5
    assert g["largest_beyond_two_shells"] < 1.3, g["largest_beyond_two_shells"]
    ax = m["structure_factor_along_axes"]
    assert all(a < b for a, b in zip(ax["largest"], ax["random_99th_percentile"])), ax


# (shape, fraction, min_gap_um). The dense end: the shrinking compression alone
# stalls below these (octahedra 0.577, icosahedra 0.575, mixed 0.592, hexahedra 0.593
# here); the isobaric sweeps after it reach them. Tetrahedra with the 1 um gap reach
# about 0.57 (the gap adds 14 % to a 40 um tetrahedron's volume), with 0.1 um 0.60.
GRID = [(shape, f, 1.0) for shape in ("tetrahedron", "octahedron", "hexahedron", "icosahedron", "mixed")
        for f in (0.30, 0.50)] + [("hexahedron", 0.62, 1.0), ("octahedron", 0.60, 1.0), ("icosahedron", 0.60, 1.0),
                                  ("mixed", 0.60, 1.0), ("tetrahedron", 0.60, 0.1)]


@pytest.mark.parametrize("shape, fraction, gap", GRID)
def test_grid_of_shapes_and_fractions(shape, fraction, gap):
    """Every convex shape and the mixture, from 0.30 to 0.60 (0.62 for hexahedra): the
    fraction met in the box and no two grains overlapping (the independent check; the
    exact gaps of the dense end: MonteCarloPacking.DenseEndUnderPressure). The densest
    fractions each shape reaches are in docs/packing.md."""
    s = monte_carlo({"seed": 11, "element": {"size_um": 100.0}, "packing": {"min_gap_um": gap},
                     "grains": {"shape": shape, "count": 60, "size_um": 40.0, "volume_fraction": fraction}})
    grains, packing, element = build(s)
    assert element.grain_fraction == pytest.approx(fraction, abs=1e-9)
    in_box = {g.id for g in element.grains}
    meshes = posed_meshes(grains, packing, in_box)
    assert overlapping_pairs(meshes) == []


def test_grains_large_against_the_gap_compress():
    """Grains of 334 um with the 1 um gap (the convex digital twin of the CT stack,
    seed 3): the gap holds each shrink of the cell to a small step, and a grow-back
    after caught pairs must undo no more than that step (it once undid a full step and
    the compression stalled at 0.27)."""
    s = monte_carlo({"seed": 3, "element": {"size_um": 1627.31},
                     "grains": {"shape": "mixed", "count": 180, "size_um": 333.794, "size_spread": 0.3192,
                                "volume_fraction": 0.5163}})
    grains, packing, element = build(s)
    assert element.grain_fraction == pytest.approx(0.5163, abs=1e-9)


def test_stickiness_makes_contacts():
    """packing.stickiness: the sweeps at the final fraction attract grains within
    min_gap + contact_range of each other; the mean number of such neighbours rises
    from the hard grains' and the fraction, gaps and randomness tests still hold."""
    base = {"seed": 2, "grains": {"shape": "octahedron", "count": 60, "size_um": 40.0, "volume_fraction": 0.35},
            "element": {"size_um": 100.0}, "packing": {"relax_sweeps": 200, "contact_range_um": 2.0}}
    hard = monte_carlo(base)
    sticky = monte_carlo({**base, "packing": {**base["packing"], "stickiness": 4.0}})
    _, p_hard, _ = build(hard)
    grains, p_sticky, element = build(sticky)
    assert p_sticky.stats.mean_contacts > p_hard.stats.mean_contacts + 1.0
    assert element.grain_fraction == pytest.approx(0.35, abs=1e-9)
    in_box = {g.id for g in element.grains}
    meshes = posed_meshes(grains, p_sticky, in_box)
    assert overlapping_pairs(meshes) == []


def test_stickiness_needs_the_monte_carlo_method():
    with pytest.raises(spec.SpecError) as err:
        spec.validate({"packing": {"method": "paper", "stickiness": 1.0}})
    assert err.value.key == "packing.stickiness"


def test_jammed_contacts_keep_a_skeleton():
    """packing.contacts = 'jammed': compressed until the grains jam, then the grains
    with the fewest contacts for their surface taken out to the fraction: far more
    contacts than hard grains at the same fraction, the fraction met exactly, no
    overlaps."""
    base = {"seed": 2, "grains": {"shape": "octahedron", "count": 80, "size_um": 40.0, "volume_fraction": 0.30},
            "element": {"size_um": 90.0}, "packing": {"contact_range_um": 2.0}}
    _, hard, _ = build(monte_carlo(base))
    grains, packing, element = build(monte_carlo({**base, "packing": {**base["packing"], "contacts": "jammed"}}))
    st = packing.stats
    # Jammed under the isobaric sweeps (0.630), beyond where the shrinking alone
    # stops (0.567 for these octahedra with the 1 um gap).
    assert st.pressure_sweeps > 0 and st.final_pressure > 0
    assert st.jammed_fraction > 0.6
    # The jammed fraction is that of all grains in the final cell; about a half of
    # them go to bring 0.630 down to 0.30.
    assert sum(g.volume for g in list(grains)[:80]) / np.prod(st.cell_size_um) == pytest.approx(st.jammed_fraction)
    assert 25 < st.removed_grains < 50
    assert st.mean_contacts > 2.5 * hard.stats.mean_contacts  # 6.2 against 1.5
    assert element.grain_fraction == pytest.approx(0.30, abs=1e-9)
    in_box = {g.id for g in element.grains}
    meshes = posed_meshes(grains, packing, in_box)
    assert overlapping_pairs(meshes) == []


def test_jammed_contacts_stop_at_max_sweeps():
    """packing.max_sweeps bounds the jamming too: the grains are taken out where the
    sweeps ran out (no error: the target was passed)."""
    s = monte_carlo({"seed": 2, "grains": {"shape": "octahedron", "count": 80, "size_um": 40.0,
                                           "volume_fraction": 0.30},
                     "element": {"size_um": 90.0}, "packing": {"contacts": "jammed", "max_sweeps": 3000}})
    grains, packing, element = build(s)
    st = packing.stats
    # Then only the sweeps that free the last pairs closer than the gap.
    assert 3000 <= st.compaction_sweeps < 3000 + 2000 and st.pressure_sweeps == 0
    assert 0.30 < st.jammed_fraction < 0.6
    assert element.grain_fraction == pytest.approx(0.30, abs=1e-9)


def test_jammed_contacts_need_the_monte_carlo_method_and_no_periodic_cell():
    with pytest.raises(spec.SpecError) as err:
        spec.validate({"packing": {"method": "paper", "contacts": "jammed"}})
    assert err.value.key == "packing.contacts"
    with pytest.raises(spec.SpecError) as err:
        spec.validate({"element": {"periodic": True}, "packing": {"contacts": "jammed"}})
    assert err.value.key == "packing.contacts"
