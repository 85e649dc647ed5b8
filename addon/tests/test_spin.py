"""The wheel's spin as a load (vitrify.analysis.spin): the rotating annular disc's
stresses satisfy the disc's own equations (radial equilibrium with the centrifugal
force, compatibility of plane-stress strains, free rim and bore), reduce to the solid
disc's closed form at its centre, and land on the element's axes (hoop along x,
radial along z)."""

import numpy as np
import pytest

from vitrify.analysis import spin

RHO, NU, OMEGA, A, B = 3000.0, 0.2, 300.0, 0.0635, 0.2


def test_the_disc_stresses_solve_the_rotating_disc():
    r = np.linspace(A * 1.01, B * 0.99, 50)
    h = 1e-7
    sr, st = (np.array(v) for v in zip(*[spin.disc_stresses(x, A, B, OMEGA, RHO, NU) for x in r]))
    srp, _ = (np.array(v) for v in zip(*[spin.disc_stresses(x + h, A, B, OMEGA, RHO, NU) for x in r]))
    srm, _ = (np.array(v) for v in zip(*[spin.disc_stresses(x - h, A, B, OMEGA, RHO, NU) for x in r]))
    scale = RHO * OMEGA ** 2 * B ** 2
    # Equilibrium: d(r sigma_r)/dr - sigma_theta + rho omega^2 r^2 = 0.
    d_r_sr = ((r + h) * srp - (r - h) * srm) / (2 * h)
    assert np.abs(d_r_sr - st + RHO * OMEGA ** 2 * r ** 2).max() < 1e-6 * scale
    # Compatibility (plane stress, E = 1): d(r eps_theta)/dr = eps_r.
    _, stp = (np.array(v) for v in zip(*[spin.disc_stresses(x + h, A, B, OMEGA, RHO, NU) for x in r]))
    _, stm = (np.array(v) for v in zip(*[spin.disc_stresses(x - h, A, B, OMEGA, RHO, NU) for x in r]))
    eps_r = sr - NU * st
    d_r_et = ((r + h) * (stp - NU * srp) - (r - h) * (stm - NU * srm)) / (2 * h)
    assert np.abs(d_r_et - eps_r).max() < 1e-6 * scale
    # Free rim and bore.
    assert abs(spin.disc_stresses(A, A, B, OMEGA, RHO, NU)[0]) < 1e-9 * scale
    assert abs(spin.disc_stresses(B, A, B, OMEGA, RHO, NU)[0]) < 1e-9 * scale


def test_a_solid_disc_at_its_centre():
    sr, st = spin.disc_stresses(1e-9, 0.0, B, OMEGA, RHO, NU)
    expected = (3 + NU) / 8 * RHO * OMEGA ** 2 * B ** 2
    assert sr == pytest.approx(expected, rel=1e-9) and st == pytest.approx(expected, rel=1e-9)


def test_the_elements_mean_stress_at_the_rim():
    wheel = spin.Wheel(speed_m_s=60.0, diameter_mm=400.0, bore_mm=127.0)
    s = spin.mean_stress(wheel, 0.0, RHO, NU)
    omega = 60.0 / 0.2
    # At the rim the radial stress vanishes and the hoop stress is
    # rho omega^2 / 4 ((3 + nu) a^2 + (1 - nu) b^2).
    hoop = RHO * omega ** 2 / 4 * ((3 + NU) * 0.0635 ** 2 + (1 - NU) * 0.2 ** 2) / 1e6
    assert s[0] == pytest.approx(hoop, rel=1e-12) and s[0] > 0
    assert np.all(s[[1, 3, 4, 5]] == 0) and abs(s[2]) < 1e-12 * hoop
    deeper = spin.mean_stress(wheel, 1000.0, RHO, NU)  # 1 mm in (r = 199 mm): a small radial tension
    radial, hoop_deeper = spin.disc_stresses(0.199, 0.0635, 0.2, omega, RHO, NU)
    assert deeper[2] == pytest.approx(radial / 1e6, rel=1e-12) and deeper[2] > 0
    assert deeper[0] == pytest.approx(hoop_deeper / 1e6, rel=1e-12)
    with pytest.raises(ValueError, match="depth"):
        spin.mean_stress(wheel, 140e3, RHO, NU)  # past the rim's 136.5 mm, into the bore
    assert spin.density([0.4, 0.2, 0.4]) == pytest.approx(0.4 * 3480 + 0.2 * 2400)
