"""Measures of how random a packing is: the structure factor of the grain centres
along an axis (a layered packing, such as a compressed close packing, peaks at its
layer spacing), its reference for uniformly random centres, and Bingham's test of the
grains' axis orientations.

Structure factor along axis k: S(lambda) = |sum_j exp(2 pi i x_jk / lambda)|^2 / n over the
n centres in the box; uniformly random centres give S about 1 at every lambda (an
exponential variable), a lattice of layer spacing d gives S of order n at lambda = d.
"""

from __future__ import annotations

import numpy as np


def wavelengths(box_size: float, shortest: float, step: float = 0.1) -> np.ndarray:
    """The wavelengths scanned: from ``shortest`` (about half a grain) to half the box."""
    return np.arange(shortest, 0.5 * box_size + step / 2, step)


def structure_factor(x: np.ndarray, lengths: np.ndarray, box_size: float | None = None) -> np.ndarray:
    """S(lambda) of the coordinates ``x`` along one axis, for each wavelength. With
    ``box_size`` (the coordinates in [0, box_size]) of the density fluctuations: the
    mean of uniformly random points on the edge, n (exp(2 pi i L / lambda) - 1) /
    (2 pi i L / lambda), is taken off the sum first, so that random points give S about
    1 at every lambda whatever their number (without it a finite edge adds a term that
    grows with n where L / lambda is not a whole number)."""
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return np.zeros(len(lengths))
    lengths = np.asarray(lengths, dtype=float)
    phase = 2.0 * np.pi * x[None, :] / lengths[:, None]
    re, im = np.cos(phase).sum(axis=1), np.sin(phase).sum(axis=1)
    if box_size is not None:
        w = 2.0 * np.pi * box_size / lengths
        re -= len(x) * np.sin(w) / w
        im -= len(x) * (1.0 - np.cos(w)) / w
    return (re**2 + im**2) / len(x)


def random_reference(n: int, box_size: float, lengths: np.ndarray, draws: int = 1000, quantile: float = 0.99,
                     seed: int = 0, fluctuations: bool = False) -> float:
    """The ``quantile`` of the largest S(lambda) over ``lengths`` for n centres placed
    uniformly at random along a box edge of ``box_size``: what a packing without
    layers stays below (up to 1 - quantile of the time). ``fluctuations``: of
    structure_factor(..., box_size), whose reference hardly depends on n; it is then
    drawn with at most 200 centres."""
    rng = np.random.default_rng(seed)
    if fluctuations:
        n = min(n, 200)
    peaks = [structure_factor(rng.uniform(0.0, box_size, n), lengths, box_size if fluctuations else None).max()
             for _ in range(draws)]
    return float(np.quantile(peaks, quantile))


def bingham_test(axes: np.ndarray) -> tuple[float, float]:
    """Bingham's test of uniformity for axial unit vectors (Mardia & Jupp, Directional
    Statistics, 2000, section 10.7): with T the mean of u u^T, the statistic
    (15 n / 2) (tr T^2 - 1/3) is chi-squared with 5 degrees of freedom for uniform axes.
    Returns (statistic, p-value)."""
    import math

    u = np.asarray(axes, dtype=float)
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    t = u.T @ u / len(u)
    x = float(7.5 * len(u) * (np.trace(t @ t) - 1.0 / 3.0))
    # The chi-squared survival function for 5 degrees of freedom in closed form (odd
    # degrees: erfc plus a finite series), so that a report needs no SciPy.
    p = math.erfc(math.sqrt(x / 2)) + math.sqrt(2 * x / math.pi) * math.exp(-x / 2) * (1 + x / 3)
    return x, min(1.0, max(0.0, p))


def principal_axes(vertices: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """The world direction of a grain's longest principal axis of inertia (of its
    vertices about their mean, which suffices for the orientation of a polytope's
    shape), given its local vertices and rotation."""
    v = np.asarray(vertices, dtype=float)
    v = v - v.mean(axis=0)
    w, vec = np.linalg.eigh(v.T @ v)
    return np.asarray(rotation) @ vec[:, int(np.argmax(w))]


def box_covariogram(r: np.ndarray, size) -> np.ndarray:
    """The isotropised set covariogram of a box with edges ``size`` = (a, b, c): the
    mean over directions u of the volume of box ∩ (box + r u), for r up to the shortest
    edge. With E|u_x| = 1/2, E|u_x u_y| = 2/(3 pi) and E|u_x u_y u_z| = 1/(4 pi) over the
    unit sphere, the mean of (a - r|u_x|)(b - r|u_y|)(c - r|u_z|) is
    abc - r (ab + bc + ca)/2 + 2 r^2 (a + b + c)/(3 pi) - r^3/(4 pi)."""
    a, b, c = (float(s) for s in size)
    r = np.asarray(r, dtype=float)
    return a * b * c - r * (a * b + b * c + c * a) / 2 + 2 * r**2 * (a + b + c) / (3 * np.pi) - r**3 / (4 * np.pi)


def _shell_weight(r0: np.ndarray, r1: np.ndarray, size) -> np.ndarray:
    """The integral of 4 pi r^2 box_covariogram(r) from r0 to r1 (closed form)."""
    a, b, c = (float(s) for s in size)
    s2, s1 = a * b + b * c + c * a, a + b + c

    def prim(r):
        return 4 * np.pi * (a * b * c * r**3 / 3 - s2 * r**4 / 8 + 2 * s1 * r**5 / (15 * np.pi)
                            - r**6 / (24 * np.pi))

    return prim(np.asarray(r1, dtype=float)) - prim(np.asarray(r0, dtype=float))


def pair_distances(points: np.ndarray):
    """Yields the distances of all pairs i < j, in chunks of rows of about four million
    distances (no n x n matrix)."""
    p = np.asarray(points, dtype=float)
    chunk = max(1, 4_000_000 // max(1, len(p)))
    for s in range(0, len(p), chunk):
        block = p[s:s + chunk]
        d = np.sqrt(((block[:, None, :] - p[None, s:, :]) ** 2).sum(axis=2))
        i, j = np.triu_indices(len(block), k=1, m=len(p) - s)
        yield d[i, j]


def _pair_histograms(points: np.ndarray, edges: np.ndarray | None, resolution: float | None):
    """One pass over the pair distances: their counts in the bins ``edges`` (for g(r))
    and in bins of ``resolution`` from 0 (for S(q)); either may be None."""
    counts = np.zeros(len(edges) - 1) if edges is not None else None
    fine = np.zeros(0)
    for d in pair_distances(points):
        if edges is not None:
            counts += np.histogram(d, bins=edges)[0]
        if resolution is not None:
            k = np.bincount(np.floor(d / resolution).astype(np.int64))
            fine = np.pad(fine, (0, max(0, len(k) - len(fine))))
            fine[: len(k)] += k
    return counts, fine


def _correlation_bins(box_size, r_max: float, dr: float) -> np.ndarray:
    r_max = min(float(r_max), float(min(box_size)))
    edges = np.arange(0.0, r_max + 0.5 * dr, dr)
    return edges[edges <= r_max * (1 + 1e-12)]  # the covariogram holds up to the shortest edge


def _g_of(counts: np.ndarray, edges: np.ndarray, n: int, box_size) -> tuple[np.ndarray, np.ndarray]:
    volume = float(np.prod(np.asarray(box_size, dtype=float)))
    weight = _shell_weight(edges[:-1], edges[1:], box_size)
    g = volume**2 * 2.0 * counts / (n * (n - 1) * weight) if n > 1 else np.zeros_like(counts)
    return 0.5 * (edges[:-1] + edges[1:]), g


def _s_of(fine: np.ndarray, resolution: float, q: np.ndarray, n: int) -> np.ndarray:
    if n < 2:
        return np.ones_like(q)
    r = (np.arange(len(fine)) + 0.5) * resolution
    used = fine > 0
    qr = q[:, None] * r[None, used]
    return 1.0 + 2.0 / n * (fine[used][None, :] * np.sinc(qr / np.pi)).sum(axis=1)


def pair_correlation(points: np.ndarray, box_size, r_max: float, dr: float) -> tuple[np.ndarray, np.ndarray]:
    """The radial distribution function g(r) of points in a box (the box's origin at 0),
    edge-corrected by the isotropised covariogram of the box (Ohser & Stoyan, Biometrical
    J. 23, 1981; Illian et al., Statistical Analysis and Modelling of Spatial Point
    Patterns, 2008, section 4.3.3): g on a shell (r0, r1) is V^2 / (n (n-1)) times twice
    the pairs in the shell over the integral of 4 pi r^2 gamma(r) on it, so uniformly
    random points give g = 1 in expectation at every r up to the shortest box edge.
    Returns (bin centres, g)."""
    edges = _correlation_bins(box_size, r_max, dr)
    return _g_of(_pair_histograms(points, edges, None)[0], edges, len(points), box_size)


def isotropic_structure_factor(points: np.ndarray, q: np.ndarray, resolution: float = 0.05) -> np.ndarray:
    """S(q) = 1 + (2/n) sum_{i<j} sin(q r_ij) / (q r_ij), the structure factor of the
    points averaged over all directions of the wave vector (Debye's formula), from the
    pair distances binned at ``resolution`` (um). A finite box adds its own forward
    scattering at q below about 2 pi / (box edge / 2); scan above it."""
    q = np.asarray(q, dtype=float)
    if len(points) < 2:
        return np.ones_like(q)
    return _s_of(_pair_histograms(points, None, resolution)[1], resolution, q, len(points))


def orientation_uniformity(vertices: list, rotations: list) -> dict:
    """Bingham's test of the grains' longest principal axes (given local vertices and
    rotations): the statistic and its p-value; a p-value below 0.01 says the axes are
    not uniform at the 1 % level."""
    if len(vertices) < 2:
        return {"axis": "longest principal axis of the vertices", "grains": len(vertices),
                "bingham_statistic": 0.0, "p_value": 1.0}
    axes = np.array([principal_axes(v, r) for v, r in zip(vertices, rotations)])
    statistic, p = bingham_test(axes)
    return {"axis": "longest principal axis of the vertices", "grains": len(vertices),
            "bingham_statistic": statistic, "p_value": p}


def frequencies(box_size: float, shortest: float, oversample: int = 8) -> np.ndarray:
    """Spatial frequencies 1/lambda scanned for S(lambda) along an edge of ``box_size``:
    from 2 / box_size (lambda = half the box) to 1 / ``shortest``, ``oversample`` per
    1 / box_size (a peak of S is about 1 / box_size wide in frequency)."""
    step = 1.0 / (oversample * box_size)
    return np.arange(2.0 / box_size, 1.0 / shortest + 0.5 * step, step)


# Draws of uniformly random centres behind the reference of S(lambda); fixed, with a
# fixed seed, so that a report is the same for the same element.
REFERENCE_DRAWS = 4000


def packing_measures(centres: np.ndarray, box_lo, box_hi, grain_size: float, vertices: list,
                     rotations: list) -> dict:
    """The measures of randomness of a packing that report.json gives (docs/packing.md):
    of the grain centroids inside the box, the largest S(lambda) along each axis with
    the 99th percentile of uniformly random centres, the isotropic S(q) and g(r); of the
    grains' longest principal axes, Bingham's test. ``grain_size`` (the mean sieve size)
    sets the shortest wavelength (a quarter of it) and the g(r) bins (a tenth)."""
    lo, hi = np.asarray(box_lo, dtype=float), np.asarray(box_hi, dtype=float)
    size = hi - lo
    c = np.asarray(centres, dtype=float).reshape(-1, 3)
    c = c[np.all((c >= lo) & (c <= hi), axis=1)] - lo
    n = len(c)
    axes = {"largest": [], "wavelength_um": [], "random_99th_percentile": [],
            "shortest_wavelength_um": 0.25 * grain_size}
    references: dict[tuple, float] = {}  # a cube's three axes share one
    curves: dict[str, list] = {"wavelength_um": [], "s": []}  # drawn in packing.png
    for k in range(3):
        lengths = 1.0 / frequencies(size[k], axes["shortest_wavelength_um"])
        s = structure_factor(c[:, k], lengths, size[k])
        curves["wavelength_um"].append([float(x) for x in lengths])
        curves["s"].append([float(x) for x in s])
        i = int(np.argmax(s)) if n else 0
        axes["largest"].append(float(s[i]) if n else 0.0)
        axes["wavelength_um"].append(float(lengths[i]))
        key = (min(n, 200), float(size[k]))
        if key not in references:
            references[key] = (random_reference(n, size[k], lengths, draws=REFERENCE_DRAWS, fluctuations=True)
                               if n else 0.0)
        axes["random_99th_percentile"].append(references[key])
    shortest = float(size.min())
    # Above the box's own forward scattering (about 12 pi n / (q L)^4, which grows with
    # the number of centres) and from a wavelength of two grains, whatever the box.
    q = np.linspace(max(2 * np.pi / (0.5 * shortest), 2 * np.pi / (2.0 * grain_size)), 2 * np.pi / (0.25 * grain_size),
                    120)
    # g(r) and S(q) from one pass over the pair distances (O(n^2)).
    edges = _correlation_bins(size, 0.75 * shortest, 0.1 * grain_size)
    counts, fine = _pair_histograms(c, edges, 0.05)
    sq = _s_of(fine, 0.05, q, n)
    r, g = _g_of(counts, edges, n, size)
    beyond = r > 2.5 * grain_size
    j = int(np.argmax(sq))
    return {
        "centres": n,
        "centres_definition": "grain centroids inside the box (images included)",
        "structure_factor_along_axes": {
            **axes,
            "curves": curves,
            "definition": "S(lambda) = |sum exp(2 pi i x / lambda) - n psi|^2 / n along x, y, z (psi: the mean "
                          "of uniformly random points on the edge), lambda from a quarter grain to half the box; "
                          "the reference is the 99th percentile of the largest S of uniformly random centres "
                          "(as many, at most 200)",
        },
        "isotropic_structure_factor": {
            "q_per_um": [float(x) for x in q], "s": [float(x) for x in sq],
            "largest": float(sq[j]), "at_q_per_um": float(q[j]),
            "definition": "Debye's orientation average 1 + (2/n) sum sin(q r)/(q r) over pairs, q from "
                          "2 pi / (two grains, or half the shortest edge if longer) to 2 pi / (a quarter grain)",
        },
        "pair_correlation": {
            "r_um": [float(x) for x in r], "g": [float(x) for x in g],
            "two_shells_um": 2.5 * grain_size,
            "largest_beyond_two_shells": float(g[beyond].max()) if beyond.any() else None,
            "definition": "g(r) of the centroids, edge-corrected by the box's isotropised covariogram, up to "
                          "3/4 of the shortest edge in bins of a tenth of the mean sieve size; the first two "
                          "neighbour shells end by 2.5 mean sieve sizes",
        },
        "orientation": orientation_uniformity(vertices, rotations),
    }
