"""The wheel's spin as a load on an element: the mean stress a rotating wheel puts on
the element where it sits, from the closed form of a rotating annular disc.

A wheel of outer radius b and bore radius a, turning at angular speed omega, is a
disc of uniform density rho and Poisson's ratio nu in plane stress; at radius r
(Timoshenko & Goodier, Theory of Elasticity, 3rd ed., 1970, sec. 32):

    sigma_r     = (3 + nu) / 8 rho omega^2 (b^2 + a^2 - a^2 b^2 / r^2 - r^2)
    sigma_theta = (3 + nu) / 8 rho omega^2 (b^2 + a^2 + a^2 b^2 / r^2 - (1 + 3 nu) / (3 + nu) r^2)

and no axial stress (a wide wheel in plane strain would carry about nu (sigma_r +
sigma_theta) along its axis). Why the disc's stress and not the centrifugal body force on the
element itself: the body force rho omega^2 r changes by the element's size over the
radius (1e-3 for a 160 um element on a 400 mm wheel) across it, and what it adds
inside the element, rho omega^2 r times the element's size, is a few kPa against the
disc's megapascals. The element sees the spin as the stress of the wheel around it.
Near the rim the radial stress is itself of the size of that neglected variation
(depth times rho omega^2 b): it is reported, but only the hoop stress is significant.

The element's axes in the wheel: x along the circumference, y along the wheel's
axis, z along the radius (outward, the wheel surface's normal). The element's centre
sits ``depth`` below the wheel's outer surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Densities (kg/m^3) for the wheel's mean density from the element's phase fractions:
# cubic boron nitride 3480 (Vel et al., Mater. Sci. Eng. B 10, 149, 1991: 3.48 g/cm3),
# a vitreous bond 2400 (borosilicate 2230 to soda-lime 2500 glass); the pores are empty.
GRAIN_DENSITY, BOND_DENSITY = 3480.0, 2400.0
# A common size of vitrified wheel; the spin's stresses scale with the speed squared.
DIAMETER_MM, BORE_MM = 400.0, 127.0
MAX_SPEED_M_S = 300.0  # above the fastest (high-speed grinding, 200-250 m/s) wheels


@dataclass(frozen=True)
class Wheel:
    """A wheel turning at ``speed_m_s`` at its periphery (the cutting speed), made
    through of the element's composition (a conventional vitrified wheel; a thin
    abrasive layer on a steel or aluminium body strains with the body instead)."""

    speed_m_s: float
    diameter_mm: float = DIAMETER_MM
    bore_mm: float = BORE_MM


def disc_stresses(r: float, a: float, b: float, omega: float, rho: float, nu: float) -> tuple[float, float]:
    """(sigma_r, sigma_theta) in Pa at radius r (m) of a disc of radii a < b (m)
    turning at omega (rad/s); density rho (kg/m^3)."""
    k = (3 + nu) / 8 * rho * omega ** 2
    radial = k * (b * b + a * a - a * a * b * b / (r * r) - r * r)
    hoop = k * (b * b + a * a + a * a * b * b / (r * r) - (1 + 3 * nu) / (3 + nu) * r * r)
    return radial, hoop


def density(fractions) -> float:
    """The wheel's mean density (kg/m^3) from grain and bond volume fractions."""
    grain, bond = float(fractions[0]), float(fractions[1])
    return grain * GRAIN_DENSITY + bond * BOND_DENSITY


def mean_stress(wheel: Wheel, depth_um: float, rho: float, nu: float) -> np.ndarray:
    """The element's mean stress (MPa, Voigt order 11, 22, 33, 23, 13, 12) at
    ``depth_um`` below the surface of ``wheel``: hoop along x, radial along z."""
    b = wheel.diameter_mm / 2e3
    a = wheel.bore_mm / 2e3
    r = b - depth_um * 1e-6
    if not a < r <= b:
        raise ValueError(f"depth: {depth_um:g} um is not inside the wheel's rim ({(b - a) * 1e6:g} um)")
    omega = wheel.speed_m_s / b
    radial, hoop = disc_stresses(r, a, b, omega, rho, nu)
    return np.array([hoop, 0.0, radial, 0.0, 0.0, 0.0]) / 1e6
