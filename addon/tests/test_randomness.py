"""The measures of randomness of report.json (pipeline.randomness) against closed forms
and independent references: the box covariogram against a direct average over
directions, g(r) and S(q) of uniformly random points, and a lattice that the g(r),
S(q) and S(lambda) measures all flag."""

import numpy as np
import pytest

from vitrify.pipeline import randomness


def test_box_covariogram_is_the_mean_overlap_over_directions():
    size = np.array([160.0, 140.0, 120.0])
    rng = np.random.default_rng(3)
    u = rng.normal(size=(400000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    for r in (0.0, 10.0, 55.0, 119.0):
        direct = np.prod(size[None, :] - r * np.abs(u), axis=1).mean()
        assert randomness.box_covariogram(r, size) == pytest.approx(direct, rel=2e-3), r


def test_pair_correlation_of_random_points_is_one():
    size = np.array([160.0, 140.0, 120.0])
    pts = np.random.default_rng(1).uniform(0.0, 1.0, (10000, 3)) * size
    r, g = randomness.pair_correlation(pts, size, 110.0, 5.0)
    assert r[-1] < 120.0
    assert np.all(np.abs(g - 1.0) < 0.015), g


def hcp(spacing: float, box: float) -> np.ndarray:
    """Hexagonal close packing of the given neighbour distance filling a cube."""
    pts = []
    a, c = spacing, spacing * np.sqrt(8.0 / 3.0)
    for k in range(int(box / (c / 2)) + 1):
        for j in range(int(box / (a * np.sqrt(3) / 2)) + 1):
            for i in range(int(box / a) + 1):
                x = i * a + (j % 2) * a / 2 + (k % 2) * a / 2
                y = j * a * np.sqrt(3) / 2 + (k % 2) * a * np.sqrt(3) / 6
                pts.append((x, y, k * c / 2))
    p = np.array(pts)
    return p[np.all(p < box, axis=1)]


def test_a_lattice_is_flagged_and_random_points_are_not():
    box = 160.0
    lattice = hcp(40.0, box) + 0.5
    rng = np.random.default_rng(2)
    uniform = rng.uniform(0.0, box, (len(lattice), 3))
    lat = randomness.packing_measures(lattice, (0, 0, 0), (box,) * 3, 40.0, [], [])
    ran = randomness.packing_measures(uniform, (0, 0, 0), (box,) * 3, 40.0, [], [])
    # g(r): the lattice's third shell and beyond stand out; random points stay near 1.
    assert lat["pair_correlation"]["largest_beyond_two_shells"] > 1.3
    assert ran["pair_correlation"]["largest_beyond_two_shells"] < 1.3
    # S(q): a Bragg peak (broad in a box four spacings wide: 2.8) against about 1
    # (1.1-1.3 for six draws of random points).
    assert lat["isotropic_structure_factor"]["largest"] > 2.0
    assert ran["isotropic_structure_factor"]["largest"] < 1.6
    # S(lambda) along z: the layers at c/2 = 32.7 um, far above the random reference.
    ax = lat["structure_factor_along_axes"]
    assert ax["largest"][2] > ax["random_99th_percentile"][2]
    assert ax["wavelength_um"][2] == pytest.approx(40.0 * np.sqrt(8.0 / 3.0) / 2, rel=0.03)
    r_ax = ran["structure_factor_along_axes"]
    assert all(s < ref for s, ref in zip(r_ax["largest"], r_ax["random_99th_percentile"]))


def test_isotropic_structure_factor_matches_the_direct_sum():
    """Debye's formula from binned distances against the direction average of
    |sum exp(i q.r)|^2 / n computed directly."""
    pts = np.random.default_rng(4).uniform(0.0, 100.0, (60, 3))
    q = np.array([0.2, 0.5])
    rng = np.random.default_rng(5)
    u = rng.normal(size=(20000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    for qi, debye in zip(q, randomness.isotropic_structure_factor(pts, q, resolution=1e-4)):
        phase = qi * (u @ pts.T)
        direct = ((np.cos(phase).sum(1) ** 2 + np.sin(phase).sum(1) ** 2) / len(pts)).mean()
        assert debye == pytest.approx(direct, rel=0.03)


def test_orientation_uniformity_reports_bingham():
    v = np.array([[0, 0, 2.0], [0, 0, -2.0], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]])
    aligned = randomness.orientation_uniformity([v] * 50, [np.eye(3)] * 50)
    assert aligned["p_value"] < 1e-6 and aligned["grains"] == 50
