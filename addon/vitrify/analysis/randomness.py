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


def structure_factor(x: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """S(lambda) of the coordinates ``x`` along one axis, for each wavelength."""
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return np.zeros(len(lengths))
    phase = 2.0 * np.pi * x[None, :] / np.asarray(lengths, dtype=float)[:, None]
    return (np.cos(phase).sum(axis=1) ** 2 + np.sin(phase).sum(axis=1) ** 2) / len(x)


def largest_structure_factor(centres: np.ndarray, lengths: np.ndarray) -> tuple[list[float], list[float]]:
    """Per axis, the largest S(lambda) and the wavelength where it is."""
    peaks, where = [], []
    for k in range(3):
        s = structure_factor(np.asarray(centres)[:, k], lengths)
        i = int(np.argmax(s))
        peaks.append(float(s[i]))
        where.append(float(lengths[i]))
    return peaks, where


def random_reference(n: int, box_size: float, lengths: np.ndarray, draws: int = 1000, quantile: float = 0.99,
                     seed: int = 0) -> float:
    """The ``quantile`` of the largest S(lambda) over ``lengths`` for n centres placed
    uniformly at random along a box edge of ``box_size``: what a packing without
    layers stays below (up to 1 - quantile of the time)."""
    rng = np.random.default_rng(seed)
    peaks = [structure_factor(rng.uniform(0.0, box_size, n), lengths).max() for _ in range(draws)]
    return float(np.quantile(peaks, quantile))


def bingham_test(axes: np.ndarray) -> tuple[float, float]:
    """Bingham's test of uniformity for axial unit vectors (Mardia & Jupp, Directional
    Statistics, 2000, section 10.7): with T the mean of u u^T, the statistic
    (15 n / 2) (tr T^2 - 1/3) is chi-squared with 5 degrees of freedom for uniform axes.
    Returns (statistic, p-value)."""
    from scipy import stats

    u = np.asarray(axes, dtype=float)
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    t = u.T @ u / len(u)
    statistic = 7.5 * len(u) * (np.trace(t @ t) - 1.0 / 3.0)
    return float(statistic), float(stats.chi2.sf(statistic, 5))


def principal_axes(vertices: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """The world direction of a grain's longest principal axis of inertia (of its
    vertices about their mean, which suffices for the orientation of a polytope's
    shape), given its local vertices and rotation."""
    v = np.asarray(vertices, dtype=float)
    v = v - v.mean(axis=0)
    w, vec = np.linalg.eigh(v.T @ v)
    return np.asarray(rotation) @ vec[:, int(np.argmax(w))]
